/*
 * internal.h - shared declarations between the engine's source files. Not installed.
 *
 * Matrices are CHOLMOD sparse matrices (cholmod_l_*, SuiteSparse_long indices, real,
 * packed, sorted, stype 0 = unsymmetric storage) owned by the caller and created with the
 * caller's cholmod_common; every handle owns one cholmod_common (no global state).
 */
#ifndef ELASTICA_INTERNAL_H
#define ELASTICA_INTERNAL_H

#include "elastica.h"
#include "vec3.h"

#include <pthread.h>
#include <suitesparse/cholmod.h>

/* ---- errors (error.c) --------------------------------------------------------------- */
/* Sets err (if not NULL) and returns status. printf-style message. */
ElStatus el_error_set(ElError *err, ElStatus status, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;
void el_error_clear(ElError *err);

/* ---- dense vectors ----------------------------------------------------------------- */
/* a . b over n entries in a fixed order that does not depend on the number of threads (so
 * neither do the engine's results): four running sums over the entries i = 0, 1, 2, 3 mod 4
 * (independent additions, which a core overlaps, where one running sum waits for each
 * addition), added as (s0 + s1) + (s2 + s3), then the last n mod 4 products in order. */
static inline double el_dot(const double *a, const double *b, size_t n)
{
  double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
  size_t i = 0;
  for (; i + 4 <= n; i += 4) {
    s0 += a[i] * b[i];
    s1 += a[i + 1] * b[i + 1];
    s2 += a[i + 2] * b[i + 2];
    s3 += a[i + 3] * b[i + 3];
  }
  double s = (s0 + s1) + (s2 + s3);
  for (; i < n; i++) {
    s += a[i] * b[i];
  }
  return s;
}

/* ---- progress.c: the bind's progress callback ----------------------------------------- */

typedef struct ElProgress {
  ElProgressFn fn; /* NULL: no reporting, never cancelled */
  void *user;
  double last; /* last fraction reported (kept non-decreasing) */
} ElProgress;

/* Reports `within` (0..1) of `stage` as a fraction of the whole bind; returns non-zero if
 * the callback asked to cancel. */
int el_progress(ElProgress *p, ElBindStage stage, double within);
/* EL_ERR_CANCELLED with a message naming the stage. */
ElStatus el_progress_cancelled(ElError *err, ElBindStage stage);

/* A thread that reports a stage which reports nothing itself (CHOLMOD's numeric
 * factorization) every `interval` seconds (0: 0.1 s), with an estimate from the time elapsed
 * against expected_seconds; the calling thread must not use the ElProgress until
 * el_progress_ticker_stop. start returns 0 (and does nothing) without a callback or a
 * thread; stop joins the thread and returns non-zero if the callback asked to cancel. */
typedef struct ElProgressTicker {
  ElProgress *progress;
  ElBindStage stage;
  double expected_seconds, interval, start;
  pthread_t thread;
  pthread_mutex_t lock;
  pthread_cond_t wake;
  int running, stop, cancelled;
} ElProgressTicker;
int el_progress_ticker_start(ElProgressTicker *t,
                             ElProgress *progress,
                             ElBindStage stage,
                             double expected_seconds,
                             double interval);
int el_progress_ticker_stop(ElProgressTicker *t);

/* ---- input validation (validate.c) -------------------------------------------------- */
/* Checks counts, NULL pointers, index ranges, finite coordinates, roles, weights.
 * require_roles: also checks roles/weights arrays (bind), not for el_laplacian. */
ElStatus el_validate_mesh(const ElMeshInput *mesh, int require_roles, ElError *err);
ElStatus el_validate_params(const ElParams *params, ElError *err);

/* ---- topology (topology.c) ---------------------------------------------------------- */
typedef struct ElTopology {
  int num_verts, num_tris;
  const int *tris; /* borrowed: 3 * num_tris */
  /* vertex -> incident corners, CSR: corners of vertex v are
   * vert_corners[vert_corner_start[v] .. vert_corner_start[v+1]), corner c = 3 * t + k */
  int *vert_corner_start; /* num_verts + 1 */
  int *vert_corners;      /* 3 * num_tris allocated; triangles with a repeated vertex
                             index are skipped, so vert_corner_start[num_verts] may be less */
  /* vertex -> neighbour vertices (unique, sorted), CSR */
  int *vert_adj_start; /* num_verts + 1 */
  int *vert_adj;
  int *component; /* per vertex, 0..num_components-1, -1 for loose vertices */
  int num_components;
  int *component_size;        /* num_components */
  unsigned char *is_boundary; /* vertex on a boundary or non-manifold edge */
  int num_loose;              /* vertices in no used triangle */
  /* per triangle: 1 if used, 0 if degenerate (a repeated vertex index, or a zero-length
   * edge: two or three coincident corners, edge <= EL_EDGE_FLOOR x the longest edge of the
   * same triangle). Every consumer skips unused triangles. */
  unsigned char *tri_ok;
  /* per vertex: a loose vertex joined through zero-length edges (of degenerate triangles)
   * to a vertex of a used triangle gets the lowest such vertex (it is "attached" to it and
   * follows it: a double left by an unmerged duplicate); otherwise -1 */
  int *attach;
  int num_attached;
} ElTopology;

/* Corner c = 3 t + k (vertex k of triangle t): its vertex o, the next two vertices i and j
 * of the triangle, and the edges leaving o: ea = X_i - X_o, eb = X_j - X_o (the angle at
 * o is between them, opposite the edge (i, j)). Returns 0, leaving r unset, when the
 * triangle is unused (tri_ok), so that a loop over all corners reads
 *   for (c = 0; c < 3 * num_tris; c++) { ElCorner cn; if (!el_corner(...)) continue; ... } */
typedef struct ElCorner {
  int o, i, j;
  double ea[3], eb[3];
} ElCorner;

static inline int el_corner(const ElTopology *topo, const double *co, int c, ElCorner *r)
{
  const int t = c / 3, k = c % 3;
  if (!topo->tri_ok[t]) {
    return 0;
  }
  const int *tv = topo->tris + 3 * t;
  r->o = tv[k];
  r->i = tv[(k + 1) % 3];
  r->j = tv[(k + 2) % 3];
  el_v3_sub(el_v3_at(co, r->i), el_v3_at(co, r->o), r->ea);
  el_v3_sub(el_v3_at(co, r->j), el_v3_at(co, r->o), r->eb);
  return 1;
}

/* An edge no longer than this times the longest edge of its triangle is zero-length. */
#define EL_EDGE_FLOOR 1.0e-6

ElStatus el_topology_build(const ElMeshInput *mesh, ElTopology *r_topo, ElError *err);
void el_topology_free(ElTopology *topo);
/* orientation.c: r_sign[t] = +1 or -1 (num_tris entries) so that the triangles, each with its
 * corner order times its sign, run through every manifold edge of an orientable part in
 * opposite directions (on a non-orientable part, through all but some), each part keeping the
 * order most of its triangles have; +1 for unused triangles. EL_ERR_NO_MEMORY. */
ElStatus el_orient_triangles(const ElTopology *topo, signed char *r_sign, ElError *err);

/* ---- enclosed volume (volume.c) --------------------------------------------------- */
/* Every edge of a used triangle lies in exactly two used triangles (and there is one). */
int el_mesh_is_closed(const ElTopology *topo);
/* The mean of the used triangles' corners. */
void el_mean_corner(const ElTopology *topo, const double *co, double r_o[3]);
/* V(X + t Z) = d0 + d1 t + d2 t^2 + d3 t^3, V the volume sum_t s_t det(x_a - o, x_b - o,
 * x_c - o) / 6 over the triangles (sign NULL: all +1; tri_ok NULL: all used; Z NULL: d0
 * only, the others 0). X and Z interleaved, 3 per vertex. */
void el_volume_polynomial(const int *tris,
                          const signed char *sign,
                          const unsigned char *tri_ok,
                          int num_tris,
                          const double o[3],
                          const double *X,
                          const double *Z,
                          double r_d[4]);
/* Preserve Volume's bind-time part: the used triangles in one consistent orientation, the
 * rest mesh's mean corner and volume, and a 3 * num_verts scratch. */
typedef struct ElVolume {
  int num_tris;
  int *tris;
  double center[3];
  double rest_volume;
  double *grad;  /* 3 * num_verts: the volume's gradient, then the correction z, by vertex */
  double t_last; /* the last deform's result was moved by t_last z (0: not moved) */
  size_t bytes;
} ElVolume;
/* EL_ERR_INVALID_ARGUMENT for a mesh that is not closed or encloses no volume;
 * EL_ERR_NO_MEMORY. */
ElStatus el_volume_setup(ElVolume *vol, const ElTopology *topo, const double *rest, ElError *err);
void el_volume_free(ElVolume *vol);
/* g = dV/dX at X (interleaved, 3 per vertex; 0 at vertices of no triangle); returns V(X), in
 * the same pass and with the same bits as el_volume_polynomial's d0. */
double el_volume_gradient(const ElVolume *vol, const double *X, double *g, int num_verts);
/* The root t of d0 + d1 t + d2 t^2 + d3 t^3 = target reached by Newton's method from 0, to
 * the cubic's rounding, along which the cubic is monotone (its derivative keeps one sign on
 * [0, t], so t is the nearest root on its side); 0 if there is no such root (or it is not
 * finite). With d1 = d2 = d3 = 0: 1 (t = 0) if d0 is the target to rounding. */
int el_volume_root(const double d[4], double target, double *r_t);

/* ---- geometry helpers (geometry.c) -------------------------------------------------- */
/* Guarded cotangent of the angle between a and b: dot / max(|a x b|, eps), clamped to
 * [-EL_COT_MAX, EL_COT_MAX]. */
#define EL_COT_MAX 1.0e4
double el_cot(const double a[3], const double b[3]);
/* Mixed Voronoi area per vertex (Meyer et al. 2003), floored at EL_AREA_FLOOR x the area
 * of the vertex's largest triangle. */
#define EL_AREA_FLOOR 1.0e-8
void el_mixed_area(const ElTopology *topo, const double *co, double *r_area);
/* EL_ERR_DEGENERATE (err set) when no used triangle (tri_ok) has a non-zero area, else
 * EL_OK. Called once, by el_topology_build, so every built topology has one; it reads only
 * num_tris, tris and tri_ok. */
ElStatus el_mesh_check_area(const ElTopology *topo, const double *co, ElError *err);

/* ---- operators ---------------------------------------------------------------------- */
/* laplacian.c: num_verts x num_verts, rows of loose vertices are empty. */
cholmod_sparse *el_build_laplacian(
    const ElTopology *topo, const double *co, ElLaplacian type, cholmod_common *cc, ElError *err);
/* curvature.c: arrays of num_verts (any may be NULL). */
ElStatus el_build_curvature(const ElTopology *topo,
                            const double *co,
                            double *r_H,
                            double *r_K,
                            double *r_G,
                            double *r_area,
                            ElError *err);
/* energy.c: A from L (see elastica.h). Also returns the Laplacian it used if r_L != NULL
 * (caller frees). Its two steps: el_energy_laplacian (the Laplacian of params, exact zeros
 * dropped) and el_energy_from_laplacian (A from that L; L is not freed); between them it
 * reports progress (stage OPERATORS) to progress (NULL: none), and if that cancels returns
 * NULL with EL_ERR_CANCELLED. */
cholmod_sparse *el_build_energy(const ElTopology *topo,
                                const double *co,
                                const ElParams *params,
                                ElProgress *progress,
                                cholmod_sparse **r_L,
                                cholmod_common *cc,
                                ElError *err);
cholmod_sparse *el_energy_laplacian(const ElTopology *topo,
                                    const double *co,
                                    const ElParams *params,
                                    cholmod_common *cc,
                                    ElError *err);
cholmod_sparse *el_energy_from_laplacian(const ElTopology *topo,
                                         const double *co,
                                         const ElParams *params,
                                         cholmod_sparse *L,
                                         cholmod_common *cc,
                                         ElError *err);
/* product.c: A B, sorted, real, stype 0: the bits of cholmod_l_ssmult(A, B, 0, 1, 1)
 * without its sorting transposes. NULL with cc->status on failure. */
cholmod_sparse *el_sparse_product(const cholmod_sparse *A,
                                  const cholmod_sparse *B,
                                  cholmod_common *cc);
/* csc.c: position of `value` in the sorted range arr[lo .. hi), or -1 (binary search). */
SuiteSparse_long el_sorted_find(const SuiteSparse_long *arr,
                                SuiteSparse_long lo,
                                SuiteSparse_long hi,
                                SuiteSparse_long value);
/* csc.c: entry (row, col) of a sorted CSC matrix (stype 0), 0 if not stored. */
double el_csc_get(const cholmod_sparse *A, SuiteSparse_long row, SuiteSparse_long col);
/* Is A numerically symmetric (|A - A^T| <= 1e-12 * max|A|)? */
int el_sparse_is_symmetric(const cholmod_sparse *A, cholmod_common *cc);

/* sparse.c: the public ElSparse wraps a cholmod_sparse and its own cholmod_common.
 * Takes ownership of both (cc_owned malloc'ed and started); on failure frees both and
 * returns NULL. */
ElSparse *el_sparse_wrap(cholmod_sparse *A, cholmod_common *cc_owned);

/* ---- CHOLMOD (cholmod_error.c) ------------------------------------------------------ */
/* Starts a cholmod_common with the engine's settings (supernodal, METIS/AMD ordering,
 * errors reported through status, not printed). */
void el_cholmod_start(cholmod_common *cc);
/* The one translation of a failed CHOLMOD call (cc->status) into an ElError:
 * EL_ERR_NO_MEMORY (with the memory in use) or EL_ERR_FACTORIZATION, the message naming
 * what failed, a printf-style phrase such as "factoring the %lld x %lld system".
 * Returns the status. */
ElStatus el_cholmod_error(const cholmod_common *cc, ElError *err, const char *what_fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

/* hugepages.c: asks for huge pages for [p, p + bytes), memory not yet written (a large
 * allocation of the bind); no effect on small ranges or where the kernel has none. */
void el_advise_huge_pages(void *p, size_t bytes);

/* rotation.c: the proper rotation R (row-major 3 x 3) minimizing sum_k |e'_k - R e_k|^2
 * given M = sum_k e'_k e_k^T (row-major); the identity where M has rank < 2. */
void el_best_rotation(const double M[9], double R[9]);
/* rotation.c: el_best_rotation's R, reached by Newton's method from a nearby rotation R0
 * (row-major; typically the previous iteration's), with el_best_rotation as the fallback
 * wherever Newton does not converge to the maximum. R may not alias M; it may alias R0. */
void el_best_rotation_near(const double M[9], const double R0[9], double R[9]);
/* rotation.c: four el_best_rotation_near at once (SIMD lanes): R[l] from M[l] and R0[l].
 * Two Newton steps in every lane; a lane whose second step is not below the tolerance goes on
 * in el_best_rotation_near from where the two steps got to if H stayed positive definite, else
 * from R0[l]. The result of a lane does not depend on its lane or on the other lanes. R[l] may not
 * alias M[l] or R0[l]. */
void el_best_rotation_near4(const double *const M[4],
                            const double *const R0[4],
                            double *const R[4]);
/* rotation.c: R (row-major) = the rotation by `angle` radians about the unit axis n
 * (Rodrigues); exactly the identity at angle 0. */
void el_rotation_axis_angle(const double n[3], double angle, double R[9]);

/* threads.c: starts OpenMP's thread pool (call at bind); returns the number of threads. */
int el_parallel_start(void);

#endif /* ELASTICA_INTERNAL_H */
