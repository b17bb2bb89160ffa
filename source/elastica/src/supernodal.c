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
 * interleaved), so a gathered row is one cache line.
 *
 * Two threads: below the top of the supernodal elimination tree (the chain of supernodes
 * from the root down to the first with several children: with a nested-dissection order,
 * the top separator) the children's subtrees are independent. Their supernodes are
 * contiguous in CHOLMOD's postorder, so the children, in order, are cut into two ranges of
 * about equal work (values stored), A and B. Forward, A and B run side by side; their
 * updates of rows of the top go into a private array per range (starting at 0), added to the
 * top's rows afterwards, A's then B's; then the top runs. Backward, the top runs first, then
 * A and B side by side (a supernode reads only the rows of its ancestors and writes only its
 * own columns). The split and every operation's order depend on the factor alone, so the
 * result is the same bits on one thread or two, on every machine; it differs from
 * cholmod_l_solve2's only by rounding (test_supernodal compares the two).
 */
#include "solver.h"

#include <stdlib.h>
#include <string.h>

/* The two ranges run on two threads from this many stored values on (about 5 ms of solve
 * on one core). A parallel region waits for its slower thread, and on a busy machine that can
 * be a scheduler time slice: on the 10k bar (0.8 M values, a 2 ms solve) under a load of 4 on
 * the 2 cores, the deform took 3.9 x the one-thread solve's time with the split on two
 * threads (elastica_bench, 2026-12-17), while on the idle machine the 100k bar's (3.5 M)
 * took 0.45 x cholmod_l_solve2's time on two threads against 0.67 x on one. */
#define EL_SUPERNODAL_PARALLEL_MIN 2000000.0
/* The smaller range's least share of the two ranges' work for a split. */
#define EL_SUPERNODAL_MIN_SHARE 0.25

int el_supernodal_applies(const cholmod_factor *L)
{
  return L != NULL && L->is_super && L->is_ll && L->xtype == CHOLMOD_REAL &&
         L->dtype == CHOLMOD_DOUBLE && L->Perm != NULL && L->nsuper > 0;
}

/* Work of supernode k: the values it stores. */
static double supernode_work(const cholmod_factor *L, size_t k)
{
  const SuiteSparse_long *Super = L->super, *Pi = L->pi;
  return (double)(Pi[k + 1] - Pi[k]) * (double)(Super[k + 1] - Super[k]);
}

/* The split into ranges A = [0, a_end), B = [a_end, b_end) and the top [b_end, nsuper); no
 * split (b_end = 0, everything in the top) when the tree has no node with several children
 * or its subtrees are not contiguous. Allocates and frees its own scratch; 0 when out of
 * memory. */
static int find_split(ElSupernodal *s, const cholmod_factor *L)
{
  const size_t ns = L->nsuper;
  const SuiteSparse_long *Super = L->super, *Pi = L->pi, *Ls = L->s;
  long *parent = malloc(sizeof(long) * ns), *first = malloc(sizeof(long) * ns);
  long *col_super = malloc(sizeof(long) * (L->n > 0 ? L->n : 1));
  double *work = malloc(sizeof(double) * ns);
  long *children = malloc(sizeof(long) * (ns + 1));
  if (!parent || !first || !col_super || !work || !children) {
    free(parent), free(first), free(col_super), free(work), free(children);
    return 0;
  }
  for (size_t k = 0; k < ns; k++) {
    for (SuiteSparse_long c = Super[k]; c < Super[k + 1]; c++) {
      col_super[c] = (long)k;
    }
  }
  int contiguous = 1;
  for (size_t k = 0; k < ns; k++) {
    first[k] = (long)k;
    work[k] = supernode_work(L, k);
  }
  for (size_t k = 0; k < ns; k++) {
    const SuiteSparse_long nscol = Super[k + 1] - Super[k];
    /* the parent: the supernode of the smallest row below the diagonal block */
    SuiteSparse_long low = -1;
    for (SuiteSparse_long q = Pi[k] + nscol; q < Pi[k + 1]; q++) {
      low = low < 0 || Ls[q] < low ? Ls[q] : low;
    }
    parent[k] = low >= 0 ? col_super[low] : -1;
    if (parent[k] >= 0) {
      const long p = parent[k];
      if (p <= (long)k) {
        contiguous = 0;
        break;
      }
      work[p] += work[k];
      first[p] = first[k] < first[p] ? first[k] : first[p];
    }
  }
  /* postorder: every subtree [first[k], k] holds exactly its own supernodes, i.e. a child's
   * subtree ends right before the next child's starts (checked per parent below) */
  long node = -1; /* -1: the forest's virtual root */
  /* down the chain: in postorder a node's last child is node - 1, and it is the only child
   * exactly when its subtree starts where the node's does */
  while (contiguous && node != 0) {
    const long last = node < 0 ? (long)ns - 1 : node - 1;
    const long start = node < 0 ? 0 : first[node];
    if (parent[last] != node || first[last] != start) {
      break;
    }
    node = last;
  }
  /* the children of the branching node, which must tile [start, node) */
  size_t m = 0;
  if (contiguous) {
    const long start = node < 0 ? 0 : first[node], end = node < 0 ? (long)ns : node;
    long expect = start;
    for (long k = start; k < end; k++) {
      if (parent[k] == node) {
        if (first[k] != expect) {
          contiguous = 0;
        }
        expect = k + 1;
        children[m++] = k;
      }
    }
    if (expect != end) {
      contiguous = 0;
    }
  }
  s->a_end = s->b_end = 0;
  if (contiguous && m >= 2) {
    double total = 0.0;
    for (size_t c = 0; c < m; c++) {
      total += work[children[c]];
    }
    double acc = 0.0, best = -1.0;
    size_t cut = 1;
    for (size_t c = 0; c + 1 < m; c++) {
      acc += work[children[c]];
      const double imbalance = acc > total - acc ? acc : total - acc;
      if (best < 0.0 || imbalance < best) {
        best = imbalance;
        cut = c + 1;
      }
    }
    /* a lopsided split (a small loose part beside the main one) gains nothing on two
     * threads: the smaller range must hold EL_SUPERNODAL_MIN_SHARE of the work */
    if (total - best >= EL_SUPERNODAL_MIN_SHARE * total) {
      s->a_end = (size_t)children[cut - 1] + 1;
      s->b_end = (size_t)children[m - 1] + 1;
      s->top_col = (size_t)(s->b_end < ns ? Super[s->b_end] : (SuiteSparse_long)L->n);
      s->range_work = total;
    }
    /* what the two threads rely on, checked on the factor itself: every row of a range's
     * supernode is in that range or in the top */
    for (size_t k = 0; k < s->b_end; k++) {
      const size_t lo = k < s->a_end ? 0 : s->a_end, hi = k < s->a_end ? s->a_end : s->b_end;
      for (SuiteSparse_long q = Pi[k]; q < Pi[k + 1]; q++) {
        const size_t r = (size_t)col_super[Ls[q]];
        if (r < s->b_end && (r < lo || r >= hi)) {
          s->a_end = s->b_end = 0;
          s->range_work = 0.0;
          break;
        }
      }
    }
  }
  free(parent), free(first), free(col_super), free(work), free(children);
  return 1;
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
  if (!find_split(s, L)) {
    return 0;
  }
  const size_t ntop = s->b_end > 0 ? L->n - s->top_col : 0;
  s->work = malloc(sizeof(double) * 3 * (L->n > 0 ? L->n : 1));
  s->gather = malloc(sizeof(double) * 3 * rows * 2);
  s->top_update = malloc(sizeof(double) * 3 * (ntop > 0 ? ntop : 1) * 2);
  s->stride = rows;
  s->bytes = sizeof(double) * (3 * (L->n > 0 ? L->n : 1) + 6 * rows + 6 * (ntop > 0 ? ntop : 1));
  if (s->work == NULL || s->gather == NULL || s->top_update == NULL) {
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
  free(s->top_update);
  memset(s, 0, sizeof(*s));
}

/* The supernode's rows of w gathered into loc (three coordinates, each nsrow contiguous
 * values: loc + c * stride); rows from top_col on are read from top (row top_col first)
 * instead: a range's private updates of the top's rows. */
static void gather_rows(const double *w,
                        const SuiteSparse_long *rows,
                        SuiteSparse_long nsrow,
                        double *loc,
                        size_t stride,
                        SuiteSparse_long top_col,
                        const double *top)
{
  for (SuiteSparse_long i = 0; i < nsrow; i++) {
    const double *wr = rows[i] < top_col ? w + 3 * rows[i] : top + 3 * (rows[i] - top_col);
    loc[i] = wr[0];
    loc[stride + (size_t)i] = wr[1];
    loc[2 * stride + (size_t)i] = wr[2];
  }
}

static void scatter_rows(double *w,
                         const SuiteSparse_long *rows,
                         SuiteSparse_long nsrow,
                         const double *loc,
                         size_t stride,
                         SuiteSparse_long top_col,
                         double *top)
{
  for (SuiteSparse_long i = 0; i < nsrow; i++) {
    double *wr = rows[i] < top_col ? w + 3 * rows[i] : top + 3 * (rows[i] - top_col);
    wr[0] = loc[i];
    wr[1] = loc[stride + (size_t)i];
    wr[2] = loc[2 * stride + (size_t)i];
  }
}

/* The group of columns from j of a supernode's values Lx (nsrow x nscol, column-major): c[q]
 * is column j + q; a short last group's unused entries point at column j (their
 * multipliers are 0). Returns the group's size. */
static SuiteSparse_long column_group(const double *Lx,
                                     SuiteSparse_long nsrow,
                                     SuiteSparse_long nscol,
                                     SuiteSparse_long j,
                                     const double *c[EL_SUPERNODAL_GROUP])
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
static void forward(const cholmod_factor *L,
                    size_t lo,
                    size_t hi,
                    double *w,
                    double *loc,
                    size_t stride,
                    SuiteSparse_long top_col,
                    double *top)
{
  const SuiteSparse_long *Super = L->super, *Pi = L->pi, *Px = L->px, *Ls = L->s;
  const double *Lall = L->x;
  double *l0 = loc, *l1 = loc + stride, *l2 = loc + 2 * stride;
  for (size_t k = lo; k < hi; k++) {
    const SuiteSparse_long nscol = Super[k + 1] - Super[k], nsrow = Pi[k + 1] - Pi[k];
    const SuiteSparse_long *rows = Ls + Pi[k];
    const double *Lx = Lall + Px[k]; /* nsrow x nscol, column-major */
    gather_rows(w, rows, nsrow, loc, stride, top_col, top);
    for (SuiteSparse_long j = 0; j < nscol; j += EL_SUPERNODAL_GROUP) {
      const double *c[EL_SUPERNODAL_GROUP];
      const SuiteSparse_long jb = column_group(Lx, nsrow, nscol, j, c);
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
static void backward(
    const cholmod_factor *L, size_t lo, size_t hi, double *w, double *loc, size_t stride)
{
  const SuiteSparse_long *Super = L->super, *Pi = L->pi, *Px = L->px, *Ls = L->s;
  const double *Lall = L->x;
  const SuiteSparse_long none = (SuiteSparse_long)L->n;
  double *l0 = loc, *l1 = loc + stride, *l2 = loc + 2 * stride;
  for (size_t k = hi; k-- > lo;) {
    const SuiteSparse_long nscol = Super[k + 1] - Super[k], nsrow = Pi[k + 1] - Pi[k];
    const SuiteSparse_long *rows = Ls + Pi[k];
    const double *Lx = Lall + Px[k];
    gather_rows(w, rows, nsrow, loc, stride, none, NULL);
    const SuiteSparse_long last = (nscol - 1) / EL_SUPERNODAL_GROUP * EL_SUPERNODAL_GROUP;
    for (SuiteSparse_long j = last; j >= 0; j -= EL_SUPERNODAL_GROUP) {
      const double *c[EL_SUPERNODAL_GROUP];
      const SuiteSparse_long jb = column_group(Lx, nsrow, nscol, j, c);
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

typedef struct RangeTask {
  ElSupernodal *s;
  int backward;
} RangeTask;

/* Task 0 runs range A, task 1 range B, each with its own gather buffer and top updates. */
static void range_task(void *ctx, long lo, long hi)
{
  const RangeTask *t = ctx;
  ElSupernodal *s = t->s;
  const cholmod_factor *L = s->L;
  const size_t ntop = L->n - s->top_col;
  for (long i = lo; i < hi; i++) {
    const size_t first = i == 0 ? 0 : s->a_end, end = i == 0 ? s->a_end : s->b_end;
    double *loc = s->gather + (size_t)i * 3 * s->stride;
    if (t->backward) {
      backward(L, first, end, s->work, loc, s->stride);
    }
    else {
      forward(L,
              first,
              end,
              s->work,
              loc,
              s->stride,
              (SuiteSparse_long)s->top_col,
              s->top_update + (size_t)i * 3 * ntop);
    }
  }
}

/* Runs both tasks, on two threads when the ranges are large enough (threads may be NULL:
 * one thread). */
static void run_ranges(ElSupernodal *s, const ElThreads *threads, int back)
{
  RangeTask t = {s, back};
  if (threads != NULL) {
    /* the two ranges as two items of the factor-size weight: on two threads only when
     * they store EL_SUPERNODAL_PARALLEL_MIN values (or the caller's minimum is lower) */
    const long weight = s->range_work >= EL_SUPERNODAL_PARALLEL_MIN ? threads->parallel_min : 1;
    el_parallel_range_weighted(threads, 2, weight, range_task, &t);
  }
  else {
    range_task(&t, 0, 2);
  }
}

void el_supernodal_solve3(ElSupernodal *s, const ElThreads *threads, const double *b, double *x)
{
  const cholmod_factor *L = s->L;
  const size_t n = L->n, ns = L->nsuper;
  const SuiteSparse_long *Perm = L->Perm;
  const SuiteSparse_long none = (SuiteSparse_long)n;
  double *w = s->work;
  for (size_t k = 0; k < n; k++) {
    const size_t p = (size_t)Perm[k];
    w[3 * k] = b[p];
    w[3 * k + 1] = b[n + p];
    w[3 * k + 2] = b[2 * n + p];
  }
  if (s->b_end > 0) {
    const size_t ntop = n - s->top_col;
    double *ta = s->top_update, *tb = s->top_update + 3 * ntop, *wt = w + 3 * s->top_col;
    memset(s->top_update, 0, sizeof(double) * 6 * ntop);
    run_ranges(s, threads, 0);
    for (size_t i = 0; i < 3 * ntop; i++) {
      wt[i] = (wt[i] + ta[i]) + tb[i];
    }
    forward(L, s->b_end, ns, w, s->gather, s->stride, none, NULL);
    backward(L, s->b_end, ns, w, s->gather, s->stride);
    run_ranges(s, threads, 1);
  }
  else {
    forward(L, 0, ns, w, s->gather, s->stride, none, NULL);
    backward(L, 0, ns, w, s->gather, s->stride);
  }
  for (size_t k = 0; k < n; k++) {
    const size_t p = (size_t)Perm[k];
    x[p] = w[3 * k];
    x[n + p] = w[3 * k + 1];
    x[2 * n + p] = w[3 * k + 2];
  }
}
