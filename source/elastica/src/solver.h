/*
 * solver.h - declarations shared by the bind/solve side of the engine (partition.c,
 * hard.c, soft.c, csc.c, direct.c, iterative.c, dend.c, bind.c, deform.c). Not installed;
 * builds on internal.h, which stays the contract with the operator side.
 *
 * Conventions used throughout:
 *  - "constrained" vertex: FIXED or HANDLE and part of a triangle; "free": FREE and part of
 *    a triangle; "loose": in no triangle (not part of any system, passed through).
 *  - The per-coordinate unknown vector has `n` entries (hard: free vertices; soft: all
 *    non-loose vertices). Three right-hand sides / solutions are stored column-major as
 *    one n x 3 block: value of coordinate k of unknown i at [k * n + i].
 *  - Matrices are cholmod_sparse, stype 0, packed, sorted (as in internal.h).
 */
#ifndef ELASTICA_SOLVER_H
#define ELASTICA_SOLVER_H

#include "internal.h"

#include <stdint.h>

#include <limits.h>
#include <suitesparse/umfpack.h>

/* ---- threads.c: BLAS / OpenMP thread counts around CHOLMOD calls ------------------------ */

/* A busy machine, seen from the parallel loops (contention.c): when a loop's worker thread
 * starts or runs late, its core is running something else (another program, or another of
 * the caller's threads: Blender evaluating another object), and every parallel loop then
 * waits for a scheduler time slice. After EL_LATE_STRIKES late loops among the last
 * EL_LATE_WINDOW parallel loops (within EL_LATE_BACKOFF seconds), the loops use half the late
 * loop's threads (on 2 cores: the calling thread alone) for EL_LATE_BACKOFF seconds, then try
 * all of them again. Per handle; read and written only by the thread that calls the loops (a
 * handle is used by one thread at a time, el_bind_inputs_at_rest included). */
typedef struct ElContention {
  double reduced_until; /* el_now_seconds() until which the loops use at most `team` */
  int team;             /* that many: half the team of the loop that made the count, >= 1 */
  unsigned late_mask;   /* the last EL_LATE_WINDOW parallel loops: bit 0 the newest, set if a
                           thread of it was late */
  double last_note;     /* when the newest of them started */
  long spells;          /* how often the loops were reduced */
} ElContention;
/* A thread this long (seconds) not running between the loop's start and its own end was
 * late: waking a spinning worker takes microseconds and a sleeping one about 0.1 ms, while a
 * worker whose core runs another thread waits for a time slice (milliseconds). Measured on
 * the 100k bar's ARAP deform: idle, 484 of 500 loops started within 10 us and none between 0.3
 * and 1 ms; with one busy process on the other core, 181 of 500 started 1-10 ms late, 117 of
 * them 3 ms or more. In Blender's own bench (100k bar, ARAP and linear, idle machine) 44 of
 * the loops lost 1.0-5.6 ms (Blender's own threads, the virtual machine), 6 of them over 3 ms:
 * with 1 ms and 2 strikes that sent the loops to one thread 4 times in a minute (each time for
 * a second of frames 1.6 times as slow); with 3 ms and 3 strikes, never. */
#define EL_LATE_START 3.0e-3
#define EL_LATE_WINDOW 8
#define EL_LATE_STRIKES 3
#define EL_LATE_BACKOFF 1.0
/* Notes one parallel loop of `team` threads that started at `now` and whose latest thread
 * lost `late` seconds (NaN: prompt); 1 if the loops are now reduced. */
int el_contention_note(ElContention *c, double late, double now, int team);
/* The threads a loop may use at `now`, of `count`. */
int el_contention_team(const ElContention *c, double now, int count);
/* clock.c: the calling thread's CPU time in seconds, NaN if it cannot be read (the wall clock
 * beside it is el_now_seconds, elastica.h). */
double el_thread_cpu_seconds(void);

typedef struct ElThreads {
  void (*blas_set)(int); /* openblas_set_num_threads, or NULL if BLAS is not OpenBLAS */
  int (*blas_get)(void);
  int loop_threads;  /* el_bind_set_threads: 0 OpenMP's default, else at most this many */
  long parallel_min; /* loops shorter than this run on one thread (EL_PARALLEL_MIN; the
                        tests lower it to run the parallel split on small meshes) */
  long combine_min;  /* the same for the fast path's combination (EL_COMBINE_PARALLEL_MIN) */
  /* the handle's busy-machine state (ElContention), or NULL: the loops always split */
  ElContention *contention;
} ElThreads;
typedef struct ElThreadsSaved {
  int blas, omp; /* the counts before el_threads_pin (0: not known) */
  int levels;    /* OpenMP's max active levels before it (-1: not changed) */
} ElThreadsSaved;
/* The fixed thread count of the engine's CHOLMOD/BLAS calls (factorization and solves):
 * one, so that results do not depend on the machine (see threads.c). */
#define EL_CHOLMOD_THREADS 1

/* Per-vertex loops run in parallel only from this many iterations on. A parallel loop
 * waits for its slowest thread; on a busy machine (more runnable threads than cores) that
 * can be a scheduler time slice (milliseconds), while a pass over 100k vertices takes a
 * fraction of a millisecond on one core. So meshes up to about 250k vertices stay on one
 * thread, and 1M-vertex ones are split. The split never changes a result. */
#define EL_PARALLEL_MIN 262144

/* On machines of at most EL_COMBINE_SERIAL_PROCS processors the fast path's combination
 * (basis.c) stays on the calling thread at every size: it is bound by memory bandwidth,
 * which one core fills here. In the patched Blender (2 cores,
 * load 3.5-4) one thread took 2.25 ms a frame at 1M vertices, the numpy copy of the same
 * bytes 2.28 ms; split over 2 threads, 6.3 ms (median; fastest 1.56 ms against one
 * thread's 1.64 ms); at 400k 0.84 ms against 6.4 ms. The split gives the same bits; tests
 * lower this to run it. On a machine of more than EL_COMBINE_SERIAL_PROCS processors, where
 * one core does not fill the memory bandwidth (typically 10-20 GB/s a core against 40-100 a
 * socket), the combination splits from EL_PARALLEL_MIN vertices like the other loops. */
#define EL_COMBINE_PARALLEL_MIN LONG_MAX
#define EL_COMBINE_SERIAL_PROCS 2

/* Runs fn(ctx, lo, hi) over a fixed split of [0, n): with T threads (n >= t->parallel_min,
 * OpenMP on, more than one thread allowed by t->loop_threads, OpenMP and, on a busy machine,
 * t->contention: contention.c), thread i gets
 * [n i / T, n (i + 1) / T); otherwise one call fn(ctx, 0, n). A result computed per index
 * never depends on the split. */
typedef void (*ElRangeFn)(void *ctx, long lo, long hi);
void el_parallel_range(const ElThreads *t, long n, ElRangeFn fn, void *ctx);
/* The same for loops whose items cost about `weight` times a fast-path item (the detail
 * modes' local steps: a rotation fit per vertex), split from n * weight >= parallel_min. */
void el_parallel_range_weighted(const ElThreads *t, long n, long weight, ElRangeFn fn, void *ctx);
/* Sets *flag to 1 from any thread (an OR reduction with a schedule-free result). */
static inline void el_flag_set(int *flag)
{
  __atomic_store_n(flag, 1, __ATOMIC_RELAXED);
}
/* Raises *bits to at least `bits` from any thread (a max reduction with a schedule-free
 * result): for the bit patterns of non-negative doubles, whose integer order is theirs, a
 * NaN above every number. */
static inline void el_max_bits(uint64_t *bits_max, uint64_t bits)
{
  uint64_t seen = __atomic_load_n(bits_max, __ATOMIC_RELAXED);
  while (bits > seen && !__atomic_compare_exchange_n(
                            bits_max, &seen, bits, 1, __ATOMIC_RELAXED, __ATOMIC_RELAXED)) {
  }
}

void el_threads_init(ElThreads *t);
ElThreadsSaved el_threads_pin(const ElThreads *t, int count);
void el_threads_restore(const ElThreads *t, ElThreadsSaved saved);

/* ---- handles.c: several handles --------------------------------------------------------- */

/* Checks handle_index / num_handles of a validated mesh (EL_ERR_INVALID_ARGUMENT naming
 * the vertex); *r_num_handles = the number of handles (>= 1). */
ElStatus el_handles_validate(const ElMeshInput *mesh, int *r_num_handles, ElError *err);
/* The handle of HANDLE vertex v (0 without handle_index). */
static inline int el_handle_of(const ElMeshInput *mesh, int v)
{
  return mesh->handle_index ? mesh->handle_index[v] : 0;
}
/* 64-bit key of everything the basis depends on: the mesh input (coordinates, triangles,
 * roles, weights, handles) and the linear parameters (Laplacian, energy, stretch, bend,
 * constraint mode, soft strength). */
unsigned long long el_basis_key(const ElMeshInput *mesh, const ElParams *params);

/* ---- partition.c ---------------------------------------------------------------------- */

typedef struct ElPartition {
  int num_verts;
  int num_fixed, num_handle; /* constrained (in a triangle) vertices of each role */
  int num_con;               /* num_fixed + num_handle */
  int num_free;              /* free vertices in a triangle */
  int num_active;            /* num_con + num_free: vertices in a triangle */
  int num_loose;             /* vertices in no triangle (whatever their role) */
  int num_components;
  int *con_verts;    /* num_con vertex indices, ascending */
  int *free_verts;   /* num_free vertex indices, ascending */
  int *active_verts; /* num_active vertex indices, ascending */
  /* per vertex: index into con_verts (constrained), free_verts (free) or -1 (loose) */
  int *vert_slot;
  /* per vertex: index into active_verts or -1 (loose) */
  int *active_slot;
  /* per vertex: its role if FIXED or HANDLE (loose ones included: their target is read),
   * 0 if FREE */
  unsigned char *reads_target;
} ElPartition;

/* Builds the partition and checks that every connected component holds at least one
 * anchoring vertex. A constrained vertex anchors its component; with soft constraints
 * (`soft_weights` != NULL, the mesh weights) only one with weight > 0 does, since a zero
 * penalty does not remove the translation null space of A.
 * Errors: EL_ERR_NO_CONSTRAINT (no anchoring vertex at all), EL_ERR_UNCONSTRAINED_COMPONENT
 * (names a vertex of the component and its size), EL_ERR_NO_MEMORY. */
ElStatus el_partition_build(const ElTopology *topo,
                            const unsigned char *roles,
                            const double *soft_weights,
                            int soft,
                            ElPartition *r_part,
                            ElError *err);
void el_partition_free(ElPartition *part);

/* ---- csc.c: allocation-free kernels on cholmod_sparse (stype 0, CSC) ------------------- */

/* y = A x */
void el_csc_mul(const cholmod_sparse *A, const double *x, double *y);
/* y = A^T x */
void el_csc_mul_t(const cholmod_sparse *A, const double *x, double *y);
/* diag[i] = A(i, i) (0 if not stored), i < min(nrow, ncol) */
void el_csc_diag(const cholmod_sparse *A, double *diag);
/* mean of |A(i,i)| over the listed indices (all if idx == NULL, count = ncol) */
double el_csc_mean_abs_diag(const cholmod_sparse *A, const int *idx, int count);

/* ---- hard.c / soft.c: the system matrices --------------------------------------------- */

typedef struct ElSystem {
  int soft;                 /* 0 hard, 1 soft */
  long long n;              /* unknowns per coordinate */
  cholmod_sparse *M;        /* n x n system matrix (owned) */
  cholmod_sparse *B;        /* hard: n x num_con coupling K_fc (owned); soft: NULL */
  double *penalty;          /* soft: n entries, scale * w_i on constrained, 0 on free */
  double penalty_scale;     /* soft: lambda * mean|diag A| */
  const int *unknown_verts; /* borrowed from the partition: vertex of each unknown */
} ElSystem;

/* Hard reduction of the operator K (num_verts square): M = K_ff, B = K_fc. */
ElStatus el_system_build_hard(const cholmod_sparse *K,
                              const ElPartition *part,
                              ElSystem *r_sys,
                              cholmod_common *cc,
                              ElError *err);
/* Soft penalty: M = K_aa + lambda * mean|diag A_aa| * P over the active vertices. */
ElStatus el_system_build_soft(const cholmod_sparse *K,
                              const cholmod_sparse *A,
                              const ElPartition *part,
                              const double *weights,
                              double lambda,
                              ElSystem *r_sys,
                              cholmod_common *cc,
                              ElError *err);
void el_system_free(ElSystem *sys, cholmod_common *cc);

/* Right-hand side of the constraints, n x 3 column-major, from the constrained
 * displacements dc (num_con x 3 column-major, d_c = C - X_c):
 *   hard: rhs = -B d_c ;  soft: rhs_i = penalty_i * d_c(slot of i) on constrained rows. */
void el_system_constraint_rhs(const ElSystem *sys,
                              const ElPartition *part,
                              const double *dc,
                              double *rhs);

/* ---- dissect.c: the nested dissection ordering ----------------------------------------- */

/* perm (M->ncol entries) = a fill-reducing ordering of the graph of M's upper triangle
 * (stype 1 view of M): METIS vertex separators until the parts have at most leaf_max
 * nodes, each part then ordered by METIS_NodeND; separators after the parts they split.
 * Progress: stage ORDERING from within_lo to within_hi, before every METIS call.
 * Returns 1 on success; 0 with cc->status set on failure (CHOLMOD_NOT_INSTALLED without
 * METIS) or with *r_cancelled = 1 when the callback cancelled. */
int el_dissect_order(const cholmod_sparse *M,
                     SuiteSparse_long leaf_max,
                     ElProgress *progress,
                     double within_lo,
                     double within_hi,
                     SuiteSparse_long *perm,
                     int *r_cancelled,
                     cholmod_common *cc);

/* ---- supernodal.c: the three-coordinate solve with a supernodal CHOLMOD LL^T factor ---- */

/* Columns handled together in the updates below a supernode's diagonal block (the rows'
 * values are loaded and stored once per group instead of once per column). */
#define EL_SUPERNODAL_GROUP 4

typedef struct ElSupernodal {
  const cholmod_factor *L; /* borrowed; NULL when not set up */
  float *single;           /* L's values in single precision (el_supernodal_use_single), or NULL:
                            * the solves read L's own values */
  double *work;            /* 3 n: P b, coordinates interleaved */
  double *gather;          /* 2 x 3 x stride: one supernode's rows, per coordinate, per range */
  size_t stride;           /* the most rows of a supernode */
  /* The two independent ranges of supernodes [0, a_end) and [a_end, b_end) below the top
   * [b_end, nsuper), whose first column is top_col (b_end = 0: no split); their forward
   * updates of the top's rows (2 x 3 x (n - top_col)); the ranges' work (values stored). */
  size_t a_end, b_end, top_col;
  double *top_update;
  double range_work;
  size_t bytes; /* of the workspaces above */
} ElSupernodal;

/* 1 if L is a supernodal, real, double LL^T factor with a permutation. */
int el_supernodal_applies(const cholmod_factor *L);
/* Allocates the workspaces for L (which must outlive s); 0 when out of memory. */
int el_supernodal_init(ElSupernodal *s, const cholmod_factor *L);
void el_supernodal_free(ElSupernodal *s);
/* From now on the solves read a single-precision copy of L's values (made here; the
 * arithmetic stays in double): A^-1 is then replaced by the exact inverse of a symmetric
 * positive definite matrix within float's rounding of A, half the bytes a solve reads. For
 * solves that are a preconditioner only (ARAP's quasi-Newton directions, quasi_newton.c). Returns
 * 0, and the solves stay in double, when out of memory or when a value does not fit a float. */
int el_supernodal_use_single(ElSupernodal *s);
/* Back to L's own values (frees the copy; the tests compare the two precisions). */
void el_supernodal_use_double(ElSupernodal *s);
/* x = A^-1 b for the n x 3 column-major b (A = L L^T with L's permutation), the two ranges
 * on two threads where threads allow it (threads NULL: one thread; the bits are the same);
 * allocates nothing. b and x may be the same array. */
void el_supernodal_solve3(ElSupernodal *s, const ElThreads *threads, const double *b, double *x);

/* ---- direct.c: factor once, solve without allocation ---------------------------------- */

typedef enum ElDirectKind {
  EL_DIRECT_NONE = 0,
  EL_DIRECT_CHOLMOD,
  EL_DIRECT_UMFPACK
} ElDirectKind;

typedef struct ElDirect {
  ElDirectKind kind;
  long long n;
  const cholmod_sparse *A; /* borrowed system matrix (UMFPACK solve refines with it) */
  /* CHOLMOD */
  cholmod_factor *L;
  cholmod_dense *B, *X, *Y, *E; /* n x 3 rhs, solution and solve2 workspaces */
  ElSupernodal super;           /* the per-deform solve with a supernodal factor */
  /* UMFPACK */
  void *numeric;
  double control[UMFPACK_CONTROL];
  double info[UMFPACK_INFO];
  SuiteSparse_long *Wi; /* n */
  double *W;            /* 5 n (iterative refinement) */
  long long factor_nnz;
  size_t factor_bytes; /* UMFPACK numeric object; CHOLMOD counted via cc->memory_inuse */
  double rcond;
  int cholmod_not_posdef; /* CHOLMOD was tried first and refused the matrix */
  /* CHOLMOD analysis: orderings tried (EL_ORDERING_*), their predicted factor nonzeros,
   * the one kept */
  int num_orderings;
  int orderings_tried[4];
  double ordering_lnz[4];
  double ordering_seconds[4];
  int ordering_chosen;
} ElDirect;

/* Factors A (n x n). symmetric: try CHOLMOD LL^T on the upper triangle, fall back to
 * UMFPACK if not positive definite; else UMFPACK. Performs one warm-up solve so that the
 * solve workspaces exist before the first deform.
 * Errors: EL_ERR_SINGULAR, EL_ERR_NO_MEMORY (with the size), EL_ERR_FACTORIZATION. */
ElStatus el_direct_factor(
    ElDirect *d, const cholmod_sparse *A, int symmetric, cholmod_common *cc, ElError *err);
/* The same, reporting progress (stages ORDERING and FACTORIZATION; may return
 * EL_ERR_CANCELLED, everything freed) through `progress` (may be NULL). The CHOLMOD
 * analysis tries AMD and METIS (if CHOLMOD has it) and keeps the ordering with the
 * fewest factor nonzeros; d->orderings records them. */
ElStatus el_direct_factor_watched(ElDirect *d,
                                  const cholmod_sparse *A,
                                  int symmetric,
                                  ElProgress *progress,
                                  cholmod_common *cc,
                                  ElError *err);
/* sol = A^-1 rhs for the three columns (n x 3, column-major). Never allocates. */
ElStatus el_direct_solve(
    ElDirect *d, const double *rhs, double *sol, cholmod_common *cc, ElError *err);
/* sol = A^-1 rhs for ncols columns (n x ncols, column-major) of a CHOLMOD factor, in one
 * solve; allocates (bind-time use: the basis). */
ElStatus el_direct_solve_block(
    ElDirect *d, const double *rhs, double *sol, int ncols, cholmod_common *cc, ElError *err);
void el_direct_free(ElDirect *d, cholmod_common *cc);

/* umfpack_error.c: the one translation of a failed UMFPACK call (its status, and its Info
 * array for the memory estimate, may be NULL) into an ElError: EL_ERR_NO_MEMORY,
 * EL_ERR_SINGULAR or EL_ERR_FACTORIZATION, the message naming what failed (printf-style,
 * "the UMFPACK factorization of the %lld x %lld system"). Returns the status. */
ElStatus el_umfpack_error(
    SuiteSparse_long status, const double *info, ElError *err, const char *what_fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;

/* ---- iterative.c: GMRES (hard) / LSQR (soft) ------------------------------------------ */

typedef struct ElIterative {
  int method; /* 0 GMRES(m) with Jacobi right preconditioning, 1 LSQR */
  int n;
  int m; /* GMRES restart length */
  double tolerance;
  int max_iterations;
  const cholmod_sparse *A; /* borrowed */
  double *inv_diag;        /* GMRES: n, Jacobi preconditioner (1 where diag is 0) */
  double *V;               /* GMRES: n x (m + 1) Krylov basis */
  double *H;               /* GMRES: (m + 1) x m Hessenberg */
  double *cs, *sn, *g, *y; /* GMRES: Givens rotations, rhs, coefficients */
  double *w, *z;           /* n each: scratch */
  double *u, *v, *p, *r;   /* LSQR: n each */
  size_t bytes;
} ElIterative;

typedef struct ElIterativeResult {
  int iterations;  /* summed over the three coordinates */
  double residual; /* max relative residual |b - A x| / |b| over the coordinates */
  int converged;   /* all three reached the tolerance */
} ElIterativeResult;

ElStatus el_iterative_setup(ElIterative *it,
                            const cholmod_sparse *A,
                            int lsqr,
                            double tolerance,
                            int max_iterations,
                            ElError *err);
/* Solves A x = b for the three columns; x holds the warm start on input and the solution
 * on output (n x 3, column-major). Never allocates. Accumulates into *res, which the
 * caller starts at {0, 0.0, 1}: iterations added, residual = max, converged = and. */
void el_iterative_solve(ElIterative *it, const double *b, double *x, ElIterativeResult *res);
void el_iterative_free(ElIterative *it);

/* ---- detail.c (detail.h), dend.c, arap.c: the detail-preserving modes ------------------- */

/* DEND (dend.c, thesis IV.2.1.1): the cross-product fit of the rest Laplacian coordinates. */
typedef struct ElDend {
  const int *tris;         /* borrowed from ElDetailState */
  const int *corner_start; /* borrowed: vertex -> corners CSR */
  const int *corners;      /* borrowed */
  double *mu;              /* per entry of `corners` */
  double *d0;              /* 3 * num_verts: sum_c mu_c n_c on the rest mesh (interleaved) */
  signed char *orient;     /* num_tris: each triangle's orientation sign (orientation.c) */
  double strength;         /* lambda_2 * s, absolute */
} ElDend;

/* ARAP and SR-ARAP (arap.c). */
typedef struct ElArap {
  /* num_verts square, the rigidity weights w_ij >= 0 as a Laplacian: W_ij = -w_ij,
   * W_ii = sum_j w_ij (owned); also the system operator of the global step */
  cholmod_sparse *W;
  double smoothing; /* SR-ARAP: rotation_smoothing * mean vertex area; 0 for ARAP */
  /* ARAP, SR-ARAP: the local step's own numbering, the slots (arap_order.c), or all NULL
   * where the mesh's vertex order is as local (and for DEND). When set, the rotations, the
   * per-vertex scratch and the correction are stored by slot. */
  int *order;         /* num_verts: the vertex in each slot */
  int *unknown_slot;  /* unknowns: the slot of each */
  cholmod_sparse *Wl; /* W renumbered by slot */
  double *rest_l;     /* 3 * num_verts: the rest positions by slot */
  double *X_l;        /* 3 * num_verts: the local step's positions by slot */
  size_t order_bytes;
} ElArap;

/* anderson.c: Anderson acceleration of a fixed-point iteration x <- G(x) of length len. */
typedef struct ElAnderson {
  int depth; /* m, the number of kept differences */
  size_t len;
  int count, head; /* kept columns, next ring slot */
  int have_prev;
  double *dF, *dG; /* depth * len: residual and image differences */
  double *f_prev, *g_prev;
  double *gram, *gamma;
  size_t bytes;
} ElAnderson;

ElStatus el_anderson_init(ElAnderson *aa, int depth, size_t len, ElError *err);
void el_anderson_free(ElAnderson *aa);
void el_anderson_reset(ElAnderson *aa);
/* x_out = the accelerated next iterate from x and g = G(x) (x_out may not alias x or g). */
void el_anderson_step(ElAnderson *aa, const double *x, const double *g, double *x_out);

/* lbfgs.c: the limited-memory BFGS product with a factored initial inverse Hessian. */
typedef struct ElLbfgs {
  int depth; /* m, the number of kept pairs */
  size_t len;
  int count, head; /* kept pairs, next ring slot */
  double *s, *y;   /* (depth + 1) * len: position and gradient differences */
  int *block;      /* depth + 1: the block of s and y of each ring slot, then the spare's */
  double *rho;     /* depth: 1 / (y . s) */
  double *alpha;   /* depth: the first loop's coefficients, read by the second */
  size_t bytes;
} ElLbfgs;

ElStatus el_lbfgs_init(ElLbfgs *lb, int depth, size_t len, ElError *err);
void el_lbfgs_free(ElLbfgs *lb);
void el_lbfgs_reset(ElLbfgs *lb);
/* Keeps the pair (x_new - x_old, g_new - g_old) if it satisfies the curvature condition
 * y . s > 1e-12 |y| |s| (returns 1), else keeps nothing (returns 0). */
int el_lbfgs_push(ElLbfgs *lb,
                  const double *x_new,
                  const double *x_old,
                  const double *g_new,
                  const double *g_old);
/* H g = second_loop(H_0 first_loop(g)): q = g is overwritten by the first loop; the caller
 * applies H_0 to it, and the second loop turns that, in place, into H g. */
void el_lbfgs_first_loop(ElLbfgs *lb, double *q);
void el_lbfgs_second_loop(const ElLbfgs *lb, double *r);

typedef struct ElDetailState {
  ElDetail mode;
  int num_verts;
  int max_outer;        /* detail_iterations */
  double stop_distance; /* detail_tolerance * bbox diagonal */
  int *tris;            /* DEND: copy of the triangles (3 * num_tris); NULL for ARAP */
  int *corner_start;    /* DEND: vertex -> corners CSR (num_verts + 1); NULL for ARAP */
  int *corners;         /* DEND: 3 * num_tris; NULL for ARAP */
  double *rot;          /* 9 * num_verts per-vertex rotations, row-major (the local step's) */
  double *rot_plain;    /* 9 * num_verts: the rotations of the plain step's iterate */
  double *rot_cand;     /* 9 * num_verts: the rotations of the accelerated candidate */
  double *per_vertex;   /* 2 * num_verts scratch: per-vertex energies and their scales, each
                         * summed serially */
  double *cur;          /* n x 3 the accepted iterate (displacements of the unknowns) */
  double *cand;         /* n x 3 the accelerated candidate */
  /* detail_iterations: the merit of the accepted iterate after each solve but the last (for
   * tests and diagnostics; ARAP's never increases) */
  double *merit_trace;
  ElAnderson aa;
  ElLbfgs qn;        /* ARAP: the quasi-Newton iteration's history */
  double *grad;      /* ARAP: n x 3 gradient of the merit at ds->cur */
  double *grad_prev; /* ARAP: n x 3 gradient at the previous iterate */
  double *corr;      /* 3 * num_verts, column-major: correction of the right-hand side */
  double *prev;      /* DEND: 3 * num_verts scratch of its bind; NULL for ARAP */
  double *warm;      /* 3 * num_verts result of the previous deform (interleaved) */
  double *last_rhs;  /* n x 3: the previous deform's constraint right-hand side */
  int have_warm;
  ElDend dend;
  ElArap arap;
  ElVolume volume;      /* preserve_volume (volume.c); tris NULL when off */
  double volume_before; /* the last deform's ElDeformInfo.volume_before and volume_restored */
  int volume_restored;
  size_t bytes;
} ElDetailState;

/* Bind-time part. Builds the operator of the mode: r_A (its mean diagonal scales soft
 * penalties) and r_K (the matrix that is reduced or penalized), r_K == r_A except for DEND;
 * the caller frees both (once if equal). NONE: the linear energy; DEND: A the energy, K =
 * A + strength L^T L; ARAP / SR-ARAP: A = K = W. Everything a deform needs is allocated
 * here. Progress (stage OPERATORS, may cancel: EL_ERR_CANCELLED) between the Laplacian and
 * the energy. On failure frees what it made. */
ElStatus el_detail_setup(ElDetailState *ds,
                         const ElTopology *topo,
                         const double *rest,
                         const ElParams *params,
                         const ElPartition *part,
                         ElProgress *progress,
                         cholmod_sparse **r_A,
                         cholmod_sparse **r_K,
                         cholmod_common *cc,
                         ElError *err);
void el_detail_free(ElDetailState *ds, cholmod_common *cc);
/* 1 where a detail mode's deform iterates by quasi-Newton (quasi_newton.c): its gradient is exact
 * and the bind's solves are only the iteration's preconditioner. */
int el_detail_uses_quasi_newton(const ElDetailState *ds);

/* dend.c: mu and d0 from the Laplacian L (read only), the rigidity weights W (arap.c), and
 * r_K = A + strength W (caller frees). */
ElStatus el_dend_setup(ElDetailState *ds,
                       const ElTopology *topo,
                       const double *rest,
                       const cholmod_sparse *A,
                       const cholmod_sparse *L,
                       const ElPartition *part,
                       double detail_strength,
                       cholmod_sparse **r_K,
                       cholmod_common *cc,
                       ElError *err);
void el_dend_free(ElDend *dd);
/* out_rot = Q_i of the positions X (thesis eqs. (67)-(68) and the tangent fit). Returns
 * sum_i sum_j w_ij |e'_ij - Q_i e_ij|^2, the merit of the iterate. */
double el_dend_rotations(const ElDetailState *ds,
                         const ElThreads *threads,
                         const double *rest,
                         const double *X,
                         double *out_rot);

/* arap.c */
/* W from the rest mesh (clamped cotangent weights); ds->arap.W owns it. */
ElStatus el_arap_setup(ElDetailState *ds,
                       const ElTopology *topo,
                       const double *rest,
                       double rotation_smoothing,
                       cholmod_common *cc,
                       ElError *err);
void el_arap_free(ElArap *ar, cholmod_common *cc);
/* The local step: out_rot = the best proper rotation of every vertex's weighted 1-ring of the
 * positions X (SR-ARAP: plus the smoothing towards the neighbours' prev_rot, a Jacobi sweep),
 * each found from its own prev_rot (el_best_rotation_near).
 * Returns the energy sum_i sum_j w_ij |e'_ij - R_i e_ij|^2 (+ SR-ARAP's smoothing term with
 * the neighbours' prev_rot) of X with out_rot, and in *r_scale the sum of the squares it is
 * the difference of (sum w (|e'|^2 + |e|^2) + ...): its rounding error is a few units in the
 * last place of *r_scale, which is far above the energy itself near a rigid motion. */
double el_arap_fit_rotations(const ElDetailState *ds,
                             const ElThreads *threads,
                             const double *rest,
                             const double *X,
                             const double *prev_rot,
                             double *out_rot,
                             double *r_scale);
/* arap_order.c */
/* The slots if they are more local than the vertex order (see the file comment); ar->W set.
 * Errors: EL_ERR_NO_MEMORY. */
ElStatus el_arap_order_setup(ElArap *ar,
                             const ElPartition *part,
                             int soft,
                             const double *rest,
                             cholmod_common *cc,
                             ElError *err);
void el_arap_order_free(ElArap *ar, cholmod_common *cc);
/* ar->X_l = the positions X (vertex order, interleaved), by slot. */
void el_arap_gather_all(ElArap *ar, const ElThreads *threads, const double *X, int num_verts);
/* ar->X_l at the unknowns' slots = rest + x (n x 3, column-major, the system's order). */
void el_arap_gather_unknowns(ElArap *ar, const ElThreads *threads, const double *x, int n);

/* corr_i = scale sum_j (w_ij / 2) (R_i + R_j - 2 I) (x_i - x_j) for every vertex,
 * column-major, R = ds->rot: the global step's right-hand side b(R) minus b(I) = W X. */
void el_arap_correction(ElDetailState *ds,
                        const ElThreads *threads,
                        const double *rest,
                        double scale);

/* ---- basis.c: the affine fast path ------------------------------------------------------ */

typedef struct ElBasis {
  int num_verts, num_handles;
  int soft;
  unsigned long long key; /* el_basis_key of the bind */
  /* num_verts rows of 4 * num_handles floats: X'_v - X_v = sum_h,j rows[v][4h + j] *
   * (M'_h - I)[k][j] for coordinate k, j over (x, y, z, 1), M'_h the map in coordinates
   * centred on `origin` */
  float *rows;
  double origin[3];    /* the centre of the rest bounding box */
  float *rest;         /* 3 * num_verts rest positions as float (output base, at-rest test) */
  float *weight;       /* num_verts hard-mode handle weights (NULL: all 1, or soft) */
  int *handle_of;      /* num_verts handle of each HANDLE vertex (NULL: all in handle 0) */
  unsigned char *role; /* num_verts roles */
  int *con_verts;      /* num_con FIXED and HANDLE vertices (loose ones included) */
  int num_con;
  float *coef; /* 16 * num_handles: per basis column q the 4 floats ((M' - I)[0..2][j], 0),
                 filled per fast deform */
  size_t bytes;
} ElBasis;

/* The per-vertex tables of the mesh (roles, weights, handles, rest; every bind has them,
 * el_deform_handles reads them) and, with_rows, the rows' allocation (zeroed), filled by
 * el_basis_solve or el_basis_load. */
ElStatus el_basis_tables(ElBasis *bs,
                         const ElMeshInput *mesh,
                         const ElParams *params,
                         int num_handles,
                         int with_rows,
                         ElError *err);
/* The rows, from the bound system's factor (b->use_direct); stage BASIS progress. */
ElStatus el_basis_solve(ElBasis *bs, ElBind *b, ElProgress *progress, ElError *err);
void el_basis_free(ElBasis *bs);
/* Fills the rows from an exported array after checking its header against bs (made by
 * el_basis_tables for the importing mesh) and its count. */
ElStatus el_basis_load(ElBasis *bs, const float *blob, size_t count, ElError *err);

/* ---- the handle (bind.c, deform.c) ---------------------------------------------------- */

struct ElBind {
  cholmod_common cc;
  int cc_started;
  ElThreads threads;
  ElContention contention; /* threads.contention points here */
  ElBasis basis;           /* rows == NULL: no fast path */
  int has_basis;
  /* el_bind_import: the general path is a second handle, bound from this owned copy of the
   * mesh input on first need (deferred = 1 until then) */
  int deferred;
  ElBind *general;
  ElMeshInput deferred_mesh;
  int num_handles;
  ElParams params;
  int num_verts, num_tris;
  double *rest; /* 3 * num_verts copy of the rest coordinates */
  int *attach;  /* num_verts, from the topology (a loose double follows the vertex
                   it sits on), or NULL when no vertex is attached */
  ElPartition part;
  ElSystem sys;
  int use_direct;
  ElDirect direct;
  ElIterative iter;
  int use_detail;
  ElDetailState detail;
  /* Detail modes with detail_start LINEAR: the bind of the same mesh and parameters with
   * detail NONE (ARAP: the thin plate), on the same solver. A deform without a warm start begins
   * from its solution for the same targets (detail.c); NULL where it could not be built (the start
   * is then R = I). */
  ElBind *linear_start;
  /* deform workspaces, all allocated at bind */
  double *dc;        /* num_con x 3 constrained displacements */
  double *rhs_con;   /* n x 3 constraint part of the right-hand side */
  double *rhs;       /* n x 3 full right-hand side */
  double *sol;       /* n x 3 solution (iterative warm start) */
  double *out;       /* 3 * num_verts output before it is copied to the caller */
  double *targets_d; /* 3 * num_verts double copy of float targets */
  size_t own_bytes;
  ElBindInfo info;
};

/* One solve of the bound system: sol = M^-1 rhs, direct or iterative (warm-started from
 * sol). Accumulates iterative statistics into *res. */
ElStatus el_bind_solve(
    ElBind *b, const double *rhs, double *sol, ElIterativeResult *res, ElError *err);

/* Writes rest + displacement of the unknowns into out (3 * num_verts, interleaved) for the
 * system's unknown vertices only. */
void el_scatter_solution(const ElBind *b, const double *sol, double *out);

/* The detail modes' per-deform loop (detail.c). On entry b->out holds the constrained and
 * loose entries of the output, b->dc the constrained displacements and b->rhs_con the
 * constraint right-hand side; on success b->out is the result. */
ElStatus el_detail_deform(ElBind *b, ElIterativeResult *res, int *r_outer, ElError *err);

/* deform.c: the general deform on double targets, result in b->out (positions of every
 * vertex), info filled. Never allocates. */
ElStatus el_deform_general(ElBind *b, const double *targets, ElDeformInfo *r_info, ElError *err);
/* deform.c: the end of every public deform: on failure info zeroed (but built_factor),
 * on success *info = *local with built_factor and the time since t0, err cleared. */
ElStatus el_deform_finish(
    ElStatus st, ElDeformInfo *local, int built, double t0, ElDeformInfo *info, ElError *err);
/* deform.c: copies b->out into float positions (parallel). */
void el_out_to_float(const ElBind *b, float *r_positions);
/* bind.c: builds the general path of an imported handle (b->general) if not done yet;
 * *r_built = 1 if it did now. */
ElStatus el_bind_realize(ElBind *b, int *r_built, ElError *err);

#endif /* ELASTICA_SOLVER_H */
