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
 *  5. a simplicial factor (CHOLMOD told so before the factorization) does not take the
 *     path and is solved by CHOLMOD, with the same checks.
 */
#include "solver.h"
#include "testmesh.h"

#include <math.h>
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

static void check_grid(int k, int squared, int blocks, int expect_super)
{
  cholmod_common cc;
  el_cholmod_start(&cc);
  if (!expect_super) {
    cc.supernodal = CHOLMOD_SIMPLICIAL;
  }
  cholmod_sparse *A = grid_matrix(k, squared, blocks, 1e-3, &cc);
  const size_t n = A->nrow;
  ElDirect d;
  ElError err;
  TM_STATUS(el_direct_factor(&d, A, 1, &cc, &err), EL_OK);
  TM_CHECK(d.kind == EL_DIRECT_CHOLMOD, "grid %d: CHOLMOD", k);
  TM_CHECK((d.super.L != NULL) == expect_super,
           "grid %d (%s): supernodal solve set up %d, expected %d (factor supernodal %d)",
           k,
           squared ? "13-point" : "5-point",
           d.super.L != NULL,
           expect_super,
           (int)d.L->is_super);
  if (expect_super) {
    long widest = 0;
    const SuiteSparse_long *Super = d.L->super;
    for (size_t s = 0; s < d.L->nsuper; s++) {
      widest = Super[s + 1] - Super[s] > widest ? (long)(Super[s + 1] - Super[s]) : widest;
    }
    printf("grid %d %s: n %zu, %zu supernodes, widest %ld columns\n",
           k,
           squared ? "13-point" : "5-point",
           n,
           (size_t)d.L->nsuper,
           widest);
    TM_CHECK(widest > 2 * EL_SUPERNODAL_GROUP,
             "the test should have supernodes wider than a column group");
  }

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
  for (int c = 0; c < 3; c++) {
    el_csc_mul(A, x0 + (size_t)c * n, b + (size_t)c * n);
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
  if (expect_super) {
    TM_CHECK(d.super.b_end > 0 && d.super.a_end > 0 && d.super.a_end < d.super.b_end,
             "no split of the elimination tree (a_end %zu, b_end %zu of %zu)",
             d.super.a_end,
             d.super.b_end,
             (size_t)d.L->nsuper);
    ElThreads two;
    el_threads_init(&two);
    two.loop_threads = 2;
    two.parallel_min = 0;
    el_supernodal_solve3(&d.super, &two, b, same);
    TM_CHECK(memcmp(same, x, sizeof(double) * 3 * n) == 0, "two threads: not the same bits");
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
  check_grid(120, 0, 1, 1);
  check_grid(90, 1, 1, 1);
  check_grid(60, 0, 2, 1); /* a forest: the two grids are the two ranges, no top */
  check_grid(40, 1, 1, 0);
  printf("test_supernodal: all passed\n");
  return 0;
}
