/*
 * elastica.h - the Discrete Elastica engine: surface-based variational mesh deformation.
 *
 * The one public header of the engine. It has no Blender dependency; Blender's
 * modifier, the `elastica` command-line tool and the tests are its clients.
 *
 * Model (see docs/method.md, after the thesis cited there, section IV):
 *   every vertex is FIXED, HANDLE or FREE. At bind time the engine builds a Laplacian L
 *   of the chosen discretization on the rest mesh X, an energy operator A (membrane,
 *   bending, combined or total curvature), applies the constraints (hard: reduced
 *   system; soft: penalty) and factors the resulting matrix once. A deform takes the
 *   current target positions C of the constrained vertices and solves for the
 *   displacement d = X' - X:
 *     hard:  A_ff d_f = -A_fc d_c,               d_c = C - X_c  (exact at constraints)
 *     soft:  (A + lambda P) d = lambda P (C - X), P = diag(weight) on constrained vertices
 *   so that a deform with every target at rest reproduces the rest shape exactly.
 *
 * Sign convention: L_ij is the (non-negative, except for obtuse cotangent) edge weight and
 * L_ii = -sum_j L_ij, so L approximates the Laplace-Beltrami operator (negative
 * semi-definite for the symmetric forms) and L * 1 = 0 for every discretization.
 * Energy operators, all with A * 1 = 0 (translation invariant):
 *   MEMBRANE          A = -L
 *   BENDING           A = L^2
 *   COMBINED          A = -k_s L + k_b L^2
 *   TOTAL_CURVATURE   A = L^2 - 2 Gs L,  Gs = diag(s_i * G_i), G_i = max(H_i^2 - K_i, 0)
 *     (the thesis's (L^2 - 2 L G), thesis eq. (56), with G applied after L so that A * 1 = 0 and
 * the result stays translation invariant; -2 Gs L = 2 Gs (-L) adds stiffness where the rest
 *      surface is curved, so A stays well conditioned on meshes with sharp creases; the
 *      factor s_i = L_ii / Lvor_ii expresses G in the units of the chosen Laplacian).
 *
 * Threading: a handle may be used by one thread at a time; different handles are
 * independent (no global state; each handle owns its own CHOLMOD/UMFPACK state), and
 * handles used from several threads at once give the bits they give one after another
 * (tests/engine/test_concurrency.c).
 *
 * Memory: el_bind allocates everything a deform needs. el_deform / el_deform_float /
 * el_deform_affine / el_deform_handles never allocate, never refactor and never read the
 * rest mesh again (except the first general-path deform of an imported handle, which builds
 * its factor).
 *
 * Threads: loops over all vertices run in parallel (OpenMP, a fixed static split, no
 * reduction whose result depends on the schedule), so positions are bitwise independent
 * of the thread count. Around its own CHOLMOD calls the engine sets OpenBLAS to a fixed
 * thread count (1 for per-deform solves and for the factorization: OpenBLAS with 2 threads
 * gives a factor with other last bits) and the calling thread's OpenMP to one thread
 * (max-active-levels 0, which also holds CHOLMOD's own 4-thread loops to one), and
 * restores the caller's settings afterwards; no environment variable is needed.
 */
#ifndef ELASTICA_H
#define ELASTICA_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

#define ELASTICA_VERSION_MAJOR 1
#define ELASTICA_VERSION_MINOR 0

/* ------------------------------------------------------------------------------------ */
/* Status codes and error reporting                                                     */

typedef enum ElStatus {
  EL_OK = 0,
  EL_ERR_INVALID_ARGUMENT,        /* NULL pointer, parameter out of range, unknown enum value */
  EL_ERR_EMPTY_MESH,              /* no vertex or no triangle */
  EL_ERR_INDEX_RANGE,             /* a triangle refers to a vertex index outside [0, num_verts) */
  EL_ERR_NONFINITE,               /* NaN or infinite coordinate (rest, target) or weight */
  EL_ERR_NO_CONSTRAINT,           /* no vertex is fixed or handle */
  EL_ERR_UNCONSTRAINED_COMPONENT, /* a connected component has no constrained vertex:
                                     the system is singular */
  EL_ERR_DEGENERATE,              /* the mesh has no triangle of non-zero area */
  EL_ERR_FACTORIZATION,           /* CHOLMOD / UMFPACK failed for another reason */
  EL_ERR_SINGULAR,                /* the system matrix is numerically singular */
  EL_ERR_NO_MEMORY,               /* an allocation failed (the message says how much) */
  EL_ERR_SIZE_MISMATCH,           /* an array does not match the mesh (el_bind_import's basis) */
  EL_ERR_CANCELLED                /* the bind's progress callback asked to stop */
} ElStatus;
#define EL_STATUS_COUNT 13

/* Filled by every call that can fail. `message` is a sentence a user can act on, e.g.
 * "connected component containing vertex 1207 (812 vertices) has no fixed or handle
 * vertex; add one of its vertices to a group". */
typedef struct ElError {
  ElStatus status;
  char message[256];
} ElError;

/* Short stable name of a status ("EL_ERR_SINGULAR"). Never NULL. */
const char *el_status_name(ElStatus status);

/* ------------------------------------------------------------------------------------ */
/* Options                                                                              */

typedef enum ElLaplacian {
  EL_LAPLACIAN_CONSTANT = 0,      /* graph Laplacian, weight 1 (thesis eq. (42)) */
  EL_LAPLACIAN_UMBRELLA = 1,      /* 1/deg(i) (44) */
  EL_LAPLACIAN_FUJIWARA = 2,      /* 2 / (E_i |e_ij|), E_i = sum_j |e_ij| (43) */
  EL_LAPLACIAN_COTAN_VORONOI = 3, /* (cot a + cot b) / (2 A_i), mixed Voronoi area (45-46) */
  EL_LAPLACIAN_MEAN_VALUE = 4,    /* (tan(t1/2) + tan(t2/2)) / |e_ij| (47) */
  EL_LAPLACIAN_COTAN = 5          /* cot a + cot b, no area (48); the default */
} ElLaplacian;
#define EL_LAPLACIAN_COUNT 6

typedef enum ElEnergy {
  EL_ENERGY_MEMBRANE = 0,
  EL_ENERGY_BENDING = 1,
  EL_ENERGY_COMBINED = 2,
  EL_ENERGY_TOTAL_CURVATURE = 3
} ElEnergy;
#define EL_ENERGY_COUNT 4

typedef enum ElConstraintMode { EL_CONSTRAINT_HARD = 0, EL_CONSTRAINT_SOFT = 1 } ElConstraintMode;
#define EL_CONSTRAINT_COUNT 2

typedef enum ElSolver {
  EL_SOLVER_DIRECT = 0,   /* factor once at bind: CHOLMOD if symmetric, UMFPACK otherwise */
  EL_SOLVER_ITERATIVE = 1 /* GMRES (hard) / LSQR (soft), the thesis's solvers (IV.2) */
} ElSolver;
#define EL_SOLVER_COUNT 2

typedef enum ElDetail {
  EL_DETAIL_NONE = 0,   /* linear: one solve per deform */
  EL_DETAIL_DEND = 1,   /* thesis IV.2.1.1: the linear energy plus the rotated rest Laplacian
                           coordinates, iterated (detail.c, dend.c) */
  EL_DETAIL_ARAP = 2,   /* as-rigid-as-possible (Sorkine and Alexa 2007): per-edge rigidity
                           energy, local rotation fit / global solve (detail.c, arap.c);
                           ignores `energy` and `laplacian` */
  EL_DETAIL_SR_ARAP = 3 /* ARAP with smoothed rotations (Levi and Gotsman 2014): adds
                           rotation_smoothing * |R_i - R_j|^2 bending of the rotations */
} ElDetail;

/* The start of a detail mode's deform without a warm start (ElParams.detail_start). */
typedef enum ElDetailStart {
  EL_DETAIL_START_IDENTITY = 0, /* every rotation the identity: the first solve is the mode's
                                   own linear solve (ARAP: the membrane of its weights), as
                                   Sorkine and Alexa and CGAL start */
  EL_DETAIL_START_LINEAR = 1    /* the rotations of the linear energy's solution for the same
                                   targets (ARAP, SR-ARAP: the thin plate with the cotangent
                                   Laplacian; DEND: its own energy), bound with the detail
                                   system at its factor's cost (ElBindInfo.linear_start) */
} ElDetailStart;
#define EL_DETAIL_START_COUNT 2
#define EL_DETAIL_COUNT 4

typedef enum ElRole { EL_ROLE_FREE = 0, EL_ROLE_FIXED = 1, EL_ROLE_HANDLE = 2 } ElRole;

/* Stages of a bind, in order, as reported to the progress callback. */
typedef enum ElBindStage {
  EL_STAGE_TOPOLOGY = 0,      /* adjacency, components, partition */
  EL_STAGE_OPERATORS = 1,     /* Laplacian, curvature, energy, constrained system */
  EL_STAGE_ORDERING = 2,      /* fill-reducing orderings tried (CHOLMOD analysis) */
  EL_STAGE_FACTORIZATION = 3, /* numeric factorization (or the iterative set-up) */
  EL_STAGE_BASIS = 4          /* the affine fast-path basis (see el_deform_affine) */
} ElBindStage;
#define EL_BIND_STAGE_COUNT 5

/* Called by el_bind at the start and end of every stage and between the steps inside one
 * (the Laplacian and the energy, each ordering and each METIS call of the nested
 * dissection, right after the numeric factorization, each basis block solve):
 * on the 1M-vertex bar of bench/, at most 1.3-2.2 s apart outside the factorization (on 2
 * loaded cores). CHOLMOD's numeric factorization reports nothing itself: while it runs, a
 * thread of the engine's calls the callback about every 0.1 s with a fraction estimated from
 * the time elapsed against the time expected for the factor's size; a cancel asked for then
 * takes effect when the factorization ends.
 * fraction: estimated progress of the whole bind in [0, 1], non-decreasing. Return 0 to
 * go on, non-zero to cancel: el_bind then frees everything and returns EL_ERR_CANCELLED.
 * Called from the thread that called el_bind, or during the factorization from that
 * engine thread; never from two threads at once (el_bind waits for that thread to end
 * before it calls again). */
typedef int (*ElProgressFn)(void *user, ElBindStage stage, double fraction);

typedef struct ElParams {
  ElLaplacian laplacian;       /* default EL_LAPLACIAN_COTAN */
  ElEnergy energy;             /* default EL_ENERGY_BENDING */
  double stretch;              /* k_s of COMBINED, >= 0, default 1 */
  double bend;                 /* k_b of COMBINED, >= 0, default 1; k_s + k_b > 0 */
  ElConstraintMode constraint; /* default HARD */
  /* lambda of soft constraints, > 0, default 1e3. Relative: the penalty added is
   * lambda * w_i * mean(|diag A|), so the same value behaves alike on any mesh scale. */
  double soft_strength;
  ElSolver solver;    /* default DIRECT */
  double tolerance;   /* iterative: relative residual, default 1e-5 (the thesis's GMRES) */
  int max_iterations; /* iterative: cap, default 50 (the thesis's); GMRES restarts every 50 */
  /* Direct solver falls back to the iterative one when the factorization runs out of
   * memory or fails (reported in ElBindInfo). Default 1. */
  int allow_fallback;
  ElDetail detail; /* default NONE */
  /* Detail modes: max outer iterations (global solves) per deform, default 10. */
  int detail_iterations;
  /* Stop when max_i |X'k_i - X'k-1_i| <= tolerance * bbox diagonal, default 1e-3. */
  double detail_tolerance;
  /* DEND: lambda_2, the weight of the rotated Laplacian coordinates relative to the linear
   * energy (scaled like soft_strength), > 0, default 100: the rotated coordinates dominate and
   * the energy regularizes. Unused by ARAP. */
  double detail_strength;
  /* SR-ARAP: alpha, the weight of the rotation smoothing term times the mean vertex area
   * (CGAL's SRE_ARAP alpha times the vertex count), >= 0, default 1. Unused by the other
   * modes. */
  double rotation_smoothing;
  /* Detail modes: the start without a warm start, default EL_DETAIL_START_IDENTITY. */
  ElDetailStart detail_start;
  /* Detail modes: 1 moves each result by t K^-1 grad V (the least-energy displacement that
   * changes the volume, for a symmetric system K) to enclose the rest mesh's volume, up to
   * rounding (see ElDeformInfo.volume_restored), default 0. The mesh must be closed (el_bind:
   * EL_ERR_INVALID_ARGUMENT otherwise); 1 with detail NONE is EL_ERR_INVALID_ARGUMENT. */
  int preserve_volume;
  ElProgressFn progress; /* bind progress and cancel, default NULL (none); a deform
                            never calls it */
  void *progress_user;   /* passed to progress, default NULL */
} ElParams;

/* Fills `params` with the defaults documented above. */
void el_params_default(ElParams *params);

/* ------------------------------------------------------------------------------------ */
/* Bind                                                                                 */

typedef struct ElMeshInput {
  int num_verts;
  const double *rest_co; /* 3 * num_verts, xyz interleaved */
  int num_tris;
  const int *tris;            /* 3 * num_tris vertex indices (any orientation, even mixed:
                                 DEND orients them itself); degenerate triangles are allowed
                                 (and skipped, see el_bind) */
  const unsigned char *roles; /* num_verts ElRole values */
  const double *weights;      /* num_verts weights in [0, 1] (soft penalty scale), or NULL = 1 */
  /* Several handles: num_verts entries, the handle (0 .. num_handles - 1) of each HANDLE
   * vertex (entries of other roles are not read); NULL = every HANDLE vertex is in
   * handle 0. num_handles: the number of handles (>= 1 with handle_index; 0 or 1 without).
   * Only the handle-driven calls (el_deform_affine, el_deform_handles) use them; a
   * zero-initialized field pair is the single handle of older callers. */
  const int *handle_index;
  int num_handles;
} ElMeshInput;

typedef struct ElBind ElBind; /* opaque */

/* Builds topology, Laplacian, curvature and energy, applies the constraint mode and
 * factors the system. On failure returns NULL-equivalent status, sets *r_bind = NULL,
 * fills `err` (which may be NULL) and frees everything it allocated. Vertices that belong
 * to no used triangle ("loose") are not part of the system: a deform passes them through
 * (constrained: their target; free: their rest position, or, for a vertex that sits on a
 * used vertex and is joined to it by zero-length edges of degenerate triangles, an
 * unmerged double, that vertex's result). A triangle with a repeated vertex or a
 * zero-length edge (<= 1e-6 x the longest edge of the same triangle) is unused: judged per
 * triangle, so the result does not depend on the rest of the mesh or on its units. */
ElStatus el_bind(const ElMeshInput *mesh, const ElParams *params, ElBind **r_bind, ElError *err);

void el_bind_free(ElBind *bind);

typedef struct ElBindInfo {
  int num_verts, num_tris;
  int num_fixed, num_handle, num_free, num_loose;
  int num_components;
  int symmetric;    /* the (reduced) system matrix is symmetric */
  int factorized;   /* 1 direct factor present, 0 iterative */
  int used_cholmod; /* 1 CHOLMOD (LL^T), 0 UMFPACK (LU) or none */
  int fell_back;    /* direct requested, iterative used (see fallback_reason) */
  char fallback_reason[160];
  long long system_size;   /* unknowns per coordinate */
  long long system_nnz;    /* nonzeros of the system matrix */
  long long factor_nnz;    /* nonzeros of the factor(s), 0 if none */
  size_t memory_bytes;     /* approximate memory held by the handle */
  double bind_seconds;     /* wall time of el_bind */
  double operator_seconds; /* of which: topology, Laplacian, energy, reduced system */
  double factor_seconds;   /* of which: ordering, factorization, condition estimate,
                              solve workspaces (or the iterative set-up) */
  int num_attached;        /* loose vertices that sit on a used vertex, joined to it by
                              zero-length edges (unmerged doubles): they follow it */
  int num_handles;         /* handles of the mesh input (>= 1) */
  int has_basis;           /* the affine fast path is available (linear energy, direct
                              solver; see el_deform_affine) */
  size_t basis_bytes;      /* memory of the basis (float, 16 bytes per vertex and handle) */
  double basis_seconds;    /* of bind_seconds: the basis solves (detail modes: the bind of
                              the linear start) */
  int linear_start;        /* detail_start LINEAR: a deform without a warm start begins
                              from the linear energy's solution for the same targets (bound
                              with the detail system: its factor is counted in memory_bytes);
                              0: from the identity rotations */
  int factor_deferred;     /* el_bind_import: the system is not built yet; the first
                              general-path deform builds and factors it */
  /* Fill-reducing orderings tried by the CHOLMOD analysis (EL_ORDERING_*), the factor
   * nonzeros each predicts, and the one used (the smallest factor); 0 tried for UMFPACK
   * or the iterative solver. */
  int num_orderings;
  int orderings_tried[4];
  double ordering_lnz[4];
  double ordering_seconds[4]; /* wall time of each analysis */
  int ordering_chosen;
  int single_precision; /* the direct solves read a single-precision copy of the factor (ARAP,
                           and SR-ARAP at smoothing 0: there they only precondition the
                           iteration, whose gradient stays in double, and give preserve
                           volume's direction, whose root keeps the volume exact); 0: they
                           read it in double (every other mode, and a factor with values
                           outside float's range) */
} ElBindInfo;

/* Fill-reducing orderings (ElBindInfo). The analysis tries AMD on systems of at most 300k
 * unknowns and, where CHOLMOD was built with METIS (Debian's is), the engine's nested
 * dissection: METIS vertex separators down to parts of at most 32768 unknowns, each ordered
 * by METIS_NodeND (reported as METIS when the whole system is one such part, DISSECT
 * otherwise). NESDIS is named for completeness but not tried (on the 100k and 1M bars it
 * was 3 % smaller than METIS for 1.5 times its time). */
typedef enum ElOrdering {
  EL_ORDERING_NONE = 0,
  EL_ORDERING_AMD = 1,    /* approximate minimum degree */
  EL_ORDERING_METIS = 2,  /* METIS nested dissection (METIS_NodeND) */
  EL_ORDERING_NESDIS = 3, /* CHOLMOD's nested dissection (METIS bisection + CAMD) */
  EL_ORDERING_DISSECT = 4 /* METIS separators, then METIS_NodeND on the parts (dissect.c) */
} ElOrdering;
const char *el_ordering_name(int ordering); /* "AMD", "METIS", "NESDIS", "DISSECT", "none" */

ElStatus el_bind_info(const ElBind *bind, ElBindInfo *r_info);

/* ------------------------------------------------------------------------------------ */
/* Deform                                                                               */

typedef enum ElDeformPath {
  EL_PATH_GENERAL = 0, /* a solve of the bound system (or the DEND / ARAP loop) */
  EL_PATH_FAST = 1     /* the affine basis combination, no solve */
} ElDeformPath;

typedef struct ElDeformInfo {
  int iterations;        /* iterative solver iterations (sum over coordinates), 0 direct */
  double residual;       /* final relative residual (max over coordinates), 0 direct */
  int converged;         /* iterative: reached tolerance; direct: 1 */
  int detail_iterations; /* DEND outer iterations done */
  double seconds;
  ElDeformPath path; /* which path computed the positions */
  int built_factor;  /* this call built and factored the system (first general-path
                        deform of an imported handle); it allocated */
  /* preserve_volume: the iteration's result's enclosed volume over the rest mesh's, and
   * whether the result encloses the rest volume (moved there, or already there; 0: the
   * correction's cubic has no root that it reaches monotonically, and the result is the
   * iteration's, unchanged); 0 and 0 otherwise. With the iterative solvers, iterations,
   * residual and converged then describe the correction's solve. */
  double volume_before;
  int volume_restored;
} ElDeformInfo;

/* targets: 3 * num_verts positions; only the entries of FIXED and HANDLE vertices are
 * read (free entries may hold anything, even NaN). r_positions: 3 * num_verts output, all
 * vertices (may alias targets). Never allocates. On error r_positions is left untouched.
 * Iterative solves that stop at max_iterations return EL_OK with info->converged = 0.
 * The detail modes start from the previous deform of the same handle (its rotations; with
 * the same targets its result, without a solve). info may be NULL. */
ElStatus el_deform(
    ElBind *bind, const double *targets, double *r_positions, ElDeformInfo *info, ElError *err);

/* Same, for float arrays (Blender's vertex coordinates); computation is in double. A result
 * that does not fit in a float (|x| > FLT_MAX) is EL_ERR_NONFINITE, r_positions untouched. */
ElStatus el_deform_float(
    ElBind *bind, const float *targets, float *r_positions, ElDeformInfo *info, ElError *err);

/* Forget the detail modes' warm start: the next deform starts cold (ElParams.detail_start),
 * as the first one did, so its result does not depend on what the handle deformed before. */
void el_bind_reset_warm_start(ElBind *bind);

/* ------------------------------------------------------------------------------------ */
/* Handles and the affine fast path                                                     */
/*
 * When every handle h moves its vertices by an affine map M_h (3 x 4, row-major: the
 * rotation/scale part then the translation column, 12 doubles per handle) and the fixed
 * vertices stay at rest, a linear energy's solution is linear in the 12 parameters of each
 * M_h. el_bind (detail NONE, direct solver) therefore solves, from the factor it already
 * has, 4 columns per handle: the responses to the handle's rest x, y, z and to 1, and
 * stores them in float (16 bytes per vertex and handle). A fast deform is then
 *     X'_v = X_v + sum_h B_vh (M_h - I) [X_v; 1]-weights  (a dense combination, no solve)
 * with the target of a HANDLE vertex v of weight w defined as
 *     hard:  X_v + w (M_h X_v - X_v)   (the vertex follows its handle by its weight)
 *     soft:  M_h X_v                  (w scales its penalty)
 * and FIXED vertices at rest. It equals el_deform with those targets to float rounding
 * (about 1e-7 of the bounding-box diagonal), costs O(num_verts * 4 * num_handles), runs on
 * all cores with a fixed split (bitwise the same for any thread count) and allocates
 * nothing.
 */

/* Positions for the handle maps `handle_affine` (12 * num_handles doubles), constrained
 * vertices at their bind-time positions. EL_ERR_INVALID_ARGUMENT if the handle has no
 * basis (ElBindInfo.has_basis = 0), EL_ERR_NONFINITE for a non-finite map.
 * r_positions: 3 * num_verts floats, every vertex. info->path = EL_PATH_FAST. */
ElStatus el_deform_affine(ElBind *bind,
                          const double *handle_affine,
                          float *r_positions,
                          ElDeformInfo *info,
                          ElError *err);

/* 1 if every FIXED and HANDLE vertex of `co` (3 * num_verts floats, the modifier's input)
 * is exactly at its bind-time position (as float), else 0 (also for NULL arguments).
 * Reads only the constrained vertices; like every call on a handle, not beside another call
 * on the same handle (its parallel loops keep the handle's busy-machine state). */
int el_bind_inputs_at_rest(const ElBind *bind, const float *co);

/* The modifier's call: input positions `co` (3 * num_verts floats; may alias r_positions)
 * and the handle maps. If the basis exists and el_bind_inputs_at_rest(co), the fast path;
 * otherwise the targets are formed from `co` (FIXED: co; HANDLE: hard co + w (M_h co - co),
 * soft M_h co) and the general path solves (building the factor first on an imported
 * handle, see el_bind_import). info->path says which path ran. */
ElStatus el_deform_handles(ElBind *bind,
                           const float *co,
                           const double *handle_affine,
                           float *r_positions,
                           ElDeformInfo *info,
                           ElError *err);

/* ---- saving the basis (e.g. in a .blend) --------------------------------------------- */
/*
 * The basis as one float array: an 8-word header (words stored bit for bit in the float
 * slots: magic, format version, num_verts, num_handles, constraint mode, a 64-bit key of
 * the mesh input and the linear parameters, 0) followed by num_verts * 4 * num_handles
 * values. el_bind_import checks every header word against the mesh and parameters it is
 * given and the count against the real array size, so a basis of another mesh, other
 * groups or other settings is refused (EL_ERR_SIZE_MISMATCH) instead of used.
 */

/* Floats of the basis's header. */
#define EL_BASIS_HEADER 8
/* The most handles a mesh input may have: more would make the basis (16 bytes per vertex and
 * handle) larger than any mesh it could serve; it also keeps 4 * num_handles well inside an
 * int. */
#define EL_MAX_HANDLES 4096

/* Floats of the exported basis of a bind of num_verts vertices and num_handles handles (0:
 * one, the HANDLE role without handle_index), what el_basis_size returns for it. Inline, so
 * that a reader of saved bind data (Blender's .blend reader) checks a basis's length without
 * linking the engine. */
static inline long long el_basis_count(int num_verts, int num_handles)
{
  return EL_BASIS_HEADER +
         (long long)num_verts * 4 * (long long)(num_handles > 1 ? num_handles : 1);
}

/* Threads of this handle's per-vertex loops: 0 = OpenMP's default (all cores; the default),
 * 1 = none, n = at most n. The positions are the same bits for any value. On a busy machine
 * (more runnable threads than cores), where a parallel loop would wait for a thread that is
 * not running, the handle uses fewer threads by itself for a while. The fast path's combination of
 * the basis runs on the calling thread whatever the value: it is bound by memory bandwidth, which
 * one core fills (bench/README.md). */
void el_bind_set_threads(ElBind *bind, int threads);

/* Number of floats of the exported basis, 0 if the handle has none. */
size_t el_basis_size(const ElBind *bind);

/* Writes the basis into r_basis (count must equal el_basis_size). */
ElStatus el_basis_export(const ElBind *bind, float *r_basis, size_t count, ElError *err);

/* A handle for the same mesh and parameters as the el_bind that exported `basis`, made
 * without factoring: the fast path works at once; the system is built and factored only
 * when a general-path deform first needs it (ElDeformInfo.built_factor, and
 * ElBindInfo.factor_deferred until then). count: the real number of floats in `basis`. */
ElStatus el_bind_import(const ElMeshInput *mesh,
                        const ElParams *params,
                        const float *basis,
                        size_t count,
                        ElBind **r_bind,
                        ElError *err);

/* ------------------------------------------------------------------------------------ */
/* Building blocks, exposed for tests, the CLI and diagnostics. All allocate nothing the
 * caller must free except where stated; all validate their input like el_bind.        */

/* Opaque CSC sparse matrix (values double). */
typedef struct ElSparse ElSparse;
void el_sparse_free(ElSparse *m);
int el_sparse_rows(const ElSparse *m);
int el_sparse_cols(const ElSparse *m);
long long el_sparse_nnz(const ElSparse *m);
double el_sparse_get(const ElSparse *m, int row, int col); /* 0 if not stored */
/* y = M x (x has cols entries, y rows entries). */
void el_sparse_mul_vec(const ElSparse *m, const double *x, double *y);

/* The Laplacian of the given type on a mesh (roles/weights ignored). Caller frees. */
ElStatus el_laplacian(const ElMeshInput *mesh, ElLaplacian type, ElSparse **r_L, ElError *err);

/* The energy operator A of `params` (constraints ignored). Caller frees. */
ElStatus el_energy_operator(const ElMeshInput *mesh,
                            const ElParams *params,
                            ElSparse **r_A,
                            ElError *err);

/* Per-vertex curvature of the rest mesh, each array num_verts long (any may be NULL):
 * mean curvature H = |Lvor X| / 2 from the cotangent/Voronoi Laplacian, signed positive
 * where Lvor X points against the area-weighted vertex normal (a sphere with outward
 * triangles has H = +1/r); Gaussian curvature K by angle defect over the mixed area
 * (boundary vertices use pi instead of 2 pi); G = max(H^2 - K, 0), set to 0 on boundary
 * and loose vertices; the mixed Voronoi area A_i. */
ElStatus el_curvature(
    const ElMeshInput *mesh, double *r_H, double *r_K, double *r_G, double *r_area, ElError *err);

/* The engine's monotonic wall clock in seconds (the one behind ElBindInfo and ElDeformInfo),
 * for clients that time their own work the same way. */
double el_now_seconds(void);

/* ------------------------------------------------------------------------------------ */
/* Measures of a deformation                                                            */

typedef struct ElMeasure {
  /* sum over directed 1-ring edges |e'_ij - R_i e_ij|^2 / sum |e_ij|^2, R_i the best proper
   * rotation of vertex i's 1-ring (uniform weights): 0 for a rigid motion */
  double rigidity_error;
  int closed;              /* every edge of a used triangle has exactly two triangles */
  double volume_ratio;     /* closed: enclosed volume deformed / rest; otherwise 0 */
  double mean_edge_change; /* mean over unique edges of |l' - l| / l */
} ElMeasure;

/* Compares `deformed_co` (3 * num_verts) with the rest mesh `rest` (roles and weights are
 * not read). Triangles unused by el_bind (degenerate) are skipped; loose vertices too. */
ElStatus el_measure(const ElMeshInput *rest,
                    const double *deformed_co,
                    ElMeasure *r_measure,
                    ElError *err);

#ifdef __cplusplus
}
#endif

#endif /* ELASTICA_H */
