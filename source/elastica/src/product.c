/*
 * product.c - the sparse product C = A B of the energy operators (L^2), sorted.
 *
 * The same arithmetic as cholmod_l_ssmult(A, B, 0, 1, 1): column j of C accumulates
 * A(:,t) B(t,j) over the entries of B(:,j) in their stored order, each sum starting from 0,
 * so every value is the same bits. ssmult then sorts C by transposing it twice (two passes
 * over C with scattered writes: at 1M vertices a third of the product's time); here each
 * column's row indices are sorted where they are made (insertion sort: a column of L^2 on a
 * mesh has about 19 entries).
 */
#include "internal.h"

#include <stdlib.h>

/* Sorts idx[0 .. len) ascending, moving val along. */
static void sort_column(SuiteSparse_long *idx, double *val, SuiteSparse_long len)
{
  for (SuiteSparse_long a = 1; a < len; a++) {
    const SuiteSparse_long i = idx[a];
    const double x = val[a];
    SuiteSparse_long b = a;
    while (b > 0 && idx[b - 1] > i) {
      idx[b] = idx[b - 1];
      val[b] = val[b - 1];
      b--;
    }
    idx[b] = i;
    val[b] = x;
  }
}

cholmod_sparse *el_sparse_product(const cholmod_sparse *A,
                                  const cholmod_sparse *B,
                                  cholmod_common *cc)
{
  if (!A->packed || !B->packed || A->ncol != B->nrow || A->xtype != CHOLMOD_REAL ||
      B->xtype != CHOLMOD_REAL) {
    return cholmod_l_ssmult((cholmod_sparse *)A, (cholmod_sparse *)B, 0, 1, 1, cc);
  }
  const SuiteSparse_long nrow = (SuiteSparse_long)A->nrow, ncol = (SuiteSparse_long)B->ncol;
  const SuiteSparse_long *Ap = A->p, *Ai = A->i, *Bp = B->p, *Bi = B->i;
  const double *Ax = A->x, *Bx = B->x;
  SuiteSparse_long *mark = malloc(sizeof(SuiteSparse_long) * (size_t)(nrow > 0 ? nrow : 1));
  double *W = calloc((size_t)(nrow > 0 ? nrow : 1), sizeof(double));
  if (mark == NULL || W == NULL) {
    free(mark);
    free(W);
    cc->status = CHOLMOD_OUT_OF_MEMORY;
    return NULL;
  }
  for (SuiteSparse_long i = 0; i < nrow; i++) {
    mark[i] = -1;
  }
  /* pattern size */
  SuiteSparse_long nnz = 0;
  for (SuiteSparse_long j = 0; j < ncol; j++) {
    for (SuiteSparse_long pb = Bp[j]; pb < Bp[j + 1]; pb++) {
      const SuiteSparse_long t = Bi[pb];
      for (SuiteSparse_long pa = Ap[t]; pa < Ap[t + 1]; pa++) {
        if (mark[Ai[pa]] != j) {
          mark[Ai[pa]] = j;
          nnz++;
        }
      }
    }
  }
  cholmod_sparse *C = cholmod_l_allocate_sparse(
      (size_t)nrow, (size_t)ncol, (size_t)nnz, 1, 1, 0, CHOLMOD_REAL, cc);
  if (C == NULL) {
    free(mark);
    free(W);
    return NULL;
  }
  SuiteSparse_long *Cp = C->p, *Ci = C->i;
  double *Cx = C->x;
  el_advise_huge_pages(Ci, sizeof(SuiteSparse_long) * (size_t)nnz);
  el_advise_huge_pages(Cx, sizeof(double) * (size_t)nnz);
  for (SuiteSparse_long i = 0; i < nrow; i++) {
    mark[i] = -1;
  }
  SuiteSparse_long pc = 0;
  for (SuiteSparse_long j = 0; j < ncol; j++) {
    Cp[j] = pc;
    for (SuiteSparse_long pb = Bp[j]; pb < Bp[j + 1]; pb++) {
      const SuiteSparse_long t = Bi[pb];
      const double bt = Bx[pb];
      for (SuiteSparse_long pa = Ap[t]; pa < Ap[t + 1]; pa++) {
        const SuiteSparse_long i = Ai[pa];
        if (mark[i] != j) {
          mark[i] = j;
          Ci[pc++] = i;
        }
        W[i] += Ax[pa] * bt;
      }
    }
    for (SuiteSparse_long p = Cp[j]; p < pc; p++) {
      Cx[p] = W[Ci[p]];
      W[Ci[p]] = 0.0;
    }
    sort_column(Ci + Cp[j], Cx + Cp[j], pc - Cp[j]);
  }
  Cp[ncol] = pc;
  free(mark);
  free(W);
  return C;
}
