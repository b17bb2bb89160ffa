/*
 * test_errors.c - every failure of el_bind / el_deform returns its status and a message.
 *
 * For each bind error: the returned status is the expected one, err.status equals it,
 * err.message is non-empty, *r_bind is NULL afterwards (it is preset to a non-NULL
 * sentinel), and the same call with err == NULL returns the same status. Cases: NULL
 * mesh / params / r_bind, empty mesh (0 vertices, 0 triangles, negative count), too large
 * counts, NULL coordinates / triangles / roles, index out of range, NaN and infinite rest
 * coordinate, role value 3, weight 1.5, NaN weight, bad parameter, unknown detail mode, no
 * constrained vertex, constrained vertices that are all loose, a component without
 * constraint (two disjoint grids, one constrained: the message names a vertex of the
 * other grid and its size), soft weights all 0, all-degenerate triangles.
 *
 * For each deform error (NULL handle / targets / output, NaN or infinite target of a
 * handle or fixed vertex, double and float API): status and message as above, and the
 * caller's output array is bitwise untouched; the message names the bad vertex. A NaN in a
 * FREE vertex's target is not an error (free targets are not read). A failed deform does
 * not break the handle: the next valid deform succeeds and equals a fresh one.
 */
#include "bindtest.h"

#include <limits.h>
#include <stdio.h>

static int g_sentinel;
#define SENTINEL ((ElBind *)&g_sentinel)

static void expect_bind_error(const ElMeshInput *in,
                              const ElParams *p,
                              ElStatus expect,
                              const char *what,
                              const char *must_contain)
{
  ElBind *b = SENTINEL;
  ElError err;
  memset(&err, 0, sizeof(err));
  const ElStatus st = el_bind(in, p, &b, &err);
  TM_CHECK(st == expect,
           "%s: returned %s, expected %s (%s)",
           what,
           el_status_name(st),
           el_status_name(expect),
           err.message);
  TM_CHECK(err.status == expect, "%s: err.status %s", what, el_status_name(err.status));
  TM_CHECK(err.message[0] != '\0', "%s: empty message", what);
  TM_CHECK(b == NULL, "%s: *r_bind not reset to NULL", what);
  if (must_contain != NULL) {
    TM_CHECK(strstr(err.message, must_contain) != NULL,
             "%s: message \"%s\" lacks \"%s\"",
             what,
             err.message,
             must_contain);
  }
  b = SENTINEL;
  TM_CHECK(el_bind(in, p, &b, NULL) == expect && b == NULL, "%s: with err == NULL", what);
  printf("%-36s %-32s %s\n", what, el_status_name(st), err.message);
}

static TmMesh grid_constrained(void)
{
  TmMesh m = tm_grid(6, 5, 1.0, 1.0, 0, 0.0);
  bt_roles_by_x(&m, 1e-9, 1.0 - 1e-9);
  return m;
}

static void test_bind_errors(void)
{
  ElParams p;
  el_params_default(&p);
  TmMesh m = grid_constrained();
  ElMeshInput in = tm_input(&m);

  expect_bind_error(NULL, &p, EL_ERR_INVALID_ARGUMENT, "NULL mesh", NULL);
  expect_bind_error(&in, NULL, EL_ERR_INVALID_ARGUMENT, "NULL params", NULL);
  {
    ElError err;
    memset(&err, 0, sizeof(err));
    TM_STATUS(el_bind(&in, &p, NULL, &err), EL_ERR_INVALID_ARGUMENT);
    TM_CHECK(err.message[0] != '\0', "NULL r_bind: message");
  }

  ElMeshInput bad = in;
  bad.num_verts = 0;
  expect_bind_error(&bad, &p, EL_ERR_EMPTY_MESH, "no vertices", NULL);
  bad = in;
  bad.num_tris = 0;
  expect_bind_error(&bad, &p, EL_ERR_EMPTY_MESH, "no triangles", NULL);
  bad = in;
  bad.num_verts = -5;
  expect_bind_error(&bad, &p, EL_ERR_EMPTY_MESH, "negative vertex count", NULL);
  bad = in;
  bad.num_tris = INT_MAX / 6 + 1;
  expect_bind_error(&bad, &p, EL_ERR_INVALID_ARGUMENT, "too many triangles", NULL);
  bad = in;
  bad.rest_co = NULL;
  expect_bind_error(&bad, &p, EL_ERR_INVALID_ARGUMENT, "NULL coordinates", NULL);
  bad = in;
  bad.tris = NULL;
  expect_bind_error(&bad, &p, EL_ERR_INVALID_ARGUMENT, "NULL triangles", NULL);
  bad = in;
  bad.roles = NULL;
  expect_bind_error(&bad, &p, EL_ERR_INVALID_ARGUMENT, "NULL roles", NULL);

  {
    TmMesh c = tm_copy(&m);
    c.tris[7] = c.num_verts; /* one past the end */
    ElMeshInput ci = tm_input(&c);
    expect_bind_error(&ci, &p, EL_ERR_INDEX_RANGE, "index out of range", NULL);
    c.tris[7] = -1;
    expect_bind_error(&ci, &p, EL_ERR_INDEX_RANGE, "negative index", NULL);
    tm_free(&c);
  }
  {
    TmMesh c = tm_copy(&m);
    c.co[3 * 7 + 1] = NAN;
    ElMeshInput ci = tm_input(&c);
    expect_bind_error(&ci, &p, EL_ERR_NONFINITE, "NaN rest coordinate", "vertex 7");
    c.co[3 * 7 + 1] = INFINITY;
    expect_bind_error(&ci, &p, EL_ERR_NONFINITE, "infinite rest coordinate", "vertex 7");
    tm_free(&c);
  }
  {
    TmMesh c = tm_copy(&m);
    c.roles[4] = 3;
    ElMeshInput ci = tm_input(&c);
    expect_bind_error(&ci, &p, EL_ERR_INVALID_ARGUMENT, "role value 3", "vertex 4");
    tm_free(&c);
  }
  {
    TmMesh c = tm_copy(&m);
    c.weights = bt_doubles((size_t)c.num_verts);
    for (int v = 0; v < c.num_verts; v++) {
      c.weights[v] = 1.0;
    }
    c.weights[5] = 1.5;
    ElMeshInput ci = tm_input(&c);
    expect_bind_error(&ci, &p, EL_ERR_INVALID_ARGUMENT, "weight 1.5", "vertex 5");
    c.weights[5] = NAN;
    expect_bind_error(&ci, &p, EL_ERR_NONFINITE, "NaN weight", "vertex 5");
    tm_free(&c);
  }
  {
    ElParams q = p;
    q.laplacian = (ElLaplacian)17;
    expect_bind_error(&in, &q, EL_ERR_INVALID_ARGUMENT, "unknown Laplacian", NULL);
    q = p;
    q.tolerance = 0.0;
    expect_bind_error(&in, &q, EL_ERR_INVALID_ARGUMENT, "tolerance 0", NULL);
    q = p;
    q.detail = (ElDetail)EL_DETAIL_COUNT;
    expect_bind_error(&in, &q, EL_ERR_INVALID_ARGUMENT, "unknown detail mode", NULL);
  }
  {
    TmMesh c = tm_copy(&m);
    for (int v = 0; v < c.num_verts; v++) {
      c.roles[v] = EL_ROLE_FREE;
    }
    ElMeshInput ci = tm_input(&c);
    expect_bind_error(&ci, &p, EL_ERR_NO_CONSTRAINT, "no constrained vertex", NULL);
    tm_free(&c);
  }
  {
    TmMesh c = tm_two_tris_loose();
    c.roles[4] = EL_ROLE_HANDLE; /* the loose vertex is the only constrained one */
    ElMeshInput ci = tm_input(&c);
    expect_bind_error(
        &ci, &p, EL_ERR_NO_CONSTRAINT, "only a loose vertex constrained", "belong to no triangle");
    tm_free(&c);
  }
  {
    /* two disjoint grids; only the first has constraints */
    TmMesh a = grid_constrained();
    TmMesh b = tm_grid(4, 3, 1.0, 1.0, 0, 0.0);
    const double up[3] = {0.0, 0.0, 5.0};
    TmMesh c = tm_concat(&a, &b, up); /* b's roles: all FREE */
    ElMeshInput ci = tm_input(&c);
    char expect_vertex[64], expect_size[64];
    snprintf(expect_vertex, sizeof(expect_vertex), "vertex %d", a.num_verts);
    snprintf(expect_size, sizeof(expect_size), "(%d vertices)", b.num_verts);
    expect_bind_error(
        &ci, &p, EL_ERR_UNCONSTRAINED_COMPONENT, "unconstrained component", expect_vertex);
    expect_bind_error(
        &ci, &p, EL_ERR_UNCONSTRAINED_COMPONENT, "unconstrained component", expect_size);
    ElParams q = p;
    q.constraint = EL_CONSTRAINT_SOFT;
    expect_bind_error(
        &ci, &q, EL_ERR_UNCONSTRAINED_COMPONENT, "unconstrained comp. (soft)", expect_vertex);
    /* constrain one vertex of the second grid: binds */
    c.roles[a.num_verts + 1] = EL_ROLE_FIXED;
    ElBind *bd = bt_bind(&c, &p, "two grids, both constrained");
    ElBindInfo info;
    el_bind_info(bd, &info);
    TM_CHECK(info.num_components == 2, "components %d", info.num_components);
    el_bind_free(bd);
    tm_free(&a);
    tm_free(&b);
    tm_free(&c);
  }
  {
    TmMesh c = tm_copy(&m);
    c.weights = calloc((size_t)c.num_verts, sizeof(double)); /* all 0 */
    ElMeshInput ci = tm_input(&c);
    ElParams q = p;
    q.constraint = EL_CONSTRAINT_SOFT;
    expect_bind_error(&ci, &q, EL_ERR_NO_CONSTRAINT, "soft weights all 0", "weight");
    /* hard constraints ignore the weights */
    ElBind *bd = bt_bind(&c, &p, "hard with zero weights");
    el_bind_free(bd);
    tm_free(&c);
  }
  {
    TmMesh c = tm_copy(&m);
    for (int v = 0; v < c.num_verts; v++) {
      c.co[3 * v] = 0.0; /* every point on a line: every triangle has zero area */
      c.co[3 * v + 2] = 0.0;
    }
    ElMeshInput ci = tm_input(&c);
    expect_bind_error(&ci, &p, EL_ERR_DEGENERATE, "all triangles degenerate", NULL);
    tm_free(&c);
  }
  tm_free(&m);
}

static void test_deform_errors(void)
{
  TmMesh m = grid_constrained();
  const int nv = m.num_verts;
  const size_t n3 = 3 * (size_t)nv;
  ElParams p;
  el_params_default(&p);
  for (int mode = 0; mode < 3; mode++) {
    if (mode == 1) {
      p.solver = EL_SOLVER_ITERATIVE;
    }
    if (mode == 2) {
      p.solver = EL_SOLVER_DIRECT;
      p.detail = EL_DETAIL_DEND;
    }
    ElBind *b = bt_bind(&m, &p, "deform errors");
    double *targets = bt_doubles(n3), *out = bt_doubles(n3), *keep = bt_doubles(n3);
    float *tf = bt_alloc(sizeof(float) * n3), *of = bt_alloc(sizeof(float) * n3),
          *keepf = bt_alloc(sizeof(float) * n3);
    for (size_t i = 0; i < n3; i++) {
      out[i] = keep[i] = -123.25 - (double)i;
      of[i] = keepf[i] = (float)keep[i];
    }
    const double center[3] = {0.5, 0.5, 0.0}, axis[3] = {0.0, 1.0, 0.0};
    bt_targets_rotate(&m, center, axis, 0.3, NULL, targets);
    ElError err;

    /* NULL arguments */
    memset(&err, 0, sizeof(err));
    TM_STATUS(el_deform(NULL, targets, out, NULL, &err), EL_ERR_INVALID_ARGUMENT);
    TM_CHECK(err.message[0] != '\0' && err.status == EL_ERR_INVALID_ARGUMENT, "NULL bind");
    memset(&err, 0, sizeof(err));
    TM_STATUS(el_deform(b, NULL, out, NULL, &err), EL_ERR_INVALID_ARGUMENT);
    TM_CHECK(err.message[0] != '\0', "NULL targets");
    memset(&err, 0, sizeof(err));
    TM_STATUS(el_deform(b, targets, NULL, NULL, &err), EL_ERR_INVALID_ARGUMENT);
    TM_CHECK(err.message[0] != '\0', "NULL output");
    TM_STATUS(el_deform_float(NULL, tf, of, NULL, &err), EL_ERR_INVALID_ARGUMENT);
    TM_STATUS(el_deform_float(b, NULL, of, NULL, &err), EL_ERR_INVALID_ARGUMENT);
    TM_STATUS(el_deform_float(b, tf, NULL, NULL, NULL), EL_ERR_INVALID_ARGUMENT);
    TM_STATUS(el_bind_info(NULL, NULL), EL_ERR_INVALID_ARGUMENT);
    el_bind_reset_warm_start(NULL); /* no-op */
    el_bind_free(NULL);             /* no-op */

    /* non-finite targets of a handle (last vertex) and a fixed vertex (vertex 0) */
    const int bad_vertex[2] = {nv - 1, 0};
    const double bad_value[2] = {NAN, -INFINITY};
    for (int c = 0; c < 2; c++) {
      const int v = bad_vertex[c];
      TM_CHECK(m.roles[v] != EL_ROLE_FREE, "vertex %d should be constrained", v);
      const double save = targets[3 * v + 2];
      targets[3 * v + 2] = bad_value[c];
      memset(&err, 0, sizeof(err));
      ElDeformInfo info;
      TM_STATUS(el_deform(b, targets, out, &info, &err), EL_ERR_NONFINITE);
      char name[32];
      snprintf(name, sizeof(name), "vertex %d", v);
      TM_CHECK(err.status == EL_ERR_NONFINITE && strstr(err.message, name) != NULL,
               "NaN target: message \"%s\" does not name %s",
               err.message,
               name);
      TM_CHECK(memcmp(out, keep, sizeof(double) * n3) == 0,
               "output touched by a failed "
               "deform");
      for (size_t i = 0; i < n3; i++) {
        tf[i] = (float)targets[i];
      }
      memset(&err, 0, sizeof(err));
      TM_STATUS(el_deform_float(b, tf, of, NULL, &err), EL_ERR_NONFINITE);
      TM_CHECK(strstr(err.message, name) != NULL, "float NaN target message");
      TM_CHECK(memcmp(of, keepf, sizeof(float) * n3) == 0, "float output touched");
      /* aliased: the targets array is the output array and must stay as it was */
      double *alias = bt_doubles(n3);
      memcpy(alias, targets, sizeof(double) * n3);
      TM_STATUS(el_deform(b, alias, alias, NULL, NULL), EL_ERR_NONFINITE);
      TM_CHECK(memcmp(alias, targets, sizeof(double) * n3) == 0, "aliased array touched");
      free(alias);
      printf("deform mode %d: %-32s %s\n", mode, el_status_name(EL_ERR_NONFINITE), err.message);
      targets[3 * v + 2] = save;
    }

    /* NaN in free targets is fine; the handle still works after the failures, and gives
     * what a fresh handle gives */
    for (int v = 0; v < nv; v++) {
      if (m.roles[v] == EL_ROLE_FREE) {
        targets[3 * v] = NAN;
      }
    }
    bt_deform(b, targets, out, NULL, "after errors");
    ElBind *fresh = bt_bind(&m, &p, "fresh");
    double *ref = bt_doubles(n3);
    bt_deform(fresh, targets, ref, NULL, "fresh");
    TM_CHECK(memcmp(out, ref, sizeof(double) * n3) == 0,
             "mode %d: a handle that saw errors deforms differently (%.3g)",
             mode,
             bt_max_diff(out, ref, nv));
    el_bind_free(fresh);
    free(ref);
    el_bind_free(b);
    free(targets);
    free(out);
    free(keep);
    free(tf);
    free(of);
    free(keepf);
  }
  tm_free(&m);
}

/* A double result beyond FLT_MAX: el_deform returns it, el_deform_float refuses it with
 * EL_ERR_NONFINITE (naming the vertex) and leaves its output untouched. The loose free
 * vertex 4 sits at x = 1e39 (a double, not a float) and passes through. */
static void test_float_overflow(void)
{
  TmMesh m = tm_two_tris_loose();
  m.co[3 * 4] = 1e39;
  m.roles[0] = EL_ROLE_FIXED;
  m.roles[2] = EL_ROLE_HANDLE;
  ElParams p;
  el_params_default(&p);
  ElBind *b = bt_bind(&m, &p, "float overflow");
  double targets[15], out[15];
  memcpy(targets, m.co, sizeof(targets));
  targets[3 * 2 + 2] = 0.5; /* handle up */
  bt_deform(b, targets, out, NULL, "float overflow: double");
  TM_CHECK(out[3 * 4] == 1e39, "the loose vertex passes through (%g)", out[3 * 4]);
  float tf[15], of[15], keep[15];
  for (int i = 0; i < 15; i++) {
    tf[i] = i == 3 * 4 ? 0.0f : (float)targets[i]; /* vertex 4 is free: not read */
    of[i] = keep[i] = -7.0f - (float)i;
  }
  ElError err;
  TM_STATUS(el_deform_float(b, tf, of, NULL, &err), EL_ERR_NONFINITE);
  TM_CHECK(strstr(err.message, "vertex 4") != NULL && strstr(err.message, "float") != NULL,
           "message: %s",
           err.message);
  TM_CHECK(memcmp(of, keep, sizeof(of)) == 0, "el_deform_float wrote its output on an error");
  /* a result within float range still converts */
  m.co[3 * 4] = 1e38;
  el_bind_free(b);
  b = bt_bind(&m, &p, "float in range");
  TM_STATUS(el_deform_float(b, tf, of, NULL, &err), EL_OK);
  TM_CHECK(of[3 * 4] == 1e38f && of[3 * 2 + 2] == 0.5f, "in-range float result");
  el_bind_free(b);
  tm_free(&m);
}

int main(void)
{
  test_bind_errors();
  test_deform_errors();
  test_float_overflow();
  printf("test_errors: all checks passed\n");
  return 0;
}
