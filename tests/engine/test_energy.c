/*
 * test_energy.c - energy operators (energy.c) through el_energy_operator.
 *
 * Asserts, for every Laplacian type:
 *   - A * 1 = 0 for every energy on a bumped grid, a jittered sphere and a mesh with a
 *     loose vertex (|A 1|_inf <= 1e-11 * max |A_ii|);
 *   - MEMBRANE equals -L, BENDING applied to random x equals L (L x), COMBINED equals
 *     -k_s L x + k_b L (L x) (k_s = 0.3, k_b = 2);
 *   - symmetric Laplacians (constant, cotan) give symmetric A for membrane, bending and
 *     combined; umbrella does not (irregular mesh);
 *   - TOTAL_CURVATURE on a flat (irregular) plane equals BENDING entry for entry (G = 0);
 *     on a bumped plane it differs and equals L L x - 2 s G (L x), s_i = L_ii / Lvor_ii,
 *     G from el_curvature; with cotan it is not symmetric there;
 *   - on a box bar (grid triangles with exact right angles, whose cotangent weight is 0)
 *     the internal operator stores no exact zero for any energy and cotan Laplacian (the
 *     stored pattern is what CHOLMOD orders and fills), while BENDING still equals L (L x);
 *   - parameter errors (bad energy, negative stretch, unknown detail mode) and degenerate
 *     meshes return
 *     their status with a message and leave *r_A NULL.
 */
#include "optest.h"

#include <string.h>

static ElSparse *energy(const TmMesh *m, ElLaplacian lap, ElEnergy en, double ks, double kb)
{
  ElParams p;
  el_params_default(&p);
  p.laplacian = lap;
  p.energy = en;
  p.stretch = ks;
  p.bend = kb;
  ElMeshInput in = tm_input(m);
  ElSparse *A = NULL;
  ElError err;
  const ElStatus st = el_energy_operator(&in, &p, &A, &err);
  TM_CHECK(
      st == EL_OK && A != NULL, "el_energy_operator(lap %d, energy %d): %s", lap, en, err.message);
  return A;
}

static ElSparse *laplacian(const TmMesh *m, ElLaplacian lap)
{
  ElMeshInput in = tm_input(m);
  ElSparse *L = NULL;
  ElError err;
  TM_CHECK(el_laplacian(&in, lap, &L, &err) == EL_OK, "el_laplacian: %s", err.message);
  return L;
}

static double vmax_abs(const double *x, int n)
{
  double m = 0.0;
  for (int i = 0; i < n; i++) {
    m = fmax(m, fabs(x[i]));
  }
  return m;
}

/* Scale of A: max |A_ii| (a lower bound of the largest row sum of |A|). */
static double row_scale(const ElSparse *A, int n)
{
  double m = 0.0;
  for (int i = 0; i < n; i++) {
    m = fmax(m, fabs(el_sparse_get(A, i, i)));
  }
  return m;
}

static void fill_random(double *x, int n, unsigned start)
{
  unsigned s = start;
  for (int i = 0; i < n; i++) {
    s = s * 1664525u + 1013904223u;
    x[i] = (double)(s >> 8) / (double)(1u << 24) - 0.5;
  }
}

static void test_constants_and_formulas(void)
{
  TmMesh meshes[3];
  meshes[0] = tm_grid(8, 7, 2.0, 1.5, 2, 0.3);
  meshes[1] = tm_icosphere(2, 1.3);
  tm_jitter(&meshes[1], 0.02, 8);
  meshes[2] = tm_two_tris_loose();
  for (int mi = 0; mi < 3; mi++) {
    const TmMesh *m = &meshes[mi];
    const int n = m->num_verts;
    double *ones = malloc(n * sizeof(double)), *x = malloc(n * sizeof(double));
    double *y = malloc(n * sizeof(double)), *lx = malloc(n * sizeof(double));
    double *llx = malloc(n * sizeof(double));
    for (int i = 0; i < n; i++) {
      ones[i] = 1.0;
    }
    fill_random(x, n, 17u + (unsigned)mi);
    for (int lap = 0; lap < EL_LAPLACIAN_COUNT; lap++) {
      ElSparse *L = laplacian(m, (ElLaplacian)lap);
      el_sparse_mul_vec(L, x, lx);
      el_sparse_mul_vec(L, lx, llx);
      const double lscale = vmax_abs(llx, n) + vmax_abs(lx, n);
      for (int en = 0; en < EL_ENERGY_COUNT; en++) {
        ElSparse *A = energy(m, (ElLaplacian)lap, (ElEnergy)en, 0.3, 2.0);
        el_sparse_mul_vec(A, ones, y);
        TM_CHECK(vmax_abs(y, n) <= 1e-11 * row_scale(A, n),
                 "mesh %d lap %d energy %d: |A 1| = %g (scale %g)",
                 mi,
                 lap,
                 en,
                 vmax_abs(y, n),
                 row_scale(A, n));
        el_sparse_mul_vec(A, x, y);
        for (int i = 0; i < n; i++) {
          double expect;
          if (en == EL_ENERGY_MEMBRANE) {
            expect = -lx[i];
          }
          else if (en == EL_ENERGY_BENDING) {
            expect = llx[i];
          }
          else if (en == EL_ENERGY_COMBINED) {
            expect = -0.3 * lx[i] + 2.0 * llx[i];
          }
          else {
            continue; /* tested below */
          }
          TM_NEAR(y[i], expect, 1e-12 * lscale);
        }
        if (en == EL_ENERGY_MEMBRANE) {
          for (int t = 0; t < m->num_tris; t++) {
            for (int k = 0; k < 3; k++) {
              const int i = m->tris[3 * t + k], j = m->tris[3 * t + (k + 1) % 3];
              TM_CHECK(el_sparse_get(A, i, j) == -el_sparse_get(L, i, j) &&
                           el_sparse_get(A, i, i) == -el_sparse_get(L, i, i),
                       "membrane != -L at (%d,%d)",
                       i,
                       j);
            }
          }
        }
        el_sparse_free(A);
      }
      el_sparse_free(L);
    }
    free(ones);
    free(x);
    free(y);
    free(lx);
    free(llx);
    tm_free(&meshes[mi]);
  }
}

/* max |A_ij - A_ji| / max |A_ij| by a dense scan (the meshes are small). */
static double asymmetry(const ElSparse *A, int n)
{
  double d = 0.0, a = 0.0;
  for (int i = 0; i < n; i++) {
    for (int j = 0; j < n; j++) {
      const double v = el_sparse_get(A, i, j);
      d = fmax(d, fabs(v - el_sparse_get(A, j, i)));
      a = fmax(a, fabs(v));
    }
  }
  return d / a;
}

static void test_symmetry(void)
{
  TmMesh m = tm_grid(7, 6, 1.0, 1.0, 1, 0.3);
  tm_jitter(&m, 0.02, 3);
  const int n = m.num_verts;
  for (int lap = 0; lap < EL_LAPLACIAN_COUNT; lap++) {
    for (int en = 0; en <= EL_ENERGY_COMBINED; en++) {
      ElSparse *A = energy(&m, (ElLaplacian)lap, (ElEnergy)en, 1.0, 1.0);
      const double a = asymmetry(A, n);
      if (lap == EL_LAPLACIAN_CONSTANT || lap == EL_LAPLACIAN_COTAN) {
        TM_CHECK(a <= 1e-14, "lap %d energy %d: asymmetry %g", lap, en, a);
      }
      else if (lap == EL_LAPLACIAN_UMBRELLA) {
        TM_CHECK(a > 1e-3, "umbrella energy %d should not be symmetric (%g)", en, a);
      }
      el_sparse_free(A);
    }
  }
  tm_free(&m);
}

static void test_total_curvature(void)
{
  /* flat, irregular: TOTAL_CURVATURE == BENDING exactly */
  TmMesh f = tm_grid(9, 8, 2.0, 1.5, 0, 0.0);
  tm_jitter(&f, 0.02, 6);
  for (int v = 0; v < f.num_verts; v++) {
    f.co[3 * v + 2] = 0.0;
  }
  for (int lap = 0; lap < EL_LAPLACIAN_COUNT; lap++) {
    ElSparse *B = energy(&f, (ElLaplacian)lap, EL_ENERGY_BENDING, 1, 1);
    ElSparse *T = energy(&f, (ElLaplacian)lap, EL_ENERGY_TOTAL_CURVATURE, 1, 1);
    for (int i = 0; i < f.num_verts; i++) {
      for (int j = 0; j < f.num_verts; j++) {
        TM_CHECK(el_sparse_get(B, i, j) == el_sparse_get(T, i, j),
                 "flat, lap %d: bending %.17g != total curvature %.17g at (%d,%d)",
                 lap,
                 el_sparse_get(B, i, j),
                 el_sparse_get(T, i, j),
                 i,
                 j);
      }
    }
    el_sparse_free(B);
    el_sparse_free(T);
  }
  tm_free(&f);

  /* bumped: differs, and matches L L x - 2 s G L x */
  TmMesh b = tm_grid(11, 11, 2.0, 2.0, 1, 0.4);
  const int n = b.num_verts;
  double *G = malloc(n * sizeof(double)), *x = malloc(n * sizeof(double));
  double *lx = malloc(n * sizeof(double)), *llx = malloc(n * sizeof(double));
  double *y = malloc(n * sizeof(double)), *yb = malloc(n * sizeof(double));
  ElMeshInput in = tm_input(&b);
  TM_STATUS(el_curvature(&in, NULL, NULL, G, NULL, NULL), EL_OK);
  fill_random(x, n, 99);
  ElSparse *Lvor = laplacian(&b, EL_LAPLACIAN_COTAN_VORONOI);
  for (int lap = 0; lap < EL_LAPLACIAN_COUNT; lap++) {
    ElSparse *L = laplacian(&b, (ElLaplacian)lap);
    ElSparse *B = energy(&b, (ElLaplacian)lap, EL_ENERGY_BENDING, 1, 1);
    ElSparse *T = energy(&b, (ElLaplacian)lap, EL_ENERGY_TOTAL_CURVATURE, 1, 1);
    el_sparse_mul_vec(L, x, lx);
    el_sparse_mul_vec(L, lx, llx);
    el_sparse_mul_vec(T, x, y);
    el_sparse_mul_vec(B, x, yb);
    double diff = 0.0;
    const double scale = vmax_abs(llx, n);
    for (int i = 0; i < n; i++) {
      const double li = el_sparse_get(L, i, i), vi = el_sparse_get(Lvor, i, i);
      const double s = (li != 0.0 && vi != 0.0) ? li / vi : 1.0;
      const double expect = llx[i] - 2.0 * s * G[i] * lx[i];
      TM_NEAR(y[i], expect, 1e-12 * (scale + fabs(2.0 * s * G[i] * lx[i])));
      diff = fmax(diff, fabs(y[i] - yb[i]));
    }
    TM_CHECK(
        diff > 1e-6 * scale, "bumped, lap %d: total curvature equals bending (%g)", lap, diff);
    if (lap == EL_LAPLACIAN_COTAN) {
      TM_CHECK(asymmetry(T, n) > 1e-6, "cotan total curvature should be unsymmetric");
    }
    el_sparse_free(L);
    el_sparse_free(B);
    el_sparse_free(T);
  }
  el_sparse_free(Lvor);
  free(G);
  free(x);
  free(lx);
  free(llx);
  free(y);
  free(yb);
  tm_free(&b);
}

static void test_errors(void)
{
  TmMesh m = tm_two_tris_loose();
  ElMeshInput in = tm_input(&m);
  ElParams p;
  ElSparse *sentinel = (ElSparse *)&p, *A = sentinel;
  ElError err;

  el_params_default(&p);
  p.energy = (ElEnergy)7;
  err.message[0] = '\0';
  TM_STATUS(el_energy_operator(&in, &p, &A, &err), EL_ERR_INVALID_ARGUMENT);
  TM_CHECK(A == NULL && err.message[0] != '\0' && err.status == EL_ERR_INVALID_ARGUMENT,
           "bad energy");

  el_params_default(&p);
  p.stretch = -1.0;
  A = sentinel;
  TM_STATUS(el_energy_operator(&in, &p, &A, &err), EL_ERR_INVALID_ARGUMENT);
  TM_CHECK(
      A == NULL && strstr(err.message, "stretch") != NULL, "negative stretch: %s", err.message);

  el_params_default(&p);
  p.energy = EL_ENERGY_COMBINED;
  p.stretch = 0.0;
  p.bend = 0.0;
  TM_STATUS(el_energy_operator(&in, &p, &A, &err), EL_ERR_INVALID_ARGUMENT);

  el_params_default(&p);
  p.detail = (ElDetail)7;
  A = sentinel;
  TM_STATUS(el_energy_operator(&in, &p, &A, &err), EL_ERR_INVALID_ARGUMENT);
  TM_CHECK(A == NULL && err.message[0] != '\0', "unknown detail mode");

  el_params_default(&p);
  TM_STATUS(el_energy_operator(&in, NULL, &A, &err), EL_ERR_INVALID_ARGUMENT);
  TM_STATUS(el_energy_operator(&in, &p, NULL, &err), EL_ERR_INVALID_ARGUMENT);
  TM_STATUS(el_energy_operator(&in, &p, NULL, NULL), EL_ERR_INVALID_ARGUMENT);

  /* every triangle collinear: no area */
  for (int v = 0; v < m.num_verts; v++) {
    m.co[3 * v + 1] = 0.0;
  }
  for (int en = 0; en < EL_ENERGY_COUNT; en++) {
    p.energy = (ElEnergy)en;
    A = sentinel;
    err.message[0] = '\0';
    TM_STATUS(el_energy_operator(&in, &p, &A, &err), EL_ERR_DEGENERATE);
    TM_CHECK(A == NULL && err.message[0] != '\0', "degenerate energy %d", en);
    TM_STATUS(el_energy_operator(&in, &p, &A, NULL), EL_ERR_DEGENERATE);
  }
  tm_free(&m);
}

/* Internal entry: r_L returns the Laplacian used; CHOLMOD leaves nothing allocated. */
static void test_internal(void)
{
  TmMesh m = tm_grid(6, 6, 1.0, 1.0, 1, 0.3);
  ToOperators o;
  to_setup(&o, &m);
  ElError err;
  ElParams p;
  el_params_default(&p);
  for (int lap = 0; lap < EL_LAPLACIAN_COUNT; lap++) {
    for (int en = 0; en < EL_ENERGY_COUNT; en++) {
      p.laplacian = (ElLaplacian)lap;
      p.energy = (ElEnergy)en;
      cholmod_sparse *L = NULL;
      cholmod_sparse *A = el_build_energy(&o.topo, m.co, &p, NULL, &L, &o.cc, &err);
      TM_CHECK(A != NULL && L != NULL, "el_build_energy: %s", err.message);
      TM_CHECK(A->stype == 0 && A->sorted && A->packed && A->xtype == CHOLMOD_REAL, "layout");
      const int sym = el_sparse_is_symmetric(A, &o.cc);
      if (en != EL_ENERGY_TOTAL_CURVATURE &&
          (lap == EL_LAPLACIAN_CONSTANT || lap == EL_LAPLACIAN_COTAN)) {
        TM_CHECK(sym, "lap %d energy %d should be symmetric", lap, en);
      }
      if (lap == EL_LAPLACIAN_UMBRELLA) {
        TM_CHECK(!sym, "umbrella energy %d should not be symmetric", en);
      }
      cholmod_l_free_sparse(&A, &o.cc);
      cholmod_l_free_sparse(&L, &o.cc);
    }
  }
  to_teardown(&o);
  tm_free(&m);
}

/* No stored exact zeros: right-angle cotangents are dropped from L and from A. */
static void test_no_stored_zeros(void)
{
  TmMesh m = tm_box_bar(3, 3, 8, 1.0, 1.0, 2.0);
  ToOperators o;
  to_setup(&o, &m);
  ElError err;
  ElParams p;
  el_params_default(&p);
  const int nv = m.num_verts;
  for (int en = 0; en < EL_ENERGY_COUNT; en++) {
    p.energy = (ElEnergy)en;
    cholmod_sparse *L = NULL;
    cholmod_sparse *A = el_build_energy(&o.topo, m.co, &p, NULL, &L, &o.cc, &err);
    TM_CHECK(A != NULL && L != NULL, "el_build_energy: %s", err.message);
    const SuiteSparse_long *Ap = A->p, *Lp = L->p;
    const double *Ax = A->x, *Lx = L->x;
    long zeros = 0;
    for (SuiteSparse_long k = 0; k < Ap[nv]; k++) {
      zeros += Ax[k] == 0.0;
    }
    for (SuiteSparse_long k = 0; k < Lp[nv]; k++) {
      zeros += Lx[k] == 0.0;
    }
    TM_CHECK(zeros == 0, "energy %d: %ld stored exact zeros in A or L", en, zeros);
    cholmod_l_free_sparse(&A, &o.cc);
    cholmod_l_free_sparse(&L, &o.cc);
  }
  to_teardown(&o);
  /* The values are unchanged: bending A x = L (L x) through the public API. */
  ElSparse *A = energy(&m, EL_LAPLACIAN_COTAN, EL_ENERGY_BENDING, 1.0, 1.0);
  ElSparse *Lp = laplacian(&m, EL_LAPLACIAN_COTAN);
  double *x = malloc(sizeof(double) * 4 * (size_t)nv);
  double *y = x + nv, *t = x + 2 * nv, *z = x + 3 * nv;
  fill_random(x, nv, 7u);
  el_sparse_mul_vec(A, x, y);
  el_sparse_mul_vec(Lp, x, t);
  el_sparse_mul_vec(Lp, t, z);
  double d = 0.0;
  for (int i = 0; i < nv; i++) {
    d = fmax(d, fabs(y[i] - z[i]));
  }
  TM_CHECK(d <= 1e-12 * (1.0 + vmax_abs(z, nv)), "bending != L L on the bar: %g", d);
  free(x);
  el_sparse_free(A);
  el_sparse_free(Lp);
  tm_free(&m);
}

int main(void)
{
  test_no_stored_zeros();
  test_constants_and_formulas();
  test_symmetry();
  test_total_curvature();
  test_errors();
  test_internal();
  printf("test_energy: ok\n");
  return 0;
}
