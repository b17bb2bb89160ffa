/*
 * supernodal_kernels.h - the forward and backward passes of supernodal.c over a factor's values
 * of type EL_SN_VALUE: double (CHOLMOD's own values) or float (the single-precision copy that
 * ARAP's quasi-Newton directions use, el_supernodal_use_single). supernodal.c includes this
 * file once for each, with EL_SN_FN(name) naming that instance's functions. The arithmetic is
 * in double in both: a float value is widened when it is read.
 */
/* The group of columns from j of a supernode's values Lx (nsrow x nscol, column-major): c[q]
 * is column j + q; a short last group's unused entries point at column j (their
 * multipliers are 0). Returns the group's size. */
static SuiteSparse_long EL_SN_FN(column_group)(const EL_SN_VALUE *Lx,
                                               SuiteSparse_long nsrow,
                                               SuiteSparse_long nscol,
                                               SuiteSparse_long j,
                                               const EL_SN_VALUE *c[EL_SUPERNODAL_GROUP])
{
  const SuiteSparse_long jb = nscol - j < EL_SUPERNODAL_GROUP ? nscol - j : EL_SUPERNODAL_GROUP;
  for (SuiteSparse_long q = 0; q < EL_SUPERNODAL_GROUP; q++) {
    c[q] = Lx + (j + (q < jb ? q : 0)) * nsrow;
  }
  return jb;
}

/* L y = w in place for the supernodes [lo, hi), in order (rows from top_col on: top). Per
 * supernode, for each group of columns: the group's triangle solved, then every row below
 * the group updated by the group's columns (subtracted one column after another, so the
 * rounding is that of the column-by-column solve). */
static void EL_SN_FN(forward)(const cholmod_factor *L,
                              const EL_SN_VALUE *Lall,
                              size_t lo,
                              size_t hi,
                              double *w,
                              double *loc,
                              size_t stride,
                              SuiteSparse_long top_col,
                              double *top)
{
  const SuiteSparse_long *Super = L->super, *Pi = L->pi, *Px = L->px, *Ls = L->s;
  double *l0 = loc, *l1 = loc + stride, *l2 = loc + 2 * stride;
  for (size_t k = lo; k < hi; k++) {
    const SuiteSparse_long nscol = Super[k + 1] - Super[k], nsrow = Pi[k + 1] - Pi[k];
    const SuiteSparse_long *rows = Ls + Pi[k];
    const EL_SN_VALUE *Lx = Lall + Px[k]; /* nsrow x nscol, column-major */
    gather_rows(w, rows, nsrow, loc, stride, top_col, top);
    for (SuiteSparse_long j = 0; j < nscol; j += EL_SUPERNODAL_GROUP) {
      const EL_SN_VALUE *c[EL_SUPERNODAL_GROUP];
      const SuiteSparse_long jb = EL_SN_FN(column_group)(Lx, nsrow, nscol, j, c);
      double y0[EL_SUPERNODAL_GROUP] = {0}, y1[EL_SUPERNODAL_GROUP] = {0},
             y2[EL_SUPERNODAL_GROUP] = {0};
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
    scatter_rows(w, rows, nsrow, loc, stride, top_col, top);
  }
}

/* L^T x = w in place for the supernodes [lo, hi), in reverse order, and in each the groups
 * of columns last first: the group's dot products with the rows below it, then the group's
 * triangle. Reads the rows of later supernodes, writes only its own columns. */
static void EL_SN_FN(backward)(const cholmod_factor *L,
                               const EL_SN_VALUE *Lall,
                               size_t lo,
                               size_t hi,
                               double *w,
                               double *loc,
                               size_t stride)
{
  const SuiteSparse_long *Super = L->super, *Pi = L->pi, *Px = L->px, *Ls = L->s;
  const SuiteSparse_long none = (SuiteSparse_long)L->n;
  double *l0 = loc, *l1 = loc + stride, *l2 = loc + 2 * stride;
  for (size_t k = hi; k-- > lo;) {
    const SuiteSparse_long nscol = Super[k + 1] - Super[k], nsrow = Pi[k + 1] - Pi[k];
    const SuiteSparse_long *rows = Ls + Pi[k];
    const EL_SN_VALUE *Lx = Lall + Px[k];
    gather_rows(w, rows, nsrow, loc, stride, none, NULL);
    const SuiteSparse_long last = (nscol - 1) / EL_SUPERNODAL_GROUP * EL_SUPERNODAL_GROUP;
    for (SuiteSparse_long j = last; j >= 0; j -= EL_SUPERNODAL_GROUP) {
      const EL_SN_VALUE *c[EL_SUPERNODAL_GROUP];
      const SuiteSparse_long jb = EL_SN_FN(column_group)(Lx, nsrow, nscol, j, c);
      double s0[EL_SUPERNODAL_GROUP] = {0}, s1[EL_SUPERNODAL_GROUP] = {0},
             s2[EL_SUPERNODAL_GROUP] = {0};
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
    scatter_rows(w, rows, nscol, loc, stride, none, NULL);
  }
}
