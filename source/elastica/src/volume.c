/*
 * volume.c - the volume a closed mesh encloses (el_measure's volume ratio) and the detail
 * modes' Preserve Volume (ElParams.preserve_volume).
 *
 * Volume: V(X) = sum_t s_t det(x_a - o, x_b - o, x_c - o) / 6 over the used triangles (a, b,
 * c), s_t the triangle's orientation sign (orientation.c: each part ordered as most of its
 * faces are, so a few reversed faces do not change the volume), o the mesh's mean corner: for
 * a closed mesh (every edge of a used triangle in exactly two used triangles) the same volume
 * about any point, but about a point far from the mesh the determinants are large and cancel
 * (a mesh 1e6 away from the origin lost every digit), so about one inside it (el_measure: each
 * mesh's own; Preserve Volume: the rest mesh's, near which the results stay).
 *
 * Preserve Volume. After a detail mode's iteration the result X is moved to X + t z, where
 *     z = K^-1 grad V(X)    (the unknowns' part; K the bound system matrix):
 * for a symmetric positive definite K the displacement of least energy d^T K d / 2 among those
 * that change the volume by the same first-order amount (the minimizer of d^T K d / 2 subject
 * to grad V . d = c is a multiple of K^-1 grad V); with hard constraints the constrained
 * vertices are held, with soft ones they are unknowns too and move a little. t is the root of
 * V(X + t z) = V(rest) that Newton's method reaches from 0 along a monotone stretch of the
 * cubic. The determinant is linear in each corner, so V(X + t z) is the cubic
 * d0 + d1 t + d2 t^2 + d3 t^3 (el_volume_polynomial), and d1 = grad V . z = g^T K^-1 g > 0
 * for such K (el_volume_root); volume_correction.c applies it, and takes it back out of a warm
 * start. The correction is smooth and spread over the free region, where the iteration's own
 * change of volume is (ARAP's and DEND's surface energies do not see the volume: a bent tube
 * flattens its cross-sections). Measured after 10 iterations of a 90 degree turn (docs/method.md):
 * ARAP's rigidity error changed by -1 % on the thesis bar (volume 1.035 before), +0.7 % on the
 * armadillo (1.006), +1 % on the elephant (0.986); on the bunny, whose turned ears fold through
 * its back (a signed volume of 0.63), restoring the volume inflates the body and the error grows
 * by a third.
 */
#include "solver.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Newton steps of el_volume_root before it gives up. */
#define EL_VOLUME_NEWTON_STEPS 30

static double det3(const double a[3], const double b[3], const double c[3])
{
  return a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
         a[2] * (b[0] * c[1] - b[1] * c[0]);
}

void el_mean_corner(const ElTopology *topo, const double *co, double r_o[3])
{
  double o[3] = {0.0, 0.0, 0.0};
  size_t corners = 0;
  for (int t = 0; t < topo->num_tris; t++) {
    if (!topo->tri_ok[t]) {
      continue;
    }
    for (int k = 0; k < 3; k++) {
      const double *x = co + 3 * (size_t)topo->tris[3 * t + k];
      o[0] += x[0];
      o[1] += x[1];
      o[2] += x[2];
    }
    corners += 3;
  }
  for (int k = 0; k < 3; k++) {
    r_o[k] = corners > 0 ? o[k] / (double)corners : 0.0;
  }
}

void el_volume_polynomial(const int *tris,
                          const signed char *sign,
                          const unsigned char *tri_ok,
                          int num_tris,
                          const double o[3],
                          const double *X,
                          const double *Z,
                          double r_d[4])
{
  double d[4] = {0.0, 0.0, 0.0, 0.0};
  for (int t = 0; t < num_tris; t++) {
    if (tri_ok != NULL && !tri_ok[t]) {
      continue;
    }
    const int *v = tris + 3 * (size_t)t;
    double p[3][3], z[3][3];
    for (int k = 0; k < 3; k++) {
      for (int a = 0; a < 3; a++) {
        p[k][a] = X[3 * (size_t)v[k] + a] - o[a];
        z[k][a] = Z != NULL ? Z[3 * (size_t)v[k] + a] : 0.0;
      }
    }
    const double s = sign != NULL ? sign[t] : 1.0;
    d[0] += s * det3(p[0], p[1], p[2]);
    if (Z != NULL) {
      d[1] += s * (det3(z[0], p[1], p[2]) + det3(p[0], z[1], p[2]) + det3(p[0], p[1], z[2]));
      d[2] += s * (det3(p[0], z[1], z[2]) + det3(z[0], p[1], z[2]) + det3(z[0], z[1], p[2]));
      d[3] += s * det3(z[0], z[1], z[2]);
    }
  }
  for (int k = 0; k < 4; k++) {
    r_d[k] = d[k] / 6.0;
  }
}

int el_mesh_is_closed(const ElTopology *topo)
{
  /* is_boundary: a vertex with an edge in other than two used triangles (topology.c) */
  int any = 0;
  for (int v = 0; v < topo->num_verts; v++) {
    if (topo->is_boundary[v]) {
      return 0;
    }
    any |= topo->vert_adj_start[v + 1] > topo->vert_adj_start[v];
  }
  return any;
}

void el_volume_free(ElVolume *vol)
{
  if (vol == NULL) {
    return;
  }
  free(vol->tris);
  free(vol->grad);
  memset(vol, 0, sizeof(*vol));
}

ElStatus el_volume_setup(ElVolume *vol, const ElTopology *topo, const double *rest, ElError *err)
{
  memset(vol, 0, sizeof(*vol));
  if (!el_mesh_is_closed(topo)) {
    int open = 0;
    for (int v = 0; v < topo->num_verts; v++) {
      open += topo->is_boundary[v] != 0;
    }
    return el_error_set(err,
                        EL_ERR_INVALID_ARGUMENT,
                        "preserve volume needs a closed mesh, and %d vertices lie on an open "
                        "or non-manifold edge; close the holes or turn preserve volume off",
                        open);
  }
  const size_t nt = (size_t)topo->num_tris, nv = (size_t)topo->num_verts;
  signed char *sign = malloc(nt > 0 ? nt : 1);
  vol->tris = malloc(sizeof(int) * 3 * (nt > 0 ? nt : 1));
  vol->grad = malloc(sizeof(double) * 3 * (nv > 0 ? nv : 1));
  vol->bytes = sizeof(int) * 3 * nt + sizeof(double) * 3 * nv;
  if (sign == NULL || vol->tris == NULL || vol->grad == NULL) {
    free(sign);
    el_volume_free(vol);
    return el_error_set(err,
                        EL_ERR_NO_MEMORY,
                        "out of memory setting up preserve volume (%zu bytes)",
                        sizeof(int) * 3 * nt + sizeof(double) * 3 * nv + nt);
  }
  const ElStatus st = el_orient_triangles(topo, sign, err);
  if (st != EL_OK) {
    free(sign);
    el_volume_free(vol);
    return st;
  }
  /* the used triangles, each turned to the consistent orientation */
  int count = 0;
  for (size_t t = 0; t < nt; t++) {
    if (!topo->tri_ok[t]) {
      continue;
    }
    const int *v = topo->tris + 3 * t;
    int *o = vol->tris + 3 * (size_t)count++;
    o[0] = v[0];
    o[1] = sign[t] > 0 ? v[1] : v[2];
    o[2] = sign[t] > 0 ? v[2] : v[1];
  }
  free(sign);
  vol->num_tris = count;
  el_mean_corner(topo, rest, vol->center);
  double d[4];
  el_volume_polynomial(vol->tris, NULL, NULL, count, vol->center, rest, NULL, d);
  vol->rest_volume = d[0];
  if (!(fabs(d[0]) > 0.0) || !isfinite(d[0])) {
    el_volume_free(vol);
    return el_error_set(err,
                        EL_ERR_INVALID_ARGUMENT,
                        "preserve volume: the mesh encloses no volume (%g); turn it off",
                        d[0]);
  }
  return EL_OK;
}

double el_volume_gradient(const ElVolume *vol, const double *X, double *g, int num_verts)
{
  memset(g, 0, sizeof(double) * 3 * (size_t)num_verts);
  const double *o = vol->center;
  double volume = 0.0;
  for (int t = 0; t < vol->num_tris; t++) {
    const int *v = vol->tris + 3 * (size_t)t;
    double p[3][3];
    for (int k = 0; k < 3; k++) {
      for (int a = 0; a < 3; a++) {
        p[k][a] = X[3 * (size_t)v[k] + a] - o[a];
      }
    }
    volume += det3(p[0], p[1], p[2]);
    /* d det(p_k, p_k+1, p_k+2) / d p_k = p_k+1 x p_k+2 */
    for (int k = 0; k < 3; k++) {
      const double *q = p[(k + 1) % 3], *r = p[(k + 2) % 3];
      double *gk = g + 3 * (size_t)v[k];
      gk[0] += (q[1] * r[2] - q[2] * r[1]) / 6.0;
      gk[1] += (q[2] * r[0] - q[0] * r[2]) / 6.0;
      gk[2] += (q[0] * r[1] - q[1] * r[0]) / 6.0;
    }
  }
  return volume / 6.0;
}

/* The cubic's derivative at t. */
static double slope(const double d[4], double t)
{
  return d[1] + t * (2.0 * d[2] + 3.0 * t * d[3]);
}

/* Whether the derivative keeps the sign it has at 0 all over [0, t] (a quadratic: checked at
 * t and at its extremum, where that lies inside). */
static int monotone(const double d[4], double t)
{
  const double s0 = slope(d, 0.0);
  if (t == 0.0) {
    return 1;
  }
  if (!(s0 * slope(d, t) > 0.0)) {
    return 0;
  }
  if (d[3] != 0.0) {
    const double e = -d[2] / (3.0 * d[3]);
    if ((t > 0.0 && e > 0.0 && e < t) || (t < 0.0 && e < 0.0 && e > t)) {
      return s0 * slope(d, e) > 0.0;
    }
  }
  return 1;
}

int el_volume_root(const double d[4], double target, double *r_t)
{
  /* the cubic's rounding: each coefficient is a sum of determinants of its own size */
  const double slack = 64.0 * DBL_EPSILON * (fabs(d[0]) + fabs(target));
  double t = 0.0;
  for (int step = 0; step < EL_VOLUME_NEWTON_STEPS; step++) {
    const double f = d[0] - target + t * (d[1] + t * (d[2] + t * d[3]));
    if (fabs(f) <= slack) {
      if (!monotone(d, t)) {
        return 0;
      }
      *r_t = t;
      return 1;
    }
    const double fp = slope(d, t);
    if (!(fabs(fp) > 0.0) || !isfinite(fp)) {
      return 0;
    }
    t -= f / fp;
    if (!isfinite(t)) {
      return 0;
    }
  }
  return 0;
}
