/*
 * arap.c - as-rigid-as-possible deformation (Sorkine and Alexa, "As-rigid-as-possible
 * surface modeling", SGP 2007) and its smoothed-rotation variant SR-ARAP (Levi and Gotsman,
 * "Smooth rotation enhanced as-rigid-as-possible mesh animation", TVCG 2014). The
 * iteration itself is detail.c's and quasi_newton.c's (alternation.c's for SR-ARAP).
 *
 * Energy, over the positions X' and one rotation R_i per vertex:
 *     E = sum_i sum_{j in N(i)} w_ij |(x'_i - x'_j) - R_i (x_i - x_j)|^2
 *       (+ SR-ARAP: alpha a sum_i (1 / |N(i)|) sum_{j in N(i)} |R_i - R_j|_F^2),
 * a = A / n the mean vertex area (A the surface area, n the vertices of a triangle). CGAL's
 * SRE_ARAP uses alpha_CGAL A instead (default 0.02), so alpha = n alpha_CGAL. With CGAL's
 * scaling the smoothing outweighs each vertex's own edges by a factor that grows with n (about
 * 500 on the 26k-vertex armadillo), the Jacobi sweeps then spread rotations one ring per
 * iteration, and at 10 iterations the result stayed within 4 % of the membrane start
 * (bench/README.md). With a the pull of alpha = 1 equals about that of the vertex's edges at
 * any resolution; rotation_smoothing's default is 1.
 *
 * Weights: w_ij = max((max(cot a_ij, 0) + max(cot b_ij, 0)) / 2, EL_ARAP_WEIGHT_FLOOR *
 * mean_w): each cotangent clamped at 0 (an obtuse opposite angle adds nothing), as CGAL's
 * ORIGINAL_ARAP clamps them, and an edge with no positive cotangent (its opposite angles all
 * right or obtuse, a boundary edge's one included) raised to a small positive floor. Raw cotangent
 * weights make the energy indefinite on obtuse triangles: the local step then maximizes where it
 * should minimize, and the alternation diverges on scanned meshes. With w_ij > 0 both steps
 * minimize the same non-negative energy, so every iteration lowers it (test_arap asserts it), and
 * W stays connected wherever the mesh is.
 *
 * Local step (el_arap_fit_rotations): for each vertex the proper rotation maximizing
 * tr(R^T M_i), M_i = sum_j w_ij e'_ij e_ij^T (+ SR-ARAP: alpha A / |N(i)| sum_j R_j, the
 * neighbours' rotations of the previous sweep: a Jacobi sweep, so every vertex is
 * independent and the loop runs in parallel with a fixed split), by el_best_rotation_near
 * from the vertex's current rotation (a few Newton steps where the rotations move little, as
 * they do after the first iterations; el_best_rotation where they do not).
 * Global step: dE/dX' = 0 gives W X' = b, b_i = sum_j (w_ij / 2) (R_i + R_j) (x_i - x_j),
 * W the weighted graph Laplacian (W_ii = sum_j w_ij, W_ij = -w_ij). W is the system operator:
 * reduced (hard) or penalized (soft) and factored once at bind. In displacements, with
 * W X = b(I): W d = b(R) - b(I) = corr (el_arap_correction) plus the constraint part.
 *
 * Both loops run over the local step's slots where arap_order.c made them (W, the rest
 * positions, X, the rotations and corr are then numbered by slot), otherwise over the
 * vertices.
 */
#include "solver.h"
#include "vec3.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Clamped weights are raised to this fraction of the mean |w|: positive, so that every edge
 * keeps a (weak) link and W is connected wherever the mesh is. */
#define EL_ARAP_WEIGHT_FLOOR 1.0e-4
/* Cost of a vertex of the local step and of the right-hand side, in fast-path items (see
 * el_parallel_range_weighted): measured about 1.5 us and 0.2 us a vertex against 4 ns. */
#define EL_ARAP_FIT_WEIGHT 64
#define EL_ARAP_RHS_WEIGHT 16

void el_arap_free(ElArap *ar, cholmod_common *cc)
{
  if (ar == NULL) {
    return;
  }
  if (ar->W) {
    cholmod_l_free_sparse(&ar->W, cc);
  }
  el_arap_order_free(ar, cc);
  memset(ar, 0, sizeof(*ar));
}

/* S (symmetric, off-diagonal only, duplicates summed) of the half cotangents, each clamped at
 * 0. */
static cholmod_sparse *half_cotangents(const ElTopology *topo,
                                       const double *rest,
                                       double *r_area,
                                       cholmod_common *cc)
{
  const int nv = topo->num_verts, nt = topo->num_tris;
  cholmod_triplet *T = cholmod_l_allocate_triplet(
      (size_t)nv, (size_t)nv, 6 * (size_t)nt + 1, 0, CHOLMOD_REAL, cc);
  if (T == NULL) {
    return NULL;
  }
  SuiteSparse_long *Ti = T->i, *Tj = T->j;
  double *Tx = T->x;
  size_t nz = 0;
  double area = 0.0;
  for (int t = 0; t < nt; t++) {
    if (!topo->tri_ok[t]) {
      continue;
    }
    const int *v = topo->tris + 3 * (size_t)t;
    const double *x[3] = {
        rest + 3 * (size_t)v[0], rest + 3 * (size_t)v[1], rest + 3 * (size_t)v[2]};
    for (int k = 0; k < 3; k++) {
      /* the angle at corner k is opposite the edge (k + 1, k + 2) */
      const int i = v[(k + 1) % 3], j = v[(k + 2) % 3];
      const double *xk = x[k], *xi = x[(k + 1) % 3], *xj = x[(k + 2) % 3];
      const double a[3] = {xi[0] - xk[0], xi[1] - xk[1], xi[2] - xk[2]};
      const double b[3] = {xj[0] - xk[0], xj[1] - xk[1], xj[2] - xk[2]};
      const double w = 0.5 * fmax(el_cot(a, b), 0.0);
      Ti[nz] = i;
      Tj[nz] = j;
      Tx[nz++] = w;
      Ti[nz] = j;
      Tj[nz] = i;
      Tx[nz++] = w;
      if (k == 0) {
        area += 0.5 * el_v3_cross_norm(a, b);
      }
    }
  }
  T->nnz = nz;
  cholmod_sparse *S = cholmod_l_triplet_to_sparse(T, nz, cc);
  cholmod_l_free_triplet(&T, cc);
  *r_area = area;
  return S;
}

ElStatus el_arap_setup(ElDetailState *ds,
                       const ElTopology *topo,
                       const double *rest,
                       double rotation_smoothing,
                       cholmod_common *cc,
                       ElError *err)
{
  ElArap *ar = &ds->arap;
  const int nv = topo->num_verts;
  double area = 0.0;
  cholmod_sparse *S = half_cotangents(topo, rest, &area, cc);
  if (S == NULL) {
    return el_cholmod_error(cc, err, "building the ARAP weights");
  }
  /* clamp, then the diagonal: W = D - S */
  const SuiteSparse_long *Sp = S->p;
  double *Sx = S->x;
  const size_t snz = (size_t)Sp[nv];
  double mean = 0.0;
  for (size_t q = 0; q < snz; q++) {
    mean += fabs(Sx[q]);
  }
  mean = snz > 0 ? mean / (double)snz : 0.0;
  const double floor_w = EL_ARAP_WEIGHT_FLOOR * mean;
  for (size_t q = 0; q < snz; q++) {
    if (!(Sx[q] >= floor_w)) {
      Sx[q] = floor_w;
    }
  }
  cholmod_sparse *D = cholmod_l_allocate_sparse(
      (size_t)nv, (size_t)nv, (size_t)nv, 1, 1, 0, CHOLMOD_REAL, cc);
  if (D == NULL) {
    cholmod_l_free_sparse(&S, cc);
    return el_cholmod_error(cc, err, "building the ARAP weights");
  }
  SuiteSparse_long *Dp = D->p, *Di = D->i;
  double *Dx = D->x;
  SuiteSparse_long dnz = 0;
  for (int v = 0; v < nv; v++) {
    Dp[v] = dnz;
    double sum = 0.0;
    for (SuiteSparse_long q = Sp[v]; q < Sp[v + 1]; q++) {
      sum += Sx[q];
    }
    if (Sp[v + 1] > Sp[v]) {
      Di[dnz] = v;
      Dx[dnz++] = sum;
    }
  }
  Dp[nv] = dnz;
  double one[2] = {1.0, 0.0}, minus_one[2] = {-1.0, 0.0};
  ar->W = cholmod_l_add(D, S, one, minus_one, 1, 1, cc);
  cholmod_l_free_sparse(&D, cc);
  cholmod_l_free_sparse(&S, cc);
  if (ar->W == NULL) {
    return el_cholmod_error(cc, err, "building the ARAP weights");
  }
  /* alpha times the mean vertex area: the same pull against each vertex's own edges at any
   * resolution (see the file comment) */
  const SuiteSparse_long active = dnz; /* vertices with an edge: one diagonal entry each */
  ar->smoothing = ds->mode == EL_DETAIL_SR_ARAP && active > 0 ?
                      rotation_smoothing * area / (double)active :
                      0.0;
  return EL_OK;
}

/* The weights and rest positions the local step reads: by slot where arap_order.c made
 * slots, else by vertex. */
static const cholmod_sparse *local_weights(const ElDetailState *ds)
{
  return ds->arap.Wl ? ds->arap.Wl : ds->arap.W;
}

static const double *local_rest(const ElDetailState *ds, const double *rest)
{
  return ds->arap.rest_l ? ds->arap.rest_l : rest;
}

typedef struct FitRange {
  const ElDetailState *ds;
  const cholmod_sparse *W;
  const double *rest, *X, *prev_rot;
  double *out_rot;
} FitRange;

/* M of vertex v (sum_j w e' e^T, + SR-ARAP: f sum_j R_j) into M; returns the energy's
 * squares sum_j w (|e'|^2 + |e|^2) (+ 6 f deg), the terms it is 2 tr(R^T M) less than. */
static double covariance(const FitRange *cx, long v, double M[9])
{
  const ElDetailState *ds = cx->ds;
  const cholmod_sparse *W = cx->W;
  const SuiteSparse_long *Wp = W->p, *Wi = W->i;
  const double *Wx = W->x;
  const double smoothing = ds->arap.smoothing;
  const double *rest = cx->rest, *X = cx->X, *prev_rot = cx->prev_rot;
  memset(M, 0, sizeof(double) * 9);
  const double *xv = X + 3 * (size_t)v, *rv = rest + 3 * (size_t)v;
  double squares = 0.0;
  int deg = 0;
  for (SuiteSparse_long q = Wp[v]; q < Wp[v + 1]; q++) {
    const size_t j = (size_t)Wi[q];
    if (j == (size_t)v) {
      continue;
    }
    const double w = -Wx[q];
    const double e0[3] = {rv[0] - rest[3 * j], rv[1] - rest[3 * j + 1], rv[2] - rest[3 * j + 2]};
    const double e1[3] = {xv[0] - X[3 * j], xv[1] - X[3 * j + 1], xv[2] - X[3 * j + 2]};
    const double we1[3] = {w * e1[0], w * e1[1], w * e1[2]};
    for (int a = 0; a < 3; a++) {
      M[3 * a] += we1[a] * e0[0];
      M[3 * a + 1] += we1[a] * e0[1];
      M[3 * a + 2] += we1[a] * e0[2];
    }
    squares += we1[0] * e1[0] + we1[1] * e1[1] + we1[2] * e1[2] +
               w * (e0[0] * e0[0] + e0[1] * e0[1] + e0[2] * e0[2]);
    deg++;
  }
  const double f = smoothing > 0.0 && deg > 0 ? smoothing / (double)deg : 0.0;
  if (f > 0.0) {
    for (SuiteSparse_long q = Wp[v]; q < Wp[v + 1]; q++) {
      const size_t j = (size_t)Wi[q];
      if (j != (size_t)v) {
        for (int a = 0; a < 9; a++) {
          M[a] += f * prev_rot[9 * j + (size_t)a];
        }
      }
    }
    squares += 6.0 * f * (double)deg;
  }
  return squares;
}

/* The vertices in blocks of 4 for el_best_rotation_near4; a short last block repeats its
 * last vertex into a scratch rotation (each lane's result is independent of the others). */
static void fit_range(void *ctx, long lo, long hi)
{
  const FitRange *cx = ctx;
  const ElDetailState *ds = cx->ds;
  double *out_rot = cx->out_rot, *vertex_energy = ds->per_vertex;
  for (long v0 = lo; v0 < hi; v0 += 4) {
    double M[4][9], squares[4], scratch[9];
    const double *Mp[4], *R0p[4];
    double *Rp[4];
    for (int l = 0; l < 4; l++) {
      const long v = v0 + l < hi ? v0 + l : hi - 1;
      squares[l] = covariance(cx, v, M[l]);
      Mp[l] = M[l];
      R0p[l] = cx->prev_rot + 9 * (size_t)v;
      Rp[l] = v0 + l < hi ? out_rot + 9 * (size_t)v : scratch;
    }
    el_best_rotation_near4(Mp, R0p, Rp);
    for (int l = 0; l < 4 && v0 + l < hi; l++) {
      const long v = v0 + l;
      double trace = 0.0;
      for (int a = 0; a < 9; a++) {
        trace += Rp[l][a] * M[l][a];
      }
      vertex_energy[v] = fmax(squares[l] - 2.0 * trace, 0.0);
      vertex_energy[(size_t)ds->num_verts + (size_t)v] = squares[l];
    }
  }
}

double el_arap_fit_rotations(const ElDetailState *ds,
                             const ElThreads *threads,
                             const double *rest,
                             const double *X,
                             const double *prev_rot,
                             double *out_rot,
                             double *r_scale)
{
  FitRange cx = {ds, local_weights(ds), local_rest(ds, rest), X, prev_rot, out_rot};
  el_parallel_range_weighted(threads, ds->num_verts, EL_ARAP_FIT_WEIGHT, fit_range, &cx);
  const size_t nvs = (size_t)ds->num_verts;
  double energy = 0.0, scale = 0.0;
  for (size_t v = 0; v < nvs; v++) {
    energy += ds->per_vertex[v];
    scale += ds->per_vertex[nvs + v];
  }
  *r_scale = scale;
  return energy;
}

typedef struct CorrRange {
  ElDetailState *ds;
  const cholmod_sparse *W;
  const double *rest;
  double scale;
} CorrRange;

static void correction_range(void *ctx, long lo, long hi)
{
  const CorrRange *cx = ctx;
  const ElDetailState *ds = cx->ds;
  const cholmod_sparse *W = cx->W;
  const SuiteSparse_long *Wp = W->p, *Wi = W->i;
  const double *Wx = W->x;
  const size_t nvs = (size_t)ds->num_verts;
  const double *rot = ds->rot, *rest = cx->rest;
  const double scale = cx->scale;
  double *corr = ds->corr;
  for (long v = lo; v < hi; v++) {
    /* sum_j h (R_i + R_j - 2 I) e = (R_i - 2 I) sum_j h e + sum_j h R_j e, h = w / 2 */
    const double *Ri = rot + 9 * (size_t)v, *rv = rest + 3 * (size_t)v;
    double he[3] = {0.0, 0.0, 0.0}, c[3] = {0.0, 0.0, 0.0};
    for (SuiteSparse_long q = Wp[v]; q < Wp[v + 1]; q++) {
      const size_t j = (size_t)Wi[q];
      if (j == (size_t)v) {
        continue;
      }
      const double h = -0.5 * Wx[q];
      const double *Rj = rot + 9 * j;
      const double e[3] = {
          h * (rv[0] - rest[3 * j]), h * (rv[1] - rest[3 * j + 1]), h * (rv[2] - rest[3 * j + 2])};
      he[0] += e[0];
      he[1] += e[1];
      he[2] += e[2];
      c[0] += Rj[0] * e[0] + Rj[1] * e[1] + Rj[2] * e[2];
      c[1] += Rj[3] * e[0] + Rj[4] * e[1] + Rj[5] * e[2];
      c[2] += Rj[6] * e[0] + Rj[7] * e[1] + Rj[8] * e[2];
    }
    for (int a = 0; a < 3; a++) {
      c[a] += Ri[3 * a] * he[0] + Ri[3 * a + 1] * he[1] + Ri[3 * a + 2] * he[2] - 2.0 * he[a];
    }
    corr[(size_t)v] = scale * c[0];
    corr[nvs + (size_t)v] = scale * c[1];
    corr[2 * nvs + (size_t)v] = scale * c[2];
  }
}

void el_arap_correction(ElDetailState *ds,
                        const ElThreads *threads,
                        const double *rest,
                        double scale)
{
  CorrRange cx = {ds, local_weights(ds), local_rest(ds, rest), scale};
  el_parallel_range_weighted(threads, ds->num_verts, EL_ARAP_RHS_WEIGHT, correction_range, &cx);
}
