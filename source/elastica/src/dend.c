/*
 * dend.c - the thesis's detail-preserving nonlinear deformation, DEND (thesis IV.2.1.1,
 * eqs. (58)-(68)): the rotation of the rest Laplacian coordinates. The iteration itself is
 * detail.c's and alternation.c's.
 *
 * The thesis minimizes E(d) + lambda_2 / 2 |L X' - delta_hat|^2 (eq. (64), with the hard
 * reduction or the soft penalty of the linear case): the linear energy plus the rest
 * Laplacian coordinates delta = L X, one vector per vertex, turned with the surface. Two
 * departures, both measured on real meshes (see docs/method.md):
 *
 * 1. Per-edge form. One vector per vertex leaves the tangential shape free (a 1-ring can
 *    shear without changing its delta), and on real models turned by 90 degrees the rigidity
 *    error stayed above 0.55 x linear bending's at any lambda_2. Here the coordinates are the
 *    1-ring edges themselves, each turned by its vertex's rotation Q_i:
 *        E(d) + lambda_2 s sum_i sum_j w_ij |e'_ij - Q_i e_ij|^2,
 *    w_ij the rigidity weights of arap.c. Setting the gradient to zero:
 *        (A + lambda_2 s W) d = lambda_2 s (b(Q) - b(I)),   b as in arap.c,
 *        s = mean|diag A| / mean|diag W|   (means over the vertices of a triangle),
 *    so detail_strength = lambda_2 is relative, like soft_strength; K = A + lambda_2 s W is
 *    factored once at bind. The default 100 lets the turned edges dominate and keeps the
 *    linear energy as the regularizer (at lambda_2 = 1 and A = the bending energy, half of
 *    every turn stayed unapplied).
 * 2. The rotation. The thesis turns delta_i onto the direction of d_i = sum_c mu_c n_c(X')
 *    (eqs. (65)-(68)): at bind, for each corner c of vertex i in a triangle (i, j, k) in the
 *    triangle's own orientation, n_c = (X_j - X_i) x (X_k - X_i), and mu solves
 *    sum_c mu_c n_c = delta_i in the regularized minimum-norm sense,
 *    mu = C^T (C C^T + eps I)^-1 delta_i, eps = EL_DEND_EPS_REL trace(C C^T); d0_i =
 *    sum_c mu_c n_c(X) is what the cross products give on the rest mesh. Q_i is the smallest
 *    rotation carrying the direction of d0_i onto that of d_i (the thesis's eq. (68) where d0_i
 *    is parallel to delta_i), followed by the turn about d_i that best aligns the turned rest
 *    edges with the current ones in the tangent plane (a 1-degree-of-freedom Procrustes fit:
 *    a rotation about the normal moves no normal, so eq. (68) cannot see a twist). On the rest
 *    mesh Q_i = I exactly (d_i = d0_i bitwise, and the tangent fit's angle is atan2(0, +)), so
 *    targets at rest reproduce the rest shape. Where |d_i| ~ 0 (a collapsed 1-ring) or d_i is
 *    opposite to d0_i, Q_i = I.
 */
#include "solver.h"
#include "vec3.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Relative Tikhonov regularization of the per-vertex 3 x 3 system C C^T. Measured on
 * jittered bars bent by 30 and 90 degrees (every energy but total curvature x every
 * Laplacian): with 1e-6 or 1e-3 the iteration does not settle for the uniform-weight
 * Laplacians, whose delta has large tangential parts that the nearly coplanar n_c of a flat
 * 1-ring can only reproduce with huge, unstable mu; with 1e-1 it does. Only the direction of
 * d0_i is used, so the regularization no longer shortens the rotated coordinates. */
#define EL_DEND_EPS_REL 1.0e-1
/* The share of the normal in mu (see el_dend_setup): eps = EL_DEND_NORMAL_SHARE * mean|delta| /
 * mean|sum_c n_c|. */
#define EL_DEND_NORMAL_SHARE 0.1
/* Cost of a vertex of the rotation step in fast-path items (el_parallel_range_weighted). */
#define EL_DEND_ROT_WEIGHT 64
/* |d_i| below this fraction of |d0_i| counts as a collapsed 1-ring. */
#define EL_DEND_COLLAPSE 1.0e-12

void el_dend_free(ElDend *dd)
{
  if (dd == NULL) {
    return;
  }
  free(dd->mu);
  free(dd->d0);
  free(dd->orient);
  memset(dd, 0, sizeof(*dd));
}

/* n = (X_j - X_i) x (X_k - X_i) for corner c (triangle c / 3, local index c % 3), times the
 * triangle's orientation sign (orientation.c), so that the normals of a mesh whose faces are
 * ordered inconsistently agree. */
static void corner_cross(const ElDend *dd, const double *X, int c, double n[3])
{
  const int t = c / 3, k = c % 3;
  const int *tris = dd->tris;
  const double *xi = X + 3 * (size_t)tris[c];
  const double *xj = X + 3 * (size_t)tris[3 * t + (k + 1) % 3];
  const double *xk = X + 3 * (size_t)tris[3 * t + (k + 2) % 3];
  double a[3], b[3];
  el_v3_sub(xj, xi, a);
  el_v3_sub(xk, xi, b);
  el_v3_cross(a, b, n);
  if (dd->orient[t] < 0) {
    n[0] = -n[0];
    n[1] = -n[1];
    n[2] = -n[2];
  }
}

/* r = sum_c mu_c n_c(X) over the corners of vertex v */
static void cross_sum(const ElDend *dd, const double *X, int v, double r[3])
{
  r[0] = r[1] = r[2] = 0.0;
  for (int q = dd->corner_start[v]; q < dd->corner_start[v + 1]; q++) {
    double n[3];
    corner_cross(dd, X, dd->corners[q], n);
    r[0] += dd->mu[q] * n[0];
    r[1] += dd->mu[q] * n[1];
    r[2] += dd->mu[q] * n[2];
  }
}

/* r = sum_c n_c(X) over the corners of vertex v: twice its area-weighted normal */
static void corner_normal_sum(const ElDend *dd, const double *X, int v, double r[3])
{
  for (int q = dd->corner_start[v]; q < dd->corner_start[v + 1]; q++) {
    double n[3];
    corner_cross(dd, X, dd->corners[q], n);
    r[0] += n[0];
    r[1] += n[1];
    r[2] += n[2];
  }
}

/* Solves the SPD 3 x 3 system S y = r (S symmetric, row-major) by Cholesky. Returns 0 if
 * S is not positive definite. */
static int solve_spd3(const double S[9], const double r[3], double y[3])
{
  const double l00sq = S[0];
  if (!(l00sq > 0.0)) {
    return 0;
  }
  const double l00 = sqrt(l00sq);
  const double l10 = S[3] / l00, l20 = S[6] / l00;
  const double l11sq = S[4] - l10 * l10;
  if (!(l11sq > 0.0)) {
    return 0;
  }
  const double l11 = sqrt(l11sq);
  const double l21 = (S[7] - l20 * l10) / l11;
  const double l22sq = S[8] - l20 * l20 - l21 * l21;
  if (!(l22sq > 0.0)) {
    return 0;
  }
  const double l22 = sqrt(l22sq);
  const double z0 = r[0] / l00;
  const double z1 = (r[1] - l10 * z0) / l11;
  const double z2 = (r[2] - l20 * z0 - l21 * z1) / l22;
  y[2] = z2 / l22;
  y[1] = (z1 - l21 * y[2]) / l11;
  y[0] = (z0 - l10 * y[1] - l20 * y[2]) / l00;
  return 1;
}

/* mu for the corners of vertex v from its rest Laplacian coordinate delta_v. */
static void vertex_mu(ElDend *dd, const double *X, int v, const double delta_v[3])
{
  double S[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
  const int q0 = dd->corner_start[v], q1 = dd->corner_start[v + 1];
  for (int q = q0; q < q1; q++) {
    double n[3];
    corner_cross(dd, X, dd->corners[q], n);
    for (int a = 0; a < 3; a++) {
      for (int b = 0; b < 3; b++) {
        S[3 * a + b] += n[a] * n[b];
      }
    }
  }
  const double trace = S[0] + S[4] + S[8];
  double y[3] = {0.0, 0.0, 0.0};
  if (trace > 0.0 && isfinite(trace)) {
    const double eps = EL_DEND_EPS_REL * trace;
    S[0] += eps;
    S[4] += eps;
    S[8] += eps;
    if (!solve_spd3(S, delta_v, y)) {
      y[0] = y[1] = y[2] = 0.0;
    }
  }
  for (int q = q0; q < q1; q++) {
    double n[3];
    corner_cross(dd, X, dd->corners[q], n);
    dd->mu[q] = n[0] * y[0] + n[1] * y[1] + n[2] * y[2];
  }
}

ElStatus el_dend_setup(ElDetailState *ds,
                       const ElTopology *topo,
                       const double *rest,
                       const cholmod_sparse *A,
                       const cholmod_sparse *L,
                       const ElPartition *part,
                       double detail_strength,
                       cholmod_sparse **r_K,
                       cholmod_common *cc,
                       ElError *err)
{
  ElDend *dd = &ds->dend;
  *r_K = NULL;
  dd->tris = ds->tris;
  dd->corner_start = ds->corner_start;
  dd->corners = ds->corners;
  const int nv = ds->num_verts;
  const size_t nvs = (size_t)nv, ncorner = (size_t)ds->corner_start[nv];
  dd->mu = malloc(sizeof(double) * (ncorner > 0 ? ncorner : 1));
  dd->d0 = malloc(sizeof(double) * 3 * nvs);
  dd->orient = malloc((size_t)(topo->num_tris > 0 ? topo->num_tris : 1));
  const size_t bytes = sizeof(double) * (ncorner + 3 * nvs) + (size_t)topo->num_tris;
  ds->bytes += bytes;
  if (!dd->mu || !dd->d0 || !dd->orient) {
    return el_error_set(
        err, EL_ERR_NO_MEMORY, "out of memory allocating the DEND data (%zu bytes)", bytes);
  }
  ElStatus ost = el_orient_triangles(topo, dd->orient, err);
  if (ost != EL_OK) {
    return ost;
  }
  /* delta = L X, column-major in corr (scratch), then mu and d0 per vertex */
  for (int k = 0; k < 3; k++) {
    double *xk = ds->prev; /* scratch: coordinate k of X */
    for (int v = 0; v < nv; v++) {
      xk[v] = rest[3 * (size_t)v + (size_t)k];
    }
    el_csc_mul(L, xk, ds->corr + (size_t)k * nvs);
  }
  double sum_delta = 0.0, sum_normal = 0.0;
  for (int v = 0; v < nv; v++) {
    const double delta_v[3] = {
        ds->corr[v], ds->corr[nvs + (size_t)v], ds->corr[2 * nvs + (size_t)v]};
    vertex_mu(dd, rest, v, delta_v);
    sum_delta += el_v3_norm(delta_v);
    double nsum[3] = {0.0, 0.0, 0.0};
    corner_normal_sum(dd, rest, v, nsum);
    sum_normal += el_v3_norm(nsum);
  }
  /* mu_c += sign_i eps: a share of the area-weighted normal, so that d_i has a direction
   * where delta_i vanishes (flat parts, where the cotangent delta is 0) */
  const double eps = sum_normal > 0.0 ? EL_DEND_NORMAL_SHARE * sum_delta / sum_normal : 0.0;
  for (int v = 0; v < nv; v++) {
    double fit[3], nsum[3] = {0.0, 0.0, 0.0};
    cross_sum(dd, rest, v, fit);
    corner_normal_sum(dd, rest, v, nsum);
    const double sign = el_v3_dot(fit, nsum) < 0.0 ? -1.0 : 1.0;
    for (int q = dd->corner_start[v]; q < dd->corner_start[v + 1]; q++) {
      dd->mu[q] += sign * eps;
    }
    cross_sum(dd, rest, v, dd->d0 + 3 * (size_t)v);
  }
  ElStatus st = el_arap_setup(ds, topo, rest, 0.0, cc, err);
  if (st != EL_OK) {
    return st;
  }
  /* K = A + lambda_2 s W */
  const cholmod_sparse *W = ds->arap.W;
  const double da = el_csc_mean_abs_diag(A, part->active_verts, part->num_active);
  const double dw = el_csc_mean_abs_diag(W, part->active_verts, part->num_active);
  if (!(da > 0.0) || !(dw > 0.0) || !isfinite(da / dw)) {
    return el_error_set(err,
                        EL_ERR_DEGENERATE,
                        "the energy or the rigidity weights have a zero diagonal (mean |A_ii| "
                        "= %g, mean |W_ii| = %g), so DEND cannot be scaled; check the mesh for "
                        "zero-area triangles",
                        da,
                        dw);
  }
  dd->strength = detail_strength * da / dw;
  double one[2] = {1.0, 0.0}, s[2] = {dd->strength, 0.0};
  *r_K = cholmod_l_add((cholmod_sparse *)A, (cholmod_sparse *)W, one, s, 1, 1, cc);
  if (*r_K == NULL) {
    return el_cholmod_error(cc, err, "forming the DEND system matrix");
  }
  return EL_OK;
}

/* R = the smallest rotation taking the direction of a onto that of b (Rodrigues with
 * v = a^ x b^, c = a^ . b^: R = I + [v]x + [v]x^2 / (1 + c)). Returns 0 and R = I where a or
 * b is ~0 or they are opposite. */
static int smallest_rotation(const double a[3], const double b[3], double R[9])
{
  static const double I3[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  memcpy(R, I3, sizeof(I3));
  const double na = el_v3_norm(a), nb = el_v3_norm(b);
  if (!(na > 0.0) || !(nb > EL_DEND_COLLAPSE * na) || !isfinite(nb)) {
    return 0;
  }
  const double ua[3] = {a[0] / na, a[1] / na, a[2] / na};
  const double ub[3] = {b[0] / nb, b[1] / nb, b[2] / nb};
  const double c = el_v3_dot(ua, ub);
  if (!(c > -1.0 + 1.0e-9)) {
    return 0;
  }
  double v[3];
  el_v3_cross(ua, ub, v);
  const double f = 1.0 / (1.0 + c);
  const double K[9] = {0.0, -v[2], v[1], v[2], 0.0, -v[0], -v[1], v[0], 0.0};
  for (int r = 0; r < 3; r++) {
    for (int q = 0; q < 3; q++) {
      const double kk = K[3 * r] * K[q] + K[3 * r + 1] * K[3 + q] + K[3 * r + 2] * K[6 + q];
      R[3 * r + q] += K[3 * r + q] + f * kk;
    }
  }
  return 1;
}

/* The turn about the unit normal n that best aligns the rest edges turned by Q with the current
 * ones, projected on the tangent plane (weights of W): R = T(n, theta) Q. */
static void tangent_fit(const ElDetailState *ds,
                        const double *rest,
                        const double *X,
                        int v,
                        const double n[3],
                        double R[9])
{
  const cholmod_sparse *W = ds->arap.W;
  const SuiteSparse_long *Wp = W->p, *Wi = W->i;
  const double *Wx = W->x;
  const double *xv = X + 3 * (size_t)v, *rv = rest + 3 * (size_t)v;
  double sin_sum = 0.0, cos_sum = 0.0;
  for (SuiteSparse_long q = Wp[v]; q < Wp[v + 1]; q++) {
    const size_t j = (size_t)Wi[q];
    if (j == (size_t)v) {
      continue;
    }
    const double w = -Wx[q];
    const double e0[3] = {rv[0] - rest[3 * j], rv[1] - rest[3 * j + 1], rv[2] - rest[3 * j + 2]};
    double a[3], b[3] = {xv[0] - X[3 * j], xv[1] - X[3 * j + 1], xv[2] - X[3 * j + 2]};
    for (int k = 0; k < 3; k++) {
      a[k] = R[3 * k] * e0[0] + R[3 * k + 1] * e0[1] + R[3 * k + 2] * e0[2];
    }
    const double an = el_v3_dot(a, n), bn = el_v3_dot(b, n);
    for (int k = 0; k < 3; k++) {
      a[k] -= an * n[k];
      b[k] -= bn * n[k];
    }
    double c[3];
    el_v3_cross(a, b, c);
    sin_sum += w * el_v3_dot(c, n);
    cos_sum += w * el_v3_dot(a, b);
  }
  const double theta = atan2(sin_sum, cos_sum);
  double T[9];
  el_rotation_axis_angle(n, theta, T);
  double TR[9];
  for (int r = 0; r < 3; r++) {
    for (int c = 0; c < 3; c++) {
      TR[3 * r + c] = T[3 * r] * R[c] + T[3 * r + 1] * R[3 + c] + T[3 * r + 2] * R[6 + c];
    }
  }
  memcpy(R, TR, sizeof(TR));
}

typedef struct RotRange {
  const ElDetailState *ds;
  const double *rest, *X;
  double *out_rot;
} RotRange;

static void rotations_range(void *ctx, long lo, long hi)
{
  const RotRange *cx = ctx;
  const ElDetailState *ds = cx->ds;
  const ElDend *dd = &ds->dend;
  const cholmod_sparse *W = ds->arap.W;
  const SuiteSparse_long *Wp = W->p, *Wi = W->i;
  const double *Wx = W->x;
  const double *rest = cx->rest, *X = cx->X;
  double *out_rot = cx->out_rot, *vertex_merit = ds->per_vertex;
  for (long v = lo; v < hi; v++) {
    double *R = out_rot + 9 * (size_t)v;
    double d[3];
    cross_sum(dd, X, (int)v, d);
    const double nd = el_v3_norm(d);
    if (smallest_rotation(dd->d0 + 3 * (size_t)v, d, R)) {
      const double n[3] = {d[0] / nd, d[1] / nd, d[2] / nd};
      tangent_fit(ds, rest, X, (int)v, n, R);
    }
    const double *xv = X + 3 * (size_t)v, *rv = rest + 3 * (size_t)v;
    double e = 0.0;
    for (SuiteSparse_long q = Wp[v]; q < Wp[v + 1]; q++) {
      const size_t j = (size_t)Wi[q];
      if (j == (size_t)v) {
        continue;
      }
      const double e0[3] = {rv[0] - rest[3 * j], rv[1] - rest[3 * j + 1], rv[2] - rest[3 * j + 2]};
      const double e1[3] = {xv[0] - X[3 * j], xv[1] - X[3 * j + 1], xv[2] - X[3 * j + 2]};
      for (int a = 0; a < 3; a++) {
        const double r = e1[a] - (R[3 * a] * e0[0] + R[3 * a + 1] * e0[1] + R[3 * a + 2] * e0[2]);
        e += -Wx[q] * r * r;
      }
    }
    vertex_merit[v] = e;
  }
}

double el_dend_rotations(const ElDetailState *ds,
                         const ElThreads *threads,
                         const double *rest,
                         const double *X,
                         double *out_rot)
{
  RotRange cx = {ds, rest, X, out_rot};
  el_parallel_range_weighted(threads, ds->num_verts, EL_DEND_ROT_WEIGHT, rotations_range, &cx);
  double merit = 0.0;
  for (int v = 0; v < ds->num_verts; v++) {
    merit += ds->per_vertex[v];
  }
  return merit;
}
