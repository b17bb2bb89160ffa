/*
 * test_volume.c - the enclosed volume (volume.c) and the detail modes' Preserve Volume
 * (ElParams.preserve_volume).
 *
 *  1. the volume's cubic: the box bar 4 x 0.5 x 0.5 encloses 1 (to 1e-12), also with every
 *     third triangle's corners reversed (each counted in one orientation) and 1e6 from the
 *     origin; moving every vertex by Z = s (X - o) gives V(X + t Z) = (1 + s t)^3 V, so the
 *     coefficients are V (1, 3 s, 3 s^2, s^3) (to 1e-12 relative), and el_volume_root finds
 *     the t of a volume of 1.5 from that cubic (to 1e-12);
 *  2. the gradient: el_volume_gradient against central differences of the volume (to 1e-7
 *     relative, every coordinate of a few vertices of a jittered bar), and the volume it
 *     returns is el_volume_polynomial's d0, bit for bit;
 *  3. Preserve Volume: the jittered bar, handle turned 90 degrees, in DEND, ARAP and SR-ARAP,
 *     hard and soft: the result encloses the rest volume to 1e-9 (el_measure), where without
 *     it the volume is off by more than 1e-4 (measured 5e-4 to 6e-3);
 *     ElDeformInfo.volume_before equals the volume ratio of the run without it (the same
 *     iteration, to 1e-9) and volume_restored is 1; the hard constraints hold bit for bit; the
 *     rigidity error stays within 1.1 x the one without (measured: up to 0.3 % higher); the
 *     same targets again return the same bits;
 *  4. the same with DEND on the mean-value Laplacian (a non-symmetric system, LU) and with ARAP
 *     on the iterative solvers (GMRES hard, LSQR soft);
 *  5. frames: ARAP run to its tolerance, then targets moved by 1e-9 of the diagonal: the warm
 *     start stops after one solve (it measures from the iteration's own result, not the
 *     corrected one), both results keep the volume, and the same targets again take no solve;
 *  6. ARAP: a rigid motion of every constrained vertex still returns that motion of the whole
 *     mesh (to 1e-9 of the diagonal: its volume is already right; DEND's and SR-ARAP's
 *     iterations do not reach a rigid motion this closely); in every mode targets at rest
 *     return the rest shape bit for bit;
 *  7. errors: an open mesh (a grid) with preserve_volume is EL_ERR_INVALID_ARGUMENT, with a
 *     message that names the closed mesh; so is preserve_volume with detail none, and a value
 *     other than 0 and 1.
 * And in 1: el_volume_root refuses a root behind a turn of the cubic and finds a monotone
 * cubic's root.
 */
#include "bindtest.h"
#include "solver.h"

#include <stdio.h>

#define PI 3.14159265358979323846

/* The box bar along x, 4 x 0.5 x 0.5, fixed at x <= 0.2, handle at x >= 3.8, jittered (1) or
 * not (0). */
static TmMesh make_bar(int jitter)
{
  return bt_detail_bar(jitter ? 0.01 : 0.0);
}

/* The bar's targets: the handle turned 90 degrees about y through its end's centre, then
 * moved by shift (may be NULL). */
static double *turned(const TmMesh *m, const double shift[3])
{
  const double center[3] = {3.9, 0.25, 0.25}, axis[3] = {0.0, 1.0, 0.0};
  return bt_targets_rotated(m, center, axis, PI / 2, shift);
}

static double volume_of(const TmMesh *m, const double *co)
{
  ElMeshInput in = tm_input(m);
  ElTopology topo;
  ElError err;
  TM_CHECK(el_topology_build(&in, &topo, &err) == EL_OK, "topology: %s", err.message);
  ElVolume vol;
  TM_CHECK(el_volume_setup(&vol, &topo, m->co, &err) == EL_OK, "volume: %s", err.message);
  double d[4];
  el_volume_polynomial(vol.tris, NULL, NULL, vol.num_tris, vol.center, co, NULL, d);
  el_volume_free(&vol);
  el_topology_free(&topo);
  return d[0];
}

static void test_cubic(void)
{
  TmMesh m = make_bar(0);
  const double v = volume_of(&m, m.co);
  printf("box bar volume %.15g\n", v);
  TM_CHECK(fabs(v - 1.0) <= 1e-12, "the 4 x 0.5 x 0.5 bar encloses %.15g", v);

  TmMesh r = tm_copy(&m);
  tm_reverse_triangles(&r, 3);
  const double vr = volume_of(&r, r.co);
  TM_CHECK(fabs(vr - 1.0) <= 1e-12, "with reversed faces the bar encloses %.15g", vr);
  tm_free(&r);

  TmMesh far = tm_copy(&m);
  for (int i = 0; i < 3 * far.num_verts; i++) {
    far.co[i] += 1e6;
  }
  const double vf = volume_of(&far, far.co);
  TM_CHECK(fabs(vf - 1.0) <= 1e-9, "1e6 from the origin the bar encloses %.15g", vf);
  tm_free(&far);

  /* Z = s (X - o): a uniform scale about o */
  ElMeshInput in = tm_input(&m);
  ElTopology topo;
  ElError err;
  TM_CHECK(el_topology_build(&in, &topo, &err) == EL_OK, "topology: %s", err.message);
  ElVolume vol;
  TM_CHECK(el_volume_setup(&vol, &topo, m.co, &err) == EL_OK, "volume: %s", err.message);
  const double s = 0.3;
  double *Z = bt_doubles(3 * (size_t)m.num_verts);
  for (int i = 0; i < m.num_verts; i++) {
    for (int a = 0; a < 3; a++) {
      Z[3 * i + a] = s * (m.co[3 * i + a] - vol.center[a]);
    }
  }
  double d[4];
  el_volume_polynomial(vol.tris, NULL, NULL, vol.num_tris, vol.center, m.co, Z, d);
  const double want[4] = {1.0, 3.0 * s, 3.0 * s * s, s * s * s};
  for (int k = 0; k < 4; k++) {
    TM_CHECK(fabs(d[k] - want[k]) <= 1e-12, "coefficient %d: %.15g, want %.15g", k, d[k], want[k]);
  }
  double t = 0.0;
  TM_CHECK(el_volume_root(d, 1.5, &t), "no root for a volume of 1.5");
  const double t_want = (cbrt(1.5) - 1.0) / s;
  TM_CHECK(fabs(t - t_want) <= 1e-12, "root %.15g, want %.15g", t, t_want);
  TM_CHECK(vol.rest_volume == d[0], "the rest volume");
  /* (t - 3)(t^2 + 1): Newton's method from 0 lands on its root 3 at once, but the cubic turns
   * twice on the way (the volume would first move away from its target): refused */
  const double turning[4] = {-3.0, 1.0, -3.0, 1.0};
  TM_CHECK(!el_volume_root(turning, 0.0, &t), "a root behind two turns was accepted (%g)", t);
  /* a monotone cubic, t^3 + t - 10: its root 2 */
  const double rising[4] = {-10.0, 1.0, 0.0, 1.0};
  TM_CHECK(el_volume_root(rising, 0.0, &t) && fabs(t - 2.0) <= 1e-12, "root %.15g, want 2", t);
  free(Z);
  el_volume_free(&vol);
  el_topology_free(&topo);
  tm_free(&m);
}

static void test_gradient(void)
{
  TmMesh m = make_bar(1);
  ElMeshInput in = tm_input(&m);
  ElTopology topo;
  ElError err;
  TM_CHECK(el_topology_build(&in, &topo, &err) == EL_OK, "topology: %s", err.message);
  ElVolume vol;
  TM_CHECK(el_volume_setup(&vol, &topo, m.co, &err) == EL_OK, "volume: %s", err.message);
  double *X = bt_doubles(3 * (size_t)m.num_verts), *g = bt_doubles(3 * (size_t)m.num_verts);
  memcpy(X, m.co, sizeof(double) * 3 * (size_t)m.num_verts);
  const double volume = el_volume_gradient(&vol, X, g, m.num_verts);
  double d0[4];
  el_volume_polynomial(vol.tris, NULL, NULL, vol.num_tris, vol.center, X, NULL, d0);
  TM_CHECK(volume == d0[0], "the gradient's volume %.17g, the cubic's %.17g", volume, d0[0]);
  const double h = 1e-5;
  double worst = 0.0;
  for (int v = 0; v < m.num_verts; v += 97) {
    for (int a = 0; a < 3; a++) {
      double dp[4], dm[4];
      const double x = X[3 * v + a];
      X[3 * v + a] = x + h;
      el_volume_polynomial(vol.tris, NULL, NULL, vol.num_tris, vol.center, X, NULL, dp);
      X[3 * v + a] = x - h;
      el_volume_polynomial(vol.tris, NULL, NULL, vol.num_tris, vol.center, X, NULL, dm);
      X[3 * v + a] = x;
      const double fd = (dp[0] - dm[0]) / (2.0 * h);
      const double e = fabs(fd - g[3 * v + a]) / fmax(fabs(fd), 1e-3);
      worst = fmax(worst, e);
    }
  }
  printf("volume gradient against central differences: %.3e relative\n", worst);
  TM_CHECK(worst <= 1e-7, "the volume's gradient is off by %.3e", worst);
  free(X);
  free(g);
  el_volume_free(&vol);
  el_topology_free(&topo);
  tm_free(&m);
}

static double volume_ratio(const TmMesh *m, const double *out, double *r_rigidity)
{
  const ElMeshInput in = tm_input(m);
  ElMeasure me;
  ElError err;
  TM_CHECK(el_measure(&in, out, &me, &err) == EL_OK && me.closed, "measure: %s", err.message);
  *r_rigidity = me.rigidity_error;
  return me.volume_ratio;
}

static void test_preserve(void)
{
  TmMesh m = make_bar(1);
  const int nv = m.num_verts;
  double *targets = turned(&m, NULL);
  double *out = bt_doubles(3 * (size_t)nv), *out_off = bt_doubles(3 * (size_t)nv);
  double *again = bt_doubles(3 * (size_t)nv);
  for (int mode = EL_DETAIL_DEND; mode < EL_DETAIL_COUNT; mode++) {
    for (int c = 0; c < EL_CONSTRAINT_COUNT; c++) {
      char name[64];
      snprintf(name, sizeof(name), "detail %d, %s", mode, c ? "soft" : "hard");
      ElParams p;
      el_params_default(&p);
      p.detail = (ElDetail)mode;
      p.constraint = (ElConstraintMode)c;
      ElBind *off = bt_bind(&m, &p, name);
      p.preserve_volume = 1;
      ElBind *on = bt_bind(&m, &p, name);
      ElDeformInfo info_off, info;
      bt_deform(off, targets, out_off, &info_off, name);
      bt_deform(on, targets, out, &info, name);
      double rig_off, rig;
      const double v_off = volume_ratio(&m, out_off, &rig_off), v = volume_ratio(&m, out, &rig);
      printf("%s: volume %.9f -> %.12f (before the correction %.9f), rigidity %.4e -> %.4e\n",
             name,
             v_off,
             v,
             info.volume_before,
             rig_off,
             rig);
      TM_CHECK(fabs(v_off - 1.0) > 1e-4, "%s: the volume changed too little to test", name);
      TM_CHECK(fabs(v - 1.0) <= 1e-9, "%s: preserve volume left a ratio of %.12f", name, v);
      TM_CHECK(info.volume_restored == 1 && info_off.volume_restored == 0,
               "%s: volume_restored %d and %d",
               name,
               info.volume_restored,
               info_off.volume_restored);
      TM_CHECK(fabs(info.volume_before - v_off) <= 1e-9,
               "%s: the volume before the correction %.12f, the run without it %.12f",
               name,
               info.volume_before,
               v_off);
      TM_CHECK(rig <= 1.1 * rig_off, "%s: rigidity %.4e against %.4e without", name, rig, rig_off);
      if (c == EL_CONSTRAINT_HARD) {
        for (int i = 0; i < nv; i++) {
          if (m.roles[i] != EL_ROLE_FREE) {
            TM_CHECK(memcmp(out + 3 * i, targets + 3 * i, sizeof(double) * 3) == 0,
                     "%s: constrained vertex %d moved off its target",
                     name,
                     i);
          }
        }
      }
      /* the same targets: the same bits, without a solve */
      bt_deform(on, targets, again, &info, name);
      TM_CHECK(memcmp(out, again, sizeof(double) * 3 * (size_t)nv) == 0,
               "%s: the same targets gave other positions",
               name);
      el_bind_free(off);
      el_bind_free(on);
    }
  }
  free(targets);
  free(out);
  free(out_off);
  free(again);
  tm_free(&m);
}

/* The same on other systems: DEND with the mean-value Laplacian (a non-symmetric system, LU:
 * z = K^-1 grad V is then the system's response, not the least-energy displacement, and the
 * volume still holds) and ARAP with the iterative solvers (GMRES hard, LSQR soft). */
static void test_other_systems(void)
{
  TmMesh m = make_bar(1);
  const int nv = m.num_verts;
  double *targets = turned(&m, NULL);
  double *out = bt_doubles(3 * (size_t)nv);
  for (int q = 0; q < 3; q++) {
    ElParams p;
    el_params_default(&p);
    p.preserve_volume = 1;
    if (q == 0) {
      p.detail = EL_DETAIL_DEND;
      p.laplacian = EL_LAPLACIAN_MEAN_VALUE;
    }
    else {
      p.detail = EL_DETAIL_ARAP;
      p.solver = EL_SOLVER_ITERATIVE;
      p.tolerance = 1e-10;
      p.max_iterations = 5000;
      p.constraint = q == 1 ? EL_CONSTRAINT_HARD : EL_CONSTRAINT_SOFT;
    }
    const char *name = q == 0 ? "DEND mean value (LU)" : (q == 1 ? "ARAP GMRES" : "ARAP LSQR");
    ElBind *b = bt_bind(&m, &p, name);
    ElBindInfo bi;
    TM_CHECK(el_bind_info(b, &bi) == EL_OK && (q != 0 || !bi.symmetric) &&
                 (q == 0 || !bi.factorized),
             "%s: not the system meant",
             name);
    ElDeformInfo info;
    bt_deform(b, targets, out, &info, name);
    double rig;
    const double v = volume_ratio(&m, out, &rig);
    printf("%s: volume %.9f before the correction, %.12f after\n", name, info.volume_before, v);
    TM_CHECK(info.volume_restored && fabs(v - 1.0) <= 1e-9 &&
                 fabs(info.volume_before - 1.0) > 1e-4,
             "%s: volume %.12f (restored %d, before %.9f)",
             name,
             v,
             info.volume_restored,
             info.volume_before);
    el_bind_free(b);
  }
  free(targets);
  free(out);
  tm_free(&m);
}

/* Frames: ARAP run to a tolerance of 1e-5 of the diagonal, then targets changed by 1e-9 of
 * it: the warm start stops after its first solve (it measures from the iteration's own result,
 * not the corrected one, which is further away than the tolerance), and both results keep the
 * volume; the same targets again take no solve. */
static void test_frames(void)
{
  TmMesh m = make_bar(1);
  const int nv = m.num_verts;
  const double diag = bt_bbox_diag(&m);
  const double nudge[3] = {1e-9 * diag, 0.0, 0.0};
  double *targets = turned(&m, NULL), *moved = turned(&m, nudge);
  double *out = bt_doubles(3 * (size_t)nv), *out2 = bt_doubles(3 * (size_t)nv);
  ElParams p;
  el_params_default(&p);
  p.detail = EL_DETAIL_ARAP;
  p.preserve_volume = 1;
  p.detail_iterations = 1000;
  p.detail_tolerance = 1e-5;
  ElBind *b = bt_bind(&m, &p, "frames");
  ElDeformInfo info;
  bt_deform(b, targets, out, &info, "frame 1");
  const int first = info.detail_iterations;
  double rig;
  const double v1 = volume_ratio(&m, out, &rig);
  bt_deform(b, moved, out2, &info, "frame 2");
  const double v2 = volume_ratio(&m, out2, &rig);
  printf(
      "frames: %d solves, then %d for targets moved by 1e-9 of the diagonal; volume %.12f, "
      "%.12f; the two results %.3e of the diagonal apart\n",
      first,
      info.detail_iterations,
      v1,
      v2,
      bt_max_diff(out, out2, nv) / diag);
  TM_CHECK(first > 1 && first < 1000, "frame 1 did not stop on its tolerance (%d solves)", first);
  TM_CHECK(info.detail_iterations == 1, "frame 2 took %d solves", info.detail_iterations);
  TM_CHECK(fabs(v1 - 1.0) <= 1e-9 && fabs(v2 - 1.0) <= 1e-9, "volumes %.12f, %.12f", v1, v2);
  bt_deform(b, moved, out, &info, "frame 3");
  TM_CHECK(info.detail_iterations == 0 && memcmp(out, out2, sizeof(double) * 3 * (size_t)nv) == 0,
           "the same targets took %d solves or gave other positions",
           info.detail_iterations);
  el_bind_free(b);
  free(targets);
  free(moved);
  free(out);
  free(out2);
  tm_free(&m);
}

static void test_rigid_and_rest(void)
{
  TmMesh m = make_bar(1);
  const int nv = m.num_verts;
  const double diag = bt_bbox_diag(&m);
  /* the constrained vertices moved by one rotation (70 degrees about a skew axis) and a
   * translation: the targets of the whole mesh's rigid motion */
  const double center[3] = {1.0, -0.5, 2.0}, axis[3] = {0.48, 0.6, 0.64};
  const double shift[3] = {0.3, -1.2, 0.7};
  double *rigid = bt_doubles(3 * (size_t)nv);
  TmMesh all = tm_copy(&m);
  for (int i = 0; i < nv; i++) {
    all.roles[i] = EL_ROLE_HANDLE;
  }
  bt_targets_rotate(&all, center, axis, 70.0 * PI / 180.0, shift, rigid);
  tm_free(&all);
  double *out = bt_doubles(3 * (size_t)nv);
  for (int mode = EL_DETAIL_DEND; mode < EL_DETAIL_COUNT; mode++) {
    ElParams p;
    el_params_default(&p);
    p.detail = (ElDetail)mode;
    p.preserve_volume = 1;
    p.detail_iterations = 300;
    p.detail_tolerance = 1e-12;
    ElBind *b = bt_bind(&m, &p, "rigid");
    ElDeformInfo info;
    if (mode == EL_DETAIL_ARAP) {
      bt_deform(b, rigid, out, &info, "rigid");
      const double d = bt_max_diff(out, rigid, nv) / diag;
      printf("detail %d, preserve volume: rigid motion reproduced to %.3e of the diagonal\n",
             mode,
             d);
      TM_CHECK(d <= 1e-9, "detail %d: the rigid motion came back %.3e off", mode, d);
    }
    bt_deform(b, m.co, out, &info, "rest");
    TM_CHECK(memcmp(out, m.co, sizeof(double) * 3 * (size_t)nv) == 0 && info.volume_restored,
             "detail %d: targets at rest did not return the rest shape",
             mode);
    el_bind_free(b);
  }
  free(rigid);
  free(out);
  tm_free(&m);
}

static void expect_invalid(const TmMesh *m, const ElParams *p, const char *word, const char *what)
{
  const ElMeshInput in = tm_input(m);
  ElBind *b = NULL;
  ElError err;
  memset(&err, 0, sizeof(err));
  const ElStatus st = el_bind(&in, p, &b, &err);
  printf("%s: %s: %s\n", what, el_status_name(st), err.message);
  TM_CHECK(st == EL_ERR_INVALID_ARGUMENT && b == NULL && strstr(err.message, word) != NULL,
           "%s: el_bind returned %s (%s)",
           what,
           el_status_name(st),
           err.message);
}

static void test_errors(void)
{
  TmMesh grid = tm_grid(12, 8, 2.0, 1.0, 0, 0.0);
  bt_roles_by_x(&grid, 0.2, 1.8);
  ElParams p;
  el_params_default(&p);
  p.detail = EL_DETAIL_ARAP;
  p.preserve_volume = 1;
  expect_invalid(&grid, &p, "closed", "open mesh");
  TmMesh bar = make_bar(0);
  p.detail = EL_DETAIL_NONE;
  expect_invalid(&bar, &p, "detail", "detail none");
  p.detail = EL_DETAIL_DEND;
  p.preserve_volume = 2;
  expect_invalid(&bar, &p, "preserve volume", "value 2");
  tm_free(&grid);
  tm_free(&bar);
}

int main(void)
{
  test_cubic();
  test_gradient();
  test_preserve();
  test_other_systems();
  test_frames();
  test_rigid_and_rest();
  test_errors();
  printf("test_volume: all checks passed\n");
  return 0;
}
