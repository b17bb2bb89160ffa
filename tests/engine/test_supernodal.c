/*
 * test_supernodal.c - supernodal.c, the per-deform three-coordinate solve with CHOLMOD's
 * supernodal LL^T factor.
 *
 * On the 5-point and the 13-point (bi-Laplacian) stencils of a k x k grid plus a shift
 * (SPD, large enough that CHOLMOD's analysis picks a supernodal factor, with supernodes of
 * one column up to the top separator's), el_direct_factor sets the solve up (the path is
 * taken), and for pseudo-random right-hand sides:
 *  1. el_direct_solve (now supernodal.c) agrees with cholmod_l_solve2 on the same factor to
 *     1e-12 of the solution's largest entry;
 *  2. its residual |A x - b| is at most 1e-13 |A| |x| (infinity norms);
 *  3. b = A x0 for a known x0 gives x0 back to 1e-10 relative;
 *  4. the right-hand side and the solution may be the same array (same bits);
 *  4b. the elimination tree splits into two ranges below its top (two unconnected grids:
 *     a forest, split with an empty top), and the solve on two threads gives the same bits
 *     as on one;
 *  4c. with the values in single precision (el_supernodal_use_single): the same bits as the
 *     double solve with a copy of the factor rounded to float (L~), a relative residual of at
 *     most 1e-5 against A (the exact solve of L~ L~^T: a few float roundings whatever the
 *     condition) and above 1e-12 (the float values are read), the same bits in place and on
 *     two threads, and back in double the double solve's bits; a factor scaled beyond
 *     float's range, or to a subnormal diagonal, is refused (the solves stay in double);
 *  5. a simplicial factor (CHOLMOD told so before the factorization) does not take the
 *     path and is solved by CHOLMOD, with the same checks;
 *  6. no split where it would not pay or cannot be: a lopsided forest (a 12 x 12 grid beside
 *     a 90 x 90 one), one unknown, a dense matrix (one supernode); the solve still exact.
 * Every split found is checked against its invariant: no row of a supernode of one range
 * lies in the other range. The test sets OpenMP to two threads, so the two-thread solve is
 * one on any machine.
 */
#include "solver.h"
#include "testmesh.h"

#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* The k x k grid's Laplacian (5-point, Dirichlet outside) or its square (13-point), plus
 * shift * I, as a full symmetric CSC matrix; with blocks = 2 two such grids, unconnected
 * (the elimination tree is a forest). */
static cholmod_sparse *grid_matrix(
    int k, int squared, int blocks, double shift, cholmod_common *cc)
{
  const int n = k * k * blocks;
  cholmod_triplet *T = cholmod_l_allocate_triplet(
      (size_t)n, (size_t)n, (size_t)n * 5, 0, CHOLMOD_REAL, cc);
  TM_CHECK(T != NULL, "allocate triplet");
  SuiteSparse_long *Ti = T->i, *Tj = T->j;
  double *Tx = T->x;
  size_t nz = 0;
  for (int y = 0; y < k * blocks; y++) {
    for (int x = 0; x < k; x++) {
      const int v = y * k + x, block_y0 = y / k * k, block_y1 = block_y0 + k;
      Ti[nz] = v, Tj[nz] = v, Tx[nz] = 4.0, nz++;
      const int nb[4][2] = {{x - 1, y}, {x + 1, y}, {x, y - 1}, {x, y + 1}};
      for (int q = 0; q < 4; q++) {
        if (nb[q][0] >= 0 && nb[q][0] < k && nb[q][1] >= block_y0 && nb[q][1] < block_y1) {
          Ti[nz] = v, Tj[nz] = nb[q][1] * k + nb[q][0], Tx[nz] = -1.0, nz++;
        }
      }
    }
  }
  T->nnz = nz;
  cholmod_sparse *L = cholmod_l_triplet_to_sparse(T, nz, cc);
  cholmod_l_free_triplet(&T, cc);
  TM_CHECK(L != NULL, "triplet to sparse");
  cholmod_sparse *A = L;
  if (squared) {
    A = cholmod_l_ssmult(L, L, 0, 1, 1, cc);
    cholmod_l_free_sparse(&L, cc);
    TM_CHECK(A != NULL, "L^2");
  }
  cholmod_sparse *I = cholmod_l_speye((size_t)n, (size_t)n, CHOLMOD_REAL, cc);
  double one[2] = {1.0, 0.0}, s[2] = {shift, 0.0};
  cholmod_sparse *S = cholmod_l_add(A, I, one, s, 1, 1, cc);
  cholmod_l_free_sparse(&A, cc);
  cholmod_l_free_sparse(&I, cc);
  TM_CHECK(S != NULL, "A + shift I");
  return S;
}

/* A dense SPD n x n matrix (one supernode): I * n + 1 / (1 + |i - j|). */
static cholmod_sparse *dense_matrix(int n, cholmod_common *cc)
{
  cholmod_dense *D = cholmod_l_zeros((size_t)n, (size_t)n, CHOLMOD_REAL, cc);
  TM_CHECK(D != NULL, "allocate dense");
  double *x = D->x;
  for (int j = 0; j < n; j++) {
    for (int i = 0; i < n; i++) {
      x[(size_t)j * (size_t)n + (size_t)i] = (i == j ? n : 0.0) + 1.0 / (1.0 + abs(i - j));
    }
  }
  cholmod_sparse *A = cholmod_l_dense_to_sparse(D, 1, cc);
  cholmod_l_free_dense(&D, cc);
  TM_CHECK(A != NULL, "dense to sparse");
  return A;
}

/* Block diagonal [A 0; 0 B]. */
static cholmod_sparse *block_diagonal(cholmod_sparse *A, cholmod_sparse *B, cholmod_common *cc)
{
  const size_t na = A->nrow, nb = B->nrow;
  const SuiteSparse_long *Ap = A->p, *Ai = A->i, *Bp = B->p, *Bi = B->i;
  const double *Ax = A->x, *Bx = B->x;
  cholmod_sparse *C = cholmod_l_allocate_sparse(
      na + nb, na + nb, (size_t)(Ap[na] + Bp[nb]), 1, 1, 0, CHOLMOD_REAL, cc);
  TM_CHECK(C != NULL, "allocate block diagonal");
  SuiteSparse_long *Cp = C->p, *Ci = C->i;
  double *Cx = C->x;
  SuiteSparse_long nz = 0;
  for (size_t j = 0; j < na + nb; j++) {
    Cp[j] = nz;
    const int in_a = j < na;
    const SuiteSparse_long *p = in_a ? Ap : Bp, *ii = in_a ? Ai : Bi;
    const double *xx = in_a ? Ax : Bx;
    const size_t jj = in_a ? j : j - na;
    for (SuiteSparse_long q = p[jj]; q < p[jj + 1]; q++) {
      Ci[nz] = ii[q] + (in_a ? 0 : (SuiteSparse_long)na);
      Cx[nz++] = xx[q];
    }
  }
  Cp[na + nb] = nz;
  return C;
}

/* The split's invariant: every row of a supernode in one range is in that range or the
 * top. */
static void check_split_invariant(const ElSupernodal *sn, const cholmod_factor *L)
{
  const SuiteSparse_long *Super = L->super, *Pi = L->pi, *Ls = L->s;
  for (size_t k = 0; k < sn->b_end; k++) {
    const SuiteSparse_long lo = k < sn->a_end ? 0 : Super[sn->a_end];
    const SuiteSparse_long hi = k < sn->a_end ? Super[sn->a_end] : (SuiteSparse_long)sn->top_col;
    for (SuiteSparse_long q = Pi[k]; q < Pi[k + 1]; q++) {
      TM_CHECK((Ls[q] >= lo && Ls[q] < hi) || Ls[q] >= (SuiteSparse_long)sn->top_col,
               "supernode %zu (range %s) has row %ld outside its range and the top",
               k,
               k < sn->a_end ? "A" : "B",
               (long)Ls[q]);
    }
  }
}

static double max_abs(const double *x, size_t n)
{
  double m = 0.0;
  for (size_t i = 0; i < n; i++) {
    m = fmax(m, fabs(x[i]));
  }
  return m;
}

/* |A x - b|_inf / (|A|_inf |x|_inf), over the three columns. */
static double relative_residual(const cholmod_sparse *A, const double *x, const double *b)
{
  const size_t n = A->nrow;
  const SuiteSparse_long *Ap = A->p, *Ai = A->i;
  const double *Ax = A->x;
  double anorm = 0.0;
  double *rowsum = calloc(n, sizeof(double));
  for (size_t j = 0; j < n; j++) {
    for (SuiteSparse_long p = Ap[j]; p < Ap[j + 1]; p++) {
      rowsum[Ai[p]] += fabs(Ax[p]);
    }
  }
  anorm = max_abs(rowsum, n);
  free(rowsum);
  double worst = 0.0;
  double *r = malloc(sizeof(double) * n);
  for (int c = 0; c < 3; c++) {
    const double *xc = x + (size_t)c * n, *bc = b + (size_t)c * n;
    el_csc_mul(A, xc, r);
    double rmax = 0.0;
    for (size_t i = 0; i < n; i++) {
      rmax = fmax(rmax, fabs(r[i] - bc[i]));
    }
    worst = fmax(worst, rmax / (anorm * max_abs(xc, n)));
  }
  free(r);
  return worst;
}

static unsigned long long g_lcg = 88172645463325252ULL;
static double next_random(void)
{
  g_lcg = g_lcg * 6364136223846793005ULL + 1442695040888963407ULL;
  return (double)(g_lcg >> 11) / 9007199254740992.0 - 0.5;
}

/* How each case's matrix is made, with the Common the factor uses. */
typedef struct Case {
  const char *name;
  int grid, squared, blocks; /* grid_matrix(grid, squared, blocks), or */
  int lopsided;              /* a 12 x 12 grid beside a grid x grid one, or */
  int dense;                 /* a dense dense x dense matrix (grid 0) */
  int expect_super, expect_split, expect_wide;
} Case;

static cholmod_sparse *case_matrix(const Case *c, cholmod_common *cc)
{
  if (c->dense > 0) {
    return dense_matrix(c->dense, cc);
  }
  if (c->lopsided) {
    cholmod_sparse *small = grid_matrix(12, 0, 1, 1e-3, cc);
    cholmod_sparse *big = grid_matrix(c->grid, 0, 1, 1e-3, cc);
    cholmod_sparse *A = block_diagonal(small, big, cc);
    cholmod_l_free_sparse(&small, cc);
    cholmod_l_free_sparse(&big, cc);
    return A;
  }
  return grid_matrix(c->grid, c->squared, c->blocks, 1e-3, cc);
}

/* A copy of L with every value times scale (and, with round, rounded to float), and r_s the
 * engine's solve set up on it; the caller frees both. */
static cholmod_factor *changed_factor(
    const cholmod_factor *L, double scale, int round, ElSupernodal *r_s, cholmod_common *cc)
{
  cholmod_factor *C = cholmod_l_copy_factor((cholmod_factor *)L, cc);
  TM_CHECK(C != NULL, "copy the factor");
  double *x = C->x;
  for (size_t i = 0; i < (size_t)C->xsize; i++) {
    x[i] = round ? (double)(float)(scale * x[i]) : scale * x[i];
  }
  memset(r_s, 0, sizeof(*r_s));
  TM_CHECK(el_supernodal_init(r_s, C), "supernodal solve of the changed factor");
  return C;
}

/* The solve of b on two threads (OpenMP set to two, every loop split) has the bits of expect,
 * the one-thread solve; scratch holds 3 n values. */
static void check_two_threads(ElSupernodal *s,
                              const double *b,
                              const double *expect,
                              double *scratch,
                              size_t n,
                              const char *name,
                              const char *what)
{
  ElThreads two;
  el_threads_init(&two);
  two.loop_threads = 2;
  two.parallel_min = 0;
  el_supernodal_solve3(s, &two, b, scratch);
  TM_CHECK(memcmp(scratch, expect, sizeof(double) * 3 * n) == 0,
           "%s: %s, two threads: not the same bits",
           name,
           what);
}

static void check_case(const Case *c)
{
  cholmod_common cc;
  el_cholmod_start(&cc);
  if (!c->expect_super) {
    cc.supernodal = CHOLMOD_SIMPLICIAL;
  }
  cholmod_sparse *A = case_matrix(c, &cc);
  const size_t n = A->nrow;
  ElDirect d;
  ElError err;
  TM_STATUS(el_direct_factor(&d, A, 1, &cc, &err), EL_OK);
  TM_CHECK(d.kind == EL_DIRECT_CHOLMOD, "%s: CHOLMOD", c->name);
  TM_CHECK((d.super.L != NULL) == c->expect_super,
           "%s: supernodal solve set up %d, expected %d (factor supernodal %d)",
           c->name,
           d.super.L != NULL,
           c->expect_super,
           (int)d.L->is_super);
  printf("%s: n %zu", c->name, n);
  if (c->expect_super) {
    long widest = 0;
    const SuiteSparse_long *Super = d.L->super;
    for (size_t s = 0; s < d.L->nsuper; s++) {
      widest = Super[s + 1] - Super[s] > widest ? (long)(Super[s + 1] - Super[s]) : widest;
    }
    printf(", %zu supernodes, widest %ld columns", (size_t)d.L->nsuper, widest);
    TM_CHECK(!c->expect_wide || widest > 2 * EL_SUPERNODAL_GROUP,
             "%s: the test should have supernodes wider than a column group",
             c->name);
  }
  printf("\n");

  double *b = malloc(sizeof(double) * 3 * n), *x = malloc(sizeof(double) * 3 * n);
  double *x0 = malloc(sizeof(double) * 3 * n), *same = malloc(sizeof(double) * 3 * n);
  TM_CHECK(b && x && x0 && same, "allocate");
  for (size_t i = 0; i < 3 * n; i++) {
    b[i] = next_random();
  }
  TM_STATUS(el_direct_solve(&d, b, x, &cc, &err), EL_OK);

  /* 1. against CHOLMOD's own solve of the same factor */
  cholmod_dense *B = cholmod_l_zeros(n, 3, CHOLMOD_REAL, &cc);
  memcpy(B->x, b, sizeof(double) * 3 * n);
  cholmod_dense *X = cholmod_l_solve(CHOLMOD_A, d.L, B, &cc);
  TM_CHECK(X != NULL, "cholmod_l_solve");
  double diff = 0.0;
  for (size_t i = 0; i < 3 * n; i++) {
    diff = fmax(diff, fabs(x[i] - ((double *)X->x)[i]));
  }
  const double scale = max_abs(X->x, 3 * n);
  TM_CHECK(diff <= 1e-12 * scale, "against cholmod_l_solve: %.3g of %.3g", diff, scale);

  /* 2. residual */
  const double res = relative_residual(A, x, b);
  TM_CHECK(res <= 1e-13, "relative residual %.3g", res);

  /* 3. a known solution */
  for (size_t i = 0; i < 3 * n; i++) {
    x0[i] = next_random();
  }
  for (int col = 0; col < 3; col++) {
    el_csc_mul(A, x0 + (size_t)col * n, b + (size_t)col * n);
  }
  TM_STATUS(el_direct_solve(&d, b, x, &cc, &err), EL_OK);
  double err0 = 0.0;
  for (size_t i = 0; i < 3 * n; i++) {
    err0 = fmax(err0, fabs(x[i] - x0[i]));
  }
  TM_CHECK(err0 <= 1e-10 * max_abs(x0, 3 * n), "known solution: error %.3g", err0);

  /* 4. in place */
  memcpy(same, b, sizeof(double) * 3 * n);
  TM_STATUS(el_direct_solve(&d, same, same, &cc, &err), EL_OK);
  TM_CHECK(memcmp(same, x, sizeof(double) * 3 * n) == 0, "in place: not the same bits");
  /* 4b. the split */
  const int split = d.super.b_end > 0;
  TM_CHECK(split == c->expect_split,
           "%s: split %d (a_end %zu, b_end %zu), expected %d",
           c->name,
           split,
           d.super.a_end,
           d.super.b_end,
           c->expect_split);
  if (split) {
    TM_CHECK(d.super.a_end > 0 && d.super.a_end < d.super.b_end && d.super.b_end <= d.L->nsuper,
             "%s: ranges [0, %zu), [%zu, %zu) of %zu",
             c->name,
             d.super.a_end,
             d.super.a_end,
             d.super.b_end,
             (size_t)d.L->nsuper);
    check_split_invariant(&d.super, d.L);
    check_two_threads(&d.super, b, x, same, n, c->name, "double");
    printf("  split: ranges of %zu and %zu supernodes below a top of %zu\n",
           d.super.a_end,
           d.super.b_end - d.super.a_end,
           (size_t)d.L->nsuper - d.super.b_end);
  }
  printf("  max |x - cholmod| %.3g (of %.3g), residual %.3g, known-solution error %.3g\n",
         diff,
         scale,
         res,
         err0);

  /* 4c. the single-precision values (el_supernodal_use_single): the exact solve of L~ L~^T, L~
   * the factor rounded to float, so a relative residual of a few float roundings whatever
   * the condition, but above double's (the float values are the ones read); the same bits
   * in place and on two threads; back in double, the double solve's bits */
  if (c->expect_super) {
    TM_CHECK(el_supernodal_use_single(&d.super), "%s: single-precision copy", c->name);
    double *xs = malloc(sizeof(double) * 3 * n);
    TM_CHECK(xs != NULL, "allocate");
    TM_STATUS(el_direct_solve(&d, b, xs, &cc, &err), EL_OK);
    const double res_single = relative_residual(A, xs, b);
    TM_CHECK(res_single <= 1e-5 && res_single > 1e-12,
             "%s: single precision: relative residual %.3g",
             c->name,
             res_single);
    /* the same bits as the double solve with a copy of the factor rounded to float */
    ElSupernodal rounded;
    cholmod_factor *Lr = changed_factor(d.L, 1.0, 1, &rounded, &cc);
    el_supernodal_solve3(&rounded, NULL, b, same);
    TM_CHECK(memcmp(same, xs, sizeof(double) * 3 * n) == 0,
             "%s: single precision: not the bits of the rounded factor's double solve",
             c->name);
    el_supernodal_free(&rounded);
    cholmod_l_free_factor(&Lr, &cc);
    if (split) {
      check_two_threads(&d.super, b, xs, same, n, c->name, "single precision");
    }
    memcpy(same, b, sizeof(double) * 3 * n);
    TM_STATUS(el_direct_solve(&d, same, same, &cc, &err), EL_OK);
    TM_CHECK(memcmp(same, xs, sizeof(double) * 3 * n) == 0,
             "%s: single precision, in place: not the same bits",
             c->name);
    el_supernodal_use_double(&d.super);
    TM_STATUS(el_direct_solve(&d, b, same, &cc, &err), EL_OK);
    TM_CHECK(memcmp(same, x, sizeof(double) * 3 * n) == 0,
             "%s: back in double: not the double solve's bits",
             c->name);
    printf("  single precision: relative residual %.3g (double %.3g)\n", res_single, res);
    /* refused, leaving the solves in double: a factor beyond float's range (values times
     * 1e40), and one whose diagonal would be subnormal floats (times 1e-40) */
    for (int big = 0; big < 2; big++) {
      ElSupernodal scaled;
      cholmod_factor *Ls = changed_factor(d.L, big ? 1e40 : 1e-40, 0, &scaled, &cc);
      const size_t bytes = scaled.bytes;
      TM_CHECK(!el_supernodal_use_single(&scaled) && scaled.single == NULL &&
                   scaled.bytes == bytes,
               "%s: a factor times %g should stay in double",
               c->name,
               big ? 1e40 : 1e-40);
      el_supernodal_free(&scaled);
      cholmod_l_free_factor(&Ls, &cc);
    }
    free(xs);
  }

  cholmod_l_free_dense(&B, &cc);
  cholmod_l_free_dense(&X, &cc);
  free(b);
  free(x);
  free(x0);
  free(same);
  el_direct_free(&d, &cc);
  cholmod_l_free_sparse(&A, &cc);
  cholmod_l_free_work(&cc);
  TM_CHECK(cc.malloc_count == 0, "leaked %zu CHOLMOD objects", cc.malloc_count);
  cholmod_l_finish(&cc);
}

int main(void)
{
  omp_set_num_threads(2); /* the two-thread solve on any machine */
  const Case cases[] = {
      {"grid 120, 5-point", 120, 0, 1, 0, 0, 1, 1, 1},
      {"grid 90, 13-point", 90, 1, 1, 0, 0, 1, 1, 1},
      {"two grids 60, 5-point (a forest: no top)", 60, 0, 2, 0, 0, 1, 1, 1},
      {"grid 12 beside grid 90 (lopsided: no split)", 90, 0, 1, 1, 0, 1, 0, 1},
      {"one unknown", 1, 0, 1, 0, 0, 1, 0, 0},
      {"dense 50 (one supernode)", 0, 0, 1, 0, 50, 1, 0, 1},
      {"grid 40, 13-point, simplicial factor", 40, 1, 1, 0, 0, 0, 0, 0},
  };
  for (size_t c = 0; c < sizeof(cases) / sizeof(cases[0]); c++) {
    check_case(&cases[c]);
  }
  printf("test_supernodal: all passed\n");
  return 0;
}
