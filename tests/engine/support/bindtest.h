/*
 * bindtest.h - helpers shared by the bind/deform tests (test_bind_deform.c,
 * test_solvers.c, test_dend.c, test_errors.c, ...). Header-only (static functions), on top
 * of support/testmesh.h. Every helper exits through TM_CHECK on failure.
 *
 * The linear modes: BT_NUM_CASES configurations, constraint x energy x Laplacian, case i
 * (0 <= i < BT_NUM_CASES) from bt_case(i, &params, name); the first BT_NUM_HARD_CASES
 * are the hard ones. A loop over every mode reads
 *   for (int i = 0; i < BT_NUM_CASES; i++) { ElParams p; char name[BT_NAME]; bt_case(i, &p, name);
 * ... }
 */
#ifndef BINDTEST_H
#define BINDTEST_H

#include "elastica.h"
#include "testmesh.h"

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *bt_lap_name[EL_LAPLACIAN_COUNT] = {
    "constant", "umbrella", "fujiwara", "cotan-voronoi", "mean-value", "cotan"};
static const char *bt_energy_name[EL_ENERGY_COUNT] = {
    "membrane", "bending", "combined", "total-curvature"};

#define BT_NUM_HARD_CASES (EL_ENERGY_COUNT * EL_LAPLACIAN_COUNT)
#define BT_NUM_CASES (EL_CONSTRAINT_COUNT * BT_NUM_HARD_CASES)
#define BT_NAME 64

/* The defaults with this Laplacian, energy and constraint mode. */
static inline ElParams bt_params(ElLaplacian l, ElEnergy e, ElConstraintMode c)
{
  ElParams p;
  el_params_default(&p);
  p.laplacian = l;
  p.energy = e;
  p.constraint = c;
  return p;
}

/* Case i of constraint x energy x Laplacian (Laplacian fastest, constraint slowest): p is
 * the defaults with those three set, name "energy/laplacian/hard|soft". */
static inline void bt_case(int i, ElParams *p, char name[BT_NAME])
{
  TM_CHECK(i >= 0 && i < BT_NUM_CASES, "case %d out of range", i);
  const int l = i % EL_LAPLACIAN_COUNT, e = i / EL_LAPLACIAN_COUNT % EL_ENERGY_COUNT;
  const int c = i / BT_NUM_HARD_CASES;
  *p = bt_params((ElLaplacian)l, (ElEnergy)e, (ElConstraintMode)c);
  snprintf(name, BT_NAME, "%s/%s/%s", bt_energy_name[e], bt_lap_name[l], c ? "soft" : "hard");
}

static inline void *bt_alloc(size_t bytes)
{
  void *p = malloc(bytes > 0 ? bytes : 1);
  TM_CHECK(p != NULL, "out of memory (%zu bytes)", bytes);
  return p;
}

static inline double *bt_doubles(size_t count)
{
  return (double *)bt_alloc(sizeof(double) * count);
}

/* Bounding-box diagonal of the vertex coordinates. */
static inline double bt_bbox_diag(const TmMesh *m)
{
  double lo[3] = {DBL_MAX, DBL_MAX, DBL_MAX}, hi[3] = {-DBL_MAX, -DBL_MAX, -DBL_MAX};
  for (int v = 0; v < m->num_verts; v++) {
    for (int k = 0; k < 3; k++) {
      lo[k] = fmin(lo[k], m->co[3 * v + k]);
      hi[k] = fmax(hi[k], m->co[3 * v + k]);
    }
  }
  return sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
              (hi[2] - lo[2]) * (hi[2] - lo[2]));
}

/* Roles by x coordinate: x <= x_fixed -> FIXED, x >= x_handle -> HANDLE, else FREE. */
static inline void bt_roles_by_x(TmMesh *m, double x_fixed, double x_handle)
{
  for (int v = 0; v < m->num_verts; v++) {
    const double x = m->co[3 * v];
    m->roles[v] = x <= x_fixed ? EL_ROLE_FIXED : (x >= x_handle ? EL_ROLE_HANDLE : EL_ROLE_FREE);
  }
}

/* Targets = rest, with HANDLE vertices rotated by `angle` (radians) about the axis through
 * `center` parallel to `axis` (unit), then translated by `shift` (may be NULL). */
static inline void bt_targets_rotate(const TmMesh *m,
                                     const double center[3],
                                     const double axis[3],
                                     double angle,
                                     const double shift[3],
                                     double *targets)
{
  const double c = cos(angle), s = sin(angle);
  memcpy(targets, m->co, sizeof(double) * 3 * (size_t)m->num_verts);
  for (int v = 0; v < m->num_verts; v++) {
    if (m->roles[v] != EL_ROLE_HANDLE) {
      continue;
    }
    const double p[3] = {
        m->co[3 * v] - center[0], m->co[3 * v + 1] - center[1], m->co[3 * v + 2] - center[2]};
    const double kd = axis[0] * p[0] + axis[1] * p[1] + axis[2] * p[2];
    const double kx[3] = {axis[1] * p[2] - axis[2] * p[1],
                          axis[2] * p[0] - axis[0] * p[2],
                          axis[0] * p[1] - axis[1] * p[0]};
    for (int k = 0; k < 3; k++) {
      /* Rodrigues */
      targets[3 * v + k] = center[k] + p[k] * c + kx[k] * s + axis[k] * kd * (1.0 - c) +
                           (shift ? shift[k] : 0.0);
    }
  }
}

/* bt_targets_rotate into a new array (caller frees) */
static inline double *bt_targets_rotated(const TmMesh *m,
                                         const double center[3],
                                         const double axis[3],
                                         double angle,
                                         const double shift[3])
{
  double *targets = bt_doubles(3 * (size_t)m->num_verts);
  bt_targets_rotate(m, center, axis, angle, shift, targets);
  return targets;
}

/* max_i |a_i - b_i| over 3 * n entries */
static inline double bt_max_diff(const double *a, const double *b, int n)
{
  double m = 0.0;
  for (int i = 0; i < 3 * n; i++) {
    const double d = fabs(a[i] - b[i]);
    if (!(d <= m)) {
      m = d;
    }
  }
  return m;
}

static inline ElBind *bt_bind_input(const ElMeshInput *mesh, const ElParams *p, const char *what)
{
  const ElMeshInput in = *mesh;
  ElBind *b = NULL;
  ElError err;
  memset(&err, 0, sizeof(err));
  const ElStatus st = el_bind(&in, p, &b, &err);
  TM_CHECK(st == EL_OK && b != NULL,
           "%s: el_bind returned %s: %s",
           what,
           el_status_name(st),
           err.message);
  return b;
}

static inline ElBind *bt_bind(const TmMesh *m, const ElParams *p, const char *what)
{
  const ElMeshInput in = tm_input(m);
  return bt_bind_input(&in, p, what);
}

static inline void bt_deform(
    ElBind *b, const double *targets, double *out, ElDeformInfo *info, const char *what)
{
  ElError err;
  memset(&err, 0, sizeof(err));
  const ElStatus st = el_deform(b, targets, out, info, &err);
  TM_CHECK(st == EL_OK, "%s: el_deform returned %s: %s", what, el_status_name(st), err.message);
}

/* Binds, deforms once, frees; out receives the result. */
static inline void bt_solve_once(const TmMesh *m,
                                 const ElParams *p,
                                 const double *targets,
                                 double *out,
                                 ElDeformInfo *info,
                                 const char *what)
{
  ElBind *b = bt_bind(m, p, what);
  bt_deform(b, targets, out, info, what);
  el_bind_free(b);
}

/* The detail tests' bar: a box bar along x, 4 x 0.5 x 0.5 (32 x 4 x 4 cells), jittered by
 * `jitter` (0: none; tm_jitter's stream 11), fixed at x <= 0.2, handle at x >= 3.8. */
static inline TmMesh bt_detail_bar(double jitter)
{
  TmMesh m = tm_box_bar(32, 4, 4, 4.0, 0.5, 0.5);
  if (jitter > 0.0) {
    tm_jitter(&m, jitter, 11u);
  }
  bt_roles_by_x(&m, 0.2, 3.8);
  return m;
}

/* co[i] *= s for the 3 * num_verts coordinates */
static inline void bt_scale_coords(double *co, int num_verts, double s)
{
  for (int i = 0; i < 3 * num_verts; i++) {
    co[i] *= s;
  }
}

/* Deforms m scaled by s (rest and targets) and checks that the result scaled back by 1/s is
 * ref, the deform of m itself, within tol x the bounding-box diagonal of m. */
static inline void bt_check_scaled(const TmMesh *m,
                                   const ElParams *p,
                                   const double *targets,
                                   const double *ref,
                                   double s,
                                   double tol,
                                   const char *what)
{
  const int nv = m->num_verts;
  const size_t n3 = 3 * (size_t)nv;
  const double diag = bt_bbox_diag(m);
  double *st = bt_doubles(n3), *out = bt_doubles(n3);
  TmMesh ms = tm_copy(m);
  bt_scale_coords(ms.co, nv, s);
  memcpy(st, targets, sizeof(double) * n3);
  bt_scale_coords(st, nv, s);
  bt_solve_once(&ms, p, st, out, NULL, what);
  bt_scale_coords(out, nv, 1.0 / s);
  const double d = bt_max_diff(out, ref, nv);
  TM_CHECK(d <= tol * diag,
           "%s: the mesh scaled by %g differs from the scaled result by %.3g x diagonal (> %g)",
           what,
           s,
           d / diag,
           tol);
  tm_free(&ms);
  free(st);
  free(out);
}

#endif /* BINDTEST_H */
