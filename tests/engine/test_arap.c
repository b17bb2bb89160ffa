/*
 * test_arap.c - the as-rigid-as-possible modes (detail = EL_DETAIL_ARAP and SR_ARAP;
 * detail.c, arap.c) and el_measure.
 *
 *  1. a rigid motion: every constrained vertex moved by one rigid motion (rotation of 70
 *     degrees about a skew axis, plus a translation) returns that motion of the whole mesh
 *     to 1e-9 relative (hard and soft), ARAP's quasi-Newton iteration within 120 solves;
 *     el_measure's rigidity error of it is ~0 and its volume ratio 1;
 *  2. targets at rest return the rest shape bitwise;
 *  3. the ARAP energy (plus the soft penalty) never increases from one iteration to the
 *     next and is recorded after every solve (hard and soft, on a jittered bar bent and
 *     twisted by 90 and by 180 degrees, where some quasi-Newton steps are rejected), the
 *     rotations stay proper, and the same targets again return the same bits without a solve;
 *  4. on the twisted bar and on the bumped plane turned 90 degrees, ARAP's and SR-ARAP's
 *     rigidity error is below the stated fraction of linear bending's;
 *  5. el_measure: a uniform scale by s has mean edge change |s - 1|, volume ratio s^3, also
 *     1e6 from the origin and with every other face's corners reversed; on two parts, one
 *     doubled in size, faces reversed here and there (the first face of a part too) do not
 *     change the volume ratio;
 *  6. the local step's own vertex order (arap_order.c): a bar whose vertices are numbered at
 *     random gets the slots (the bar's own numbering is local), and ARAP and SR-ARAP, hard
 *     and soft, give it the same result as the bar's own numbering, vertex for vertex, to
 *     1e-9 of the diagonal, from the linear start too and in a second, warm-started deform
 *     (the fits and the solves are the same; only the merit's sum, and so the step scale, is
 *     rounded differently).
 *  7. ARAP's solves read the factor in single precision, and only ARAP's (DEND, SR-ARAP with
 *     smoothing and the linear energy stay in double); against double solves its result
 *     after 20 iterations moves by at most 1e-6 of the diagonal and its converged result by
 *     at most 1e-10 (hard and soft; measured 2e-8 and 2e-12): the gradient is exact.
 * 1-3 run from both cold starts (detail_start IDENTITY and LINEAR), and with either a deform
 * after el_bind_reset_warm_start equals the first deform of a fresh handle bitwise (the result
 * does not depend on what the handle deformed before).
 */
#include "bindtest.h"
#include "solver.h"

#include <stdio.h>

#define PI 3.14159265358979323846

/* the cold start the tests 1-3 run with (main runs them with both) */
static ElDetailStart g_start = EL_DETAIL_START_IDENTITY;

static void rigid_transform(
    const double *in, int nv, const double R[9], const double t[3], double *out)
{
  for (int v = 0; v < nv; v++) {
    const double *x = in + 3 * v;
    for (int k = 0; k < 3; k++) {
      out[3 * v + k] = R[3 * k] * x[0] + R[3 * k + 1] * x[1] + R[3 * k + 2] * x[2] + t[k];
    }
  }
}

static void axis_angle(const double axis_in[3], double angle, double R[9])
{
  const double n = sqrt(axis_in[0] * axis_in[0] + axis_in[1] * axis_in[1] +
                        axis_in[2] * axis_in[2]);
  const double a[3] = {axis_in[0] / n, axis_in[1] / n, axis_in[2] / n};
  el_rotation_axis_angle(a, angle, R);
}

static TmMesh make_bar(void)
{
  return bt_detail_bar(0.02);
}

static double rigidity(const TmMesh *m, const double *co)
{
  ElMeshInput in = tm_input(m);
  ElMeasure me;
  ElError err;
  TM_CHECK(el_measure(&in, co, &me, &err) == EL_OK, "el_measure: %s", err.message);
  return me.rigidity_error;
}

static void test_rigid_motion(void)
{
  TmMesh m = make_bar();
  const int nv = m.num_verts;
  const double diag = bt_bbox_diag(&m);
  double *targets = bt_doubles(3 * (size_t)nv), *out = bt_doubles(3 * (size_t)nv);
  double R[9];
  const double axis[3] = {0.3, -1.0, 0.6}, t[3] = {0.7, -0.2, 1.1};
  axis_angle(axis, 70.0 * PI / 180.0, R);
  rigid_transform(m.co, nv, R, t, targets);
  const ElDetail modes[1] = {EL_DETAIL_ARAP};
  for (int q = 0; q < 1; q++) {
    for (int c = 0; c < EL_CONSTRAINT_COUNT; c++) {
      ElParams p;
      el_params_default(&p);
      p.detail = modes[q];
      p.detail_start = g_start;
      p.constraint = (ElConstraintMode)c;
      p.detail_tolerance = 1e-14;
      p.detail_iterations = 1500;
      ElDeformInfo info;
      bt_solve_once(&m, &p, targets, out, &info, "rigid motion");
      const double err = bt_max_diff(out, targets, nv) / diag;
      printf("rigid motion %s %s (%s start): max error %.3e x diag, %d iterations\n",
             q ? "SR-ARAP" : "ARAP",
             c ? "soft" : "hard",
             g_start == EL_DETAIL_START_LINEAR ? "linear" : "identity",
             err,
             info.detail_iterations);
      TM_CHECK(err <= 1e-9, "rigid motion not reproduced: %.3e x diag", err);
      /* ARAP's quasi-Newton iteration (quasi_newton.c) gets there in 83-91 solves; the plain
       * alternation stops far short of 1e-9 within these 1500, the Anderson-accelerated one
       * took 104-118 and the quasi-Newton one without its step scale 133 */
      TM_CHECK(info.detail_iterations <= 120,
               "the quasi-Newton iteration took %d solves (at most 120)",
               info.detail_iterations);
    }
  }
  ElMeshInput in = tm_input(&m);
  ElMeasure me;
  ElError e;
  TM_CHECK(el_measure(&in, targets, &me, &e) == EL_OK, "el_measure: %s", e.message);
  TM_CHECK(me.rigidity_error <= 1e-20 && me.closed && fabs(me.volume_ratio - 1.0) <= 1e-12 &&
               me.mean_edge_change <= 1e-12,
           "measure of a rigid motion: rigidity %g, closed %d, volume %g, edges %g",
           me.rigidity_error,
           me.closed,
           me.volume_ratio,
           me.mean_edge_change);
  free(targets);
  free(out);
  tm_free(&m);
}

static void test_rest(void)
{
  TmMesh m = make_bar();
  const int nv = m.num_verts;
  double *out = bt_doubles(3 * (size_t)nv), *bent = bt_doubles(3 * (size_t)nv);
  const double center[3] = {3.8, 0.25, 0.25}, axis[3] = {0.0, 1.0, 0.0};
  bt_targets_rotate(&m, center, axis, 1.2, NULL, bent);
  const ElDetail modes[2] = {EL_DETAIL_ARAP, EL_DETAIL_SR_ARAP};
  for (int q = 0; q < 2; q++) {
    for (int c = 0; c < EL_CONSTRAINT_COUNT; c++) {
      ElParams p;
      el_params_default(&p);
      p.detail = modes[q];
      p.detail_start = g_start;
      p.constraint = (ElConstraintMode)c;
      ElBind *b = bt_bind(&m, &p, "rest");
      bt_deform(b, m.co, out, NULL, "rest (fresh)");
      TM_CHECK(bt_max_diff(out, m.co, nv) == 0.0, "rest not reproduced on a fresh handle");
      bt_deform(b, bent, out, NULL, "bend");
      bt_deform(b, m.co, out, NULL, "rest (after a bend)");
      TM_CHECK(bt_max_diff(out, m.co, nv) == 0.0, "rest not reproduced after a bend");
      /* history independence: bend, rest, reset, bend again = a fresh handle's first bend */
      double *again = bt_doubles(3 * (size_t)nv), *fresh = bt_doubles(3 * (size_t)nv);
      el_bind_reset_warm_start(b);
      bt_deform(b, bent, again, NULL, "bend after reset");
      ElBind *f = bt_bind(&m, &p, "fresh");
      bt_deform(f, bent, fresh, NULL, "bend (fresh)");
      TM_CHECK(bt_max_diff(again, fresh, nv) == 0.0,
               "a deform after el_bind_reset_warm_start differs from a fresh handle's by %g",
               bt_max_diff(again, fresh, nv));
      ElBindInfo bi;
      el_bind_info(b, &bi);
      TM_CHECK(bi.linear_start == (g_start == EL_DETAIL_START_LINEAR),
               "ElBindInfo.linear_start %d",
               bi.linear_start);
      el_bind_free(f);
      free(again);
      free(fresh);
      el_bind_free(b);
    }
  }
  free(out);
  free(bent);
  tm_free(&m);
}

/* The merit (ARAP energy / 4 plus the soft penalty) of the accepted iterates never increases,
 * and the result after k iterations is at least as good as after k - 1 (recomputed from
 * fresh handles); every rotation is proper. */
static void test_monotone(void)
{
  TmMesh m = make_bar();
  const int nv = m.num_verts;
  double *targets = bt_doubles(3 * (size_t)nv), *out = bt_doubles(3 * (size_t)nv);
  double *again = bt_doubles(3 * (size_t)nv);
  const double center[3] = {3.8, 0.25, 0.25}, axis[3] = {1.0, 0.0, 1.0 / 3.0};
  const double an = sqrt(1.0 + 1.0 / 9.0);
  const double unit[3] = {axis[0] / an, axis[1] / an, axis[2] / an};
  /* 90 degrees, and 180, where some quasi-Newton steps fail Armijo's test and the plain step
   * is taken instead */
  const double angles[2] = {PI / 2, PI};
  const int iterations[2] = {40, 60};
  for (int a = 0; a < 2; a++) {
    bt_targets_rotate(&m, center, unit, angles[a], NULL, targets);
    for (int c = 0; c < EL_CONSTRAINT_COUNT; c++) {
      ElParams p;
      el_params_default(&p);
      p.detail = EL_DETAIL_ARAP;
      p.detail_start = g_start;
      p.constraint = (ElConstraintMode)c;
      p.detail_iterations = iterations[a];
      p.detail_tolerance = 1e-300;
      ElBind *b = bt_bind(&m, &p, "monotone");
      ElDeformInfo info;
      bt_deform(b, targets, out, &info, "monotone");
      const int its = info.detail_iterations;
      TM_CHECK(its == iterations[a], "expected %d iterations, got %d", iterations[a], its);
      const ElDetailState *ds = &b->detail;
      for (int k = 0; k + 1 < its; k++) {
        printf("ARAP %s %3.0f deg: merit after %2d solves: %.12e\n",
               c ? "soft" : "hard",
               angles[a] * 180.0 / PI,
               k + 1,
               ds->merit_trace[k]);
        /* every solve has its entry (the trace starts zeroed) */
        TM_CHECK(ds->merit_trace[k] > 0.0, "no merit recorded after solve %d", k + 1);
        TM_CHECK(k == 0 || ds->merit_trace[k] <= ds->merit_trace[k - 1] * (1.0 + 1e-9),
                 "merit rose from %.12e to %.12e at iteration %d",
                 ds->merit_trace[k - 1],
                 ds->merit_trace[k],
                 k + 1);
      }
      TM_CHECK(ds->merit_trace[its - 2] < 0.5 * ds->merit_trace[0],
               "the merit barely fell: %g -> %g",
               ds->merit_trace[0],
               ds->merit_trace[its - 2]);
      for (int v = 0; v < nv; v++) {
        const double *R = ds->rot + 9 * v;
        const double det = R[0] * (R[4] * R[8] - R[5] * R[7]) -
                           R[1] * (R[3] * R[8] - R[5] * R[6]) + R[2] * (R[3] * R[7] - R[4] * R[6]);
        TM_CHECK(fabs(det - 1.0) <= 1e-9, "rotation of vertex %d has det %g", v, det);
      }
      /* the same targets again (a redraw): the same bits, no solve */
      bt_deform(b, targets, again, &info, "monotone repeat");
      TM_CHECK(info.detail_iterations == 0 &&
                   memcmp(again, out, sizeof(double) * 3 * (size_t)nv) == 0,
               "a repeated deform took %d solves and moved %.3g",
               info.detail_iterations,
               bt_max_diff(again, out, nv));
      el_bind_free(b);
    }
  }
  free(targets);
  free(out);
  free(again);
  tm_free(&m);
}

typedef struct Case {
  const char *name;
  TmMesh mesh;
  double center[3], axis[3];
  double max_ratio; /* ARAP rigidity error <= max_ratio x linear bending's */
} Case;

static void test_beats_linear(void)
{
  Case cases[2];
  cases[0].name = "bar twisted 90 degrees";
  cases[0].mesh = make_bar();
  memcpy(cases[0].center, (double[3]){3.9, 0.25, 0.25}, sizeof(double) * 3);
  memcpy(cases[0].axis, (double[3]){1.0, 0.0, 0.0}, sizeof(double) * 3);
  cases[0].max_ratio = 0.5;
  cases[1].name = "bumped plane turned 90 degrees";
  cases[1].mesh = tm_grid(41, 41, 2.0, 2.0, 3, 0.15);
  bt_roles_by_x(&cases[1].mesh, 0.1, 1.9);
  memcpy(cases[1].center, (double[3]){1.95, 1.0, 0.0}, sizeof(double) * 3);
  memcpy(cases[1].axis, (double[3]){0.0, 1.0, 0.0}, sizeof(double) * 3);
  cases[1].max_ratio = 0.5;
  for (int q = 0; q < 2; q++) {
    const TmMesh *m = &cases[q].mesh;
    const int nv = m->num_verts;
    double *targets = bt_doubles(3 * (size_t)nv), *out = bt_doubles(3 * (size_t)nv);
    bt_targets_rotate(m, cases[q].center, cases[q].axis, PI / 2, NULL, targets);
    ElParams p;
    el_params_default(&p);
    bt_solve_once(m, &p, targets, out, NULL, cases[q].name);
    const double linear = rigidity(m, out);
    const ElDetail modes[3] = {EL_DETAIL_ARAP, EL_DETAIL_SR_ARAP, EL_DETAIL_DEND};
    const double factor[3] = {1.0, 1.8, 1.0}; /* SR-ARAP: smoother, so less rigid */
    for (int k = 0; k < 3; k++) {
      p.detail = modes[k];
      p.detail_iterations = 30;
      bt_solve_once(m, &p, targets, out, NULL, cases[q].name);
      const double e = rigidity(m, out);
      printf("%s: %s rigidity %.4e, linear bending %.4e (%.3fx)\n",
             cases[q].name,
             k == 0 ? "ARAP" : (k == 1 ? "SR-ARAP" : "DEND"),
             e,
             linear,
             e / linear);
      TM_CHECK(e <= factor[k] * cases[q].max_ratio * linear,
               "%s: rigidity %.4e not below %.2f x linear %.4e",
               cases[q].name,
               e,
               factor[k] * cases[q].max_ratio,
               linear);
    }
    free(targets);
    free(out);
    tm_free(&cases[q].mesh);
  }
}

/* el_measure of co against rest, where co is rest scaled by 1.5 (up to a common shift):
 * closed, volume ratio 3.375 and mean edge change 0.5 to tol; returns the measure. */
static ElMeasure check_scaled(const TmMesh *rest, const double *co, double tol, const char *what)
{
  ElMeshInput in = tm_input(rest);
  ElMeasure me;
  ElError e;
  TM_CHECK(el_measure(&in, co, &me, &e) == EL_OK, "el_measure: %s", e.message);
  TM_CHECK(me.closed && fabs(me.volume_ratio - 3.375) <= tol &&
               fabs(me.mean_edge_change - 0.5) <= tol,
           "uniform scale 1.5, %s: closed %d, volume %.15g, edge change %.15g",
           what,
           me.closed,
           me.volume_ratio,
           me.mean_edge_change);
  return me;
}

/* Two closed parts, an icosphere of radius 1 at the origin and one of radius 0.8 at x = 5;
 * *r_split = the first triangle of the second. */
static TmMesh two_spheres(int *r_split)
{
  TmMesh a = tm_icosphere(3, 1.0), b = tm_icosphere(2, 0.8);
  const double right[3] = {5.0, 0.0, 0.0};
  TmMesh m = tm_concat(&a, &b, right);
  *r_split = a.num_tris;
  tm_free(&a);
  tm_free(&b);
  return m;
}

/* el_measure's volume ratio on two parts whose faces are reversed here and there: the first
 * face of the second part and every seventh face of the first (not its first). The first part
 * doubled in size,
 * the second kept: the ratio of the consistently ordered mesh, where a part oriented from its
 * first face would count the second part's volume negative. */
static void test_measure_parts(void)
{
  int split = 0;
  TmMesh m = two_spheres(&split);
  double *co = bt_doubles(3 * (size_t)m.num_verts);
  memcpy(co, m.co, sizeof(double) * 3 * (size_t)m.num_verts);
  for (int v = 0; v < m.num_verts; v++) {
    if (m.co[3 * v] < 2.5) {
      for (int k = 0; k < 3; k++) {
        co[3 * v + k] = 2.0 * m.co[3 * v + k];
      }
    }
  }
  ElMeshInput in = tm_input(&m);
  ElMeasure me, mr;
  ElError e;
  TM_CHECK(el_measure(&in, co, &me, &e) == EL_OK, "el_measure: %s", e.message);
  TmMesh r = tm_copy(&m);
  for (int f = 0; f < r.num_tris; f++) {
    if (f == split || (f < split && f % 7 == 3)) {
      const int tmp = r.tris[3 * f + 1];
      r.tris[3 * f + 1] = r.tris[3 * f + 2];
      r.tris[3 * f + 2] = tmp;
    }
  }
  ElMeshInput in_r = tm_input(&r);
  TM_CHECK(el_measure(&in_r, co, &mr, &e) == EL_OK, "el_measure: %s", e.message);
  printf("two parts, some faces reversed: volume ratio %.15g (consistent %.15g)\n",
         mr.volume_ratio,
         me.volume_ratio);
  TM_CHECK(me.closed && mr.closed && me.volume_ratio > 4.0 &&
               fabs(mr.volume_ratio - me.volume_ratio) <= 1e-12 * me.volume_ratio,
           "two parts: volume ratio %.15g, consistently ordered %.15g",
           mr.volume_ratio,
           me.volume_ratio);
  tm_free(&r);
  free(co);
  tm_free(&m);
}

static void test_measure_scale(void)
{
  TmMesh m = tm_icosphere(3, 1.0);
  const int nv = m.num_verts;
  double *co = bt_doubles(3 * (size_t)nv);
  for (int i = 0; i < 3 * nv; i++) {
    co[i] = 1.5 * m.co[i];
  }
  const ElMeasure me = check_scaled(&m, co, 1e-12, "at the origin");
  /* a scale is not a rotation: sum |1.5 e - R e|^2 / sum |e|^2 = 0.25 */
  TM_CHECK(fabs(me.rigidity_error - 0.25) <= 1e-12,
           "rigidity of a 1.5 scale: %.15g",
           me.rigidity_error);
  /* every other triangle's corners reversed: the same volume ratio (one orientation) */
  TmMesh flipped = tm_copy(&m);
  tm_reverse_triangles(&flipped, 2);
  check_scaled(&flipped, co, 1e-12, "every other face reversed");
  tm_free(&flipped);
  /* the same two shapes 1e6 from the origin: the same ratios (the volume is measured about
   * a point inside the mesh; about the origin the determinants cancelled to nothing) */
  TmMesh far = tm_copy(&m);
  for (int i = 0; i < 3 * nv; i++) {
    far.co[i] += 1e6;
    co[i] += 1e6;
  }
  check_scaled(&far, co, 1e-6, "1e6 from the origin");
  tm_free(&far);
  free(co);
  tm_free(&m);
}

/* m with its vertices renumbered at random: vertex v of the copy is vertex old[v] of m. */
static TmMesh shuffled(const TmMesh *m, int *old)
{
  const int nv = m->num_verts;
  TmMesh s = tm_copy(m);
  unsigned state = 12345u;
  for (int v = 0; v < nv; v++) {
    old[v] = v;
  }
  for (int v = nv - 1; v > 0; v--) {
    state = state * 1664525u + 1013904223u;
    const int u = (int)((state >> 8) % (unsigned)(v + 1));
    const int t = old[v];
    old[v] = old[u];
    old[u] = t;
  }
  int *new_of = malloc(sizeof(int) * (size_t)nv);
  TM_CHECK(new_of != NULL, "out of memory");
  for (int v = 0; v < nv; v++) {
    new_of[old[v]] = v;
    memcpy(s.co + 3 * v, m->co + 3 * (size_t)old[v], sizeof(double) * 3);
    s.roles[v] = m->roles[old[v]];
  }
  for (int k = 0; k < 3 * m->num_tris; k++) {
    s.tris[k] = new_of[m->tris[k]];
  }
  free(new_of);
  return s;
}

static void test_vertex_order(void)
{
  TmMesh m = tm_box_bar(120, 10, 10, 6.0, 0.5, 0.5);
  tm_jitter(&m, 0.01, 5u);
  bt_roles_by_x(&m, 0.3, 5.7);
  const int nv = m.num_verts;
  int *old = malloc(sizeof(int) * (size_t)nv);
  TM_CHECK(old != NULL, "out of memory");
  TmMesh s = shuffled(&m, old);
  const double diag = bt_bbox_diag(&m);
  const double center[3] = {5.85, 0.25, 0.25}, axis[3] = {0.0, 1.0, 0.0};
  double *targets = bt_targets_rotated(&m, center, axis, PI / 2, NULL);
  double *targets_s = bt_doubles(3 * (size_t)nv), *out = bt_doubles(3 * (size_t)nv);
  double *out_s = bt_doubles(3 * (size_t)nv);
  for (int v = 0; v < nv; v++) {
    memcpy(targets_s + 3 * v, targets + 3 * (size_t)old[v], sizeof(double) * 3);
  }
  double *warm_targets = bt_targets_rotated(&m, center, axis, PI / 4, NULL);
  double *warm_targets_s = bt_doubles(3 * (size_t)nv);
  for (int v = 0; v < nv; v++) {
    memcpy(warm_targets_s + 3 * v, warm_targets + 3 * (size_t)old[v], sizeof(double) * 3);
  }
  const ElDetail modes[2] = {EL_DETAIL_ARAP, EL_DETAIL_SR_ARAP};
  for (int q = 0; q < 2; q++) {
    for (int c = 0; c < EL_CONSTRAINT_COUNT; c++) {
      ElParams p;
      el_params_default(&p);
      p.detail = modes[q];
      p.constraint = (ElConstraintMode)c;
      /* the linear start for ARAP hard, the identity otherwise */
      p.detail_start = q == 0 && c == 0 ? EL_DETAIL_START_LINEAR : EL_DETAIL_START_IDENTITY;
      p.detail_iterations = 20;
      p.detail_tolerance = 1e-300;
      ElBind *b = bt_bind(&m, &p, "own order"), *bs = bt_bind(&s, &p, "shuffled order");
      /* the solves in double: the single-precision factor's rounding differs with the
       * numbering (test_single_precision checks that precision on its own) */
      el_supernodal_use_double(&b->direct.super);
      el_supernodal_use_double(&bs->direct.super);
      TM_CHECK(bs->detail.arap.order != NULL,
               "the shuffled bar did not get the local step's own order");
      ElDeformInfo info, info_s;
      bt_deform(b, targets, out, &info, "own order");
      bt_deform(bs, targets_s, out_s, &info_s, "shuffled order");
      double d = 0.0;
      for (int v = 0; v < nv; v++) {
        for (int k = 0; k < 3; k++) {
          d = fmax(d, fabs(out_s[3 * v + k] - out[3 * (size_t)old[v] + k]));
        }
      }
      printf(
          "%s %s, %d vertices numbered at random (slots %s for the own order): max "
          "difference %.3e x diag, %d and %d iterations\n",
          q ? "SR-ARAP" : "ARAP",
          c ? "soft" : "hard",
          nv,
          b->detail.arap.order ? "used" : "not used",
          d / diag,
          info.detail_iterations,
          info_s.detail_iterations);
      TM_CHECK(d <= 1e-9 * diag, "the vertex order changed the result by %.3e x diag", d / diag);
      TM_CHECK(bt_max_diff(out, targets, nv) > 1e-3 * diag, "the bar did not deform");
      /* a second deform, warm-started from the first's rotations (kept by slot) */
      bt_deform(b, warm_targets, out, &info, "own order, warm");
      bt_deform(bs, warm_targets_s, out_s, &info_s, "shuffled order, warm");
      d = 0.0;
      for (int v = 0; v < nv; v++) {
        for (int k = 0; k < 3; k++) {
          d = fmax(d, fabs(out_s[3 * v + k] - out[3 * (size_t)old[v] + k]));
        }
      }
      TM_CHECK(d <= 1e-9 * diag,
               "the vertex order changed the warm-started result by %.3e x diag",
               d / diag);
      el_bind_free(b);
      el_bind_free(bs);
    }
  }
  free(targets);
  free(targets_s);
  free(warm_targets);
  free(warm_targets_s);
  free(out);
  free(out_s);
  free(old);
  tm_free(&s);
  tm_free(&m);
}

/* 7. ARAP's solves read the factor in single precision (el_supernodal_use_single), only ARAP's:
 * DEND's, SR-ARAP's (with smoothing) and the linear energy's binds keep double, and the bind
 * info says which. Against the
 * same bind in double, ARAP's result after 20 iterations moves by at most 1e-6 of the
 * diagonal, and the converged result (steps below 1e-13 of the diagonal) by at most 1e-10:
 * the gradient is exact, so the float preconditioner changes the path, not the minimum. Hard
 * and soft. */
static void test_single_precision(void)
{
  TmMesh m = tm_box_bar(120, 10, 10, 6.0, 0.5, 0.5);
  tm_jitter(&m, 0.01, 7u);
  bt_roles_by_x(&m, 0.3, 5.7);
  const int nv = m.num_verts;
  const double diag = bt_bbox_diag(&m);
  const double center[3] = {5.85, 0.25, 0.25}, axis[3] = {0.0, 1.0, 0.0};
  double *targets = bt_targets_rotated(&m, center, axis, PI / 2, NULL);
  double *out = bt_doubles(3 * (size_t)nv), *out_d = bt_doubles(3 * (size_t)nv);
  const ElDetail others[3] = {EL_DETAIL_NONE, EL_DETAIL_DEND, EL_DETAIL_SR_ARAP};
  for (int q = 0; q < 3; q++) {
    ElParams p;
    el_params_default(&p);
    p.detail = others[q];
    ElBind *b = bt_bind(&m, &p, "other mode");
    TM_CHECK(b->direct.super.L != NULL, "the bar's factor should take the supernodal solve");
    TM_CHECK(b->direct.super.single == NULL, "detail %d: the solves should stay in double", q);
    ElBindInfo bi;
    TM_CHECK(el_bind_info(b, &bi) == EL_OK && !bi.single_precision,
             "detail %d: the bind info should say double",
             q);
    el_bind_free(b);
  }
  for (int c = 0; c < EL_CONSTRAINT_COUNT; c++) {
    for (int converged = 0; converged < 2; converged++) {
      ElParams p;
      el_params_default(&p);
      p.detail = EL_DETAIL_ARAP;
      p.constraint = (ElConstraintMode)c;
      p.detail_iterations = converged ? 3000 : 20;
      p.detail_tolerance = converged ? 1e-13 : 1e-300;
      ElBind *b = bt_bind(&m, &p, "single"), *bd = bt_bind(&m, &p, "double");
      TM_CHECK(b->direct.super.single != NULL, "ARAP's solves should read single precision");
      ElBindInfo bi;
      TM_CHECK(el_bind_info(b, &bi) == EL_OK && bi.single_precision,
               "the bind info should say single precision");
      el_supernodal_use_double(&bd->direct.super);
      ElDeformInfo info, info_d;
      bt_deform(b, targets, out, &info, "single");
      bt_deform(bd, targets, out_d, &info_d, "double");
      const double d = bt_max_diff(out, out_d, nv) / diag;
      printf(
          "ARAP %s, %s: single against double precision solves %.3e x diag (%d and %d "
          "iterations)\n",
          c ? "soft" : "hard",
          converged ? "converged" : "20 iterations",
          d,
          info.detail_iterations,
          info_d.detail_iterations);
      TM_CHECK(!converged || (info.detail_iterations < 3000 && info_d.detail_iterations < 3000),
               "did not converge");
      TM_CHECK(d <= (converged ? 1e-10 : 1e-6), "single precision moved the result by %.3e", d);
      el_bind_free(b);
      el_bind_free(bd);
    }
  }
  free(targets);
  free(out);
  free(out_d);
  tm_free(&m);
}

int main(void)
{
  test_vertex_order();
  test_single_precision();
  test_measure_scale();
  test_measure_parts();
  for (int start = 0; start < EL_DETAIL_START_COUNT; start++) {
    g_start = (ElDetailStart)start;
    test_rigid_motion();
    test_rest();
    test_monotone();
  }
  test_beats_linear();
  printf("test_arap: all checks passed\n");
  return 0;
}
