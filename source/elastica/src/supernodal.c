/*
 * supernodal.c - the per-deform solve with CHOLMOD's supernodal LL^T factor, for the three
 * coordinates at once, in plain loops: x = P^T L^-T L^-1 P b for an n x 3 right-hand side.
 *
 * cholmod_l_solve2 solves supernode by supernode with one BLAS dtrsm and one dgemm per
 * supernode and direction. For three right-hand sides those are tiny calls, and at 100k
 * vertices OpenBLAS's per-call packing copies and buffer locks took most of the solve's time
 * (perf of `elastica deform`: dgemm/dtrsm copy routines and pthread mutexes about 45 % of the
 * deform's samples, the arithmetic kernels 20 %). This file does the same arithmetic on the
 * same factor in two passes over it, reading each supernode's values once per pass and its
 * row indices once per supernode and pass:
 *   forward, supernodes in order:  the dense lower triangle of the supernode's diagonal block
 *     solved column by column, then its rows below the block gathered into g, updated by the
 *     block's columns, and scattered back;
 *   backward, in reverse: the rows below gathered once, then each column's value from its
 *     dot products with the triangle and g, last column first.
 * The three coordinates of an unknown sit next to each other in the work vector (P b,
 * interleaved), so a gathered row is one cache line. The order of the operations is fixed
 * by the factor, so the result is the same on every machine and thread count; it differs
 * from cholmod_l_solve2's only by rounding (test_supernodal compares the two).
 */
#include "solver.h"

#include <stdlib.h>
#include <string.h>

int el_supernodal_applies(const cholmod_factor *L)
{
  return L != NULL && L->is_super && L->is_ll && L->xtype == CHOLMOD_REAL &&
         L->dtype == CHOLMOD_DOUBLE && L->Perm != NULL && L->nsuper > 0;
}

int el_supernodal_init(ElSupernodal *s, const cholmod_factor *L)
{
  memset(s, 0, sizeof(*s));
  const SuiteSparse_long *Pi = L->pi;
  size_t rows = 1;
  for (size_t k = 0; k < L->nsuper; k++) {
    const size_t nsrow = (size_t)(Pi[k + 1] - Pi[k]);
    if (nsrow > rows) {
      rows = nsrow;
    }
  }
  s->work = malloc(sizeof(double) * 3 * (L->n > 0 ? L->n : 1));
  s->gather = malloc(sizeof(double) * 3 * rows);
  s->stride = rows;
  if (s->work == NULL || s->gather == NULL) {
    el_supernodal_free(s);
    return 0;
  }
  s->L = L;
  return 1;
}

void el_supernodal_free(ElSupernodal *s)
{
  free(s->work);
  free(s->gather);
  memset(s, 0, sizeof(*s));
}

/* The supernode's rows of w gathered into loc (three coordinates, each nsrow contiguous
 * values: loc + c * stride). */
static void gather_rows(const double *w,
                        const SuiteSparse_long *rows,
                        SuiteSparse_long nsrow,
                        double *loc,
                        size_t stride)
{
  for (SuiteSparse_long i = 0; i < nsrow; i++) {
    const double *wr = w + 3 * rows[i];
    loc[i] = wr[0];
    loc[stride + (size_t)i] = wr[1];
    loc[2 * stride + (size_t)i] = wr[2];
  }
}

static void scatter_rows(double *w,
                         const SuiteSparse_long *rows,
                         SuiteSparse_long nsrow,
                         const double *loc,
                         size_t stride)
{
  for (SuiteSparse_long i = 0; i < nsrow; i++) {
    double *wr = w + 3 * rows[i];
    wr[0] = loc[i];
    wr[1] = loc[stride + (size_t)i];
    wr[2] = loc[2 * stride + (size_t)i];
  }
}

/* L y = w in place: supernodes in order. Per supernode, for each group of columns: the
 * group's triangle solved, then every row below the group updated by the group's columns
 * (subtracted one column after another, so the rounding is that of the column-by-column
 * solve). */
static void forward(const cholmod_factor *L, double *w, double *loc, size_t stride)
{
  const SuiteSparse_long *Super = L->super, *Pi = L->pi, *Px = L->px, *Ls = L->s;
  const double *Lall = L->x;
  double *l0 = loc, *l1 = loc + stride, *l2 = loc + 2 * stride;
  for (size_t k = 0; k < L->nsuper; k++) {
    const SuiteSparse_long nscol = Super[k + 1] - Super[k], nsrow = Pi[k + 1] - Pi[k];
    const SuiteSparse_long *rows = Ls + Pi[k];
    const double *Lx = Lall + Px[k]; /* nsrow x nscol, column-major */
    gather_rows(w, rows, nsrow, loc, stride);
    for (SuiteSparse_long j = 0; j < nscol; j += EL_SUPERNODAL_GROUP) {
      const SuiteSparse_long jb = nscol - j < EL_SUPERNODAL_GROUP ? nscol - j :
                                                                    EL_SUPERNODAL_GROUP;
      const double *c[EL_SUPERNODAL_GROUP];
      double y0[EL_SUPERNODAL_GROUP] = {0}, y1[EL_SUPERNODAL_GROUP] = {0},
             y2[EL_SUPERNODAL_GROUP] = {0};
      for (SuiteSparse_long q = 0; q < EL_SUPERNODAL_GROUP; q++) {
        c[q] = Lx + (j + (q < jb ? q : 0)) * nsrow;
      }
      for (SuiteSparse_long q = 0; q < jb; q++) {
        const double d = c[q][j + q];
        y0[q] = l0[j + q] / d;
        y1[q] = l1[j + q] / d;
        y2[q] = l2[j + q] / d;
        l0[j + q] = y0[q];
        l1[j + q] = y1[q];
        l2[j + q] = y2[q];
        for (SuiteSparse_long r = q + 1; r < jb; r++) {
          l0[j + r] -= c[q][j + r] * y0[q];
          l1[j + r] -= c[q][j + r] * y1[q];
          l2[j + r] -= c[q][j + r] * y2[q];
        }
      }
      /* the unused columns of a short last group have y = 0: subtracting 0 * L changes
       * nothing (L is finite) */
      for (SuiteSparse_long i = j + jb; i < nsrow; i++) {
        double t0 = l0[i], t1 = l1[i], t2 = l2[i];
        for (int q = 0; q < EL_SUPERNODAL_GROUP; q++) {
          t0 -= c[q][i] * y0[q];
          t1 -= c[q][i] * y1[q];
          t2 -= c[q][i] * y2[q];
        }
        l0[i] = t0;
        l1[i] = t1;
        l2[i] = t2;
      }
    }
    scatter_rows(w, rows, nsrow, loc, stride);
  }
}

/* L^T x = w in place: supernodes in reverse order, and in each the groups of columns last
 * first: the group's dot products with the rows below it, then the group's triangle. */
static void backward(const cholmod_factor *L, double *w, double *loc, size_t stride)
{
  const SuiteSparse_long *Super = L->super, *Pi = L->pi, *Px = L->px, *Ls = L->s;
  const double *Lall = L->x;
  double *l0 = loc, *l1 = loc + stride, *l2 = loc + 2 * stride;
  for (size_t k = L->nsuper; k-- > 0;) {
    const SuiteSparse_long nscol = Super[k + 1] - Super[k], nsrow = Pi[k + 1] - Pi[k];
    const SuiteSparse_long *rows = Ls + Pi[k];
    const double *Lx = Lall + Px[k];
    gather_rows(w, rows, nsrow, loc, stride);
    const SuiteSparse_long last = (nscol - 1) / EL_SUPERNODAL_GROUP * EL_SUPERNODAL_GROUP;
    for (SuiteSparse_long j = last; j >= 0; j -= EL_SUPERNODAL_GROUP) {
      const SuiteSparse_long jb = nscol - j < EL_SUPERNODAL_GROUP ? nscol - j :
                                                                    EL_SUPERNODAL_GROUP;
      const double *c[EL_SUPERNODAL_GROUP];
      double s0[EL_SUPERNODAL_GROUP] = {0}, s1[EL_SUPERNODAL_GROUP] = {0},
             s2[EL_SUPERNODAL_GROUP] = {0};
      for (SuiteSparse_long q = 0; q < EL_SUPERNODAL_GROUP; q++) {
        c[q] = Lx + (j + (q < jb ? q : 0)) * nsrow;
      }
      for (SuiteSparse_long i = j + jb; i < nsrow; i++) {
        const double x0 = l0[i], x1 = l1[i], x2 = l2[i];
        for (int q = 0; q < EL_SUPERNODAL_GROUP; q++) {
          s0[q] += c[q][i] * x0;
          s1[q] += c[q][i] * x1;
          s2[q] += c[q][i] * x2;
        }
      }
      for (SuiteSparse_long q = jb; q-- > 0;) {
        double t0 = l0[j + q] - s0[q], t1 = l1[j + q] - s1[q], t2 = l2[j + q] - s2[q];
        for (SuiteSparse_long r = q + 1; r < jb; r++) {
          t0 -= c[q][j + r] * l0[j + r];
          t1 -= c[q][j + r] * l1[j + r];
          t2 -= c[q][j + r] * l2[j + r];
        }
        const double d = c[q][j + q];
        l0[j + q] = t0 / d;
        l1[j + q] = t1 / d;
        l2[j + q] = t2 / d;
      }
    }
    scatter_rows(w, rows, nscol, loc, stride);
  }
}

void el_supernodal_solve3(ElSupernodal *s, const double *b, double *x)
{
  const cholmod_factor *L = s->L;
  const size_t n = L->n;
  const SuiteSparse_long *Perm = L->Perm;
  double *w = s->work;
  for (size_t k = 0; k < n; k++) {
    const size_t p = (size_t)Perm[k];
    w[3 * k] = b[p];
    w[3 * k + 1] = b[n + p];
    w[3 * k + 2] = b[2 * n + p];
  }
  forward(L, w, s->gather, s->stride);
  backward(L, w, s->gather, s->stride);
  for (size_t k = 0; k < n; k++) {
    const size_t p = (size_t)Perm[k];
    x[p] = w[3 * k];
    x[n + p] = w[3 * k + 1];
    x[2 * n + p] = w[3 * k + 2];
  }
}
