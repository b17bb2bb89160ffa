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
 *
 * Single precision (el_supernodal_use_single): the solve is bound by the bytes of the factor
 * it reads (4.8 M values, 38 MB, twice a solve at 100k vertices), so where a solve only
 * preconditions an iteration whose gradient is computed exactly (ARAP's quasi-Newton
 * directions), the passes read a float copy of the values instead, widened to double as they
 * are read: half the bytes. Such a solve is the exact solve (up to double rounding) of
 * L~ L~^T with L~ the factor rounded to float, which is symmetric positive definite, so every
 * direction is still a descent direction. supernodal_kernels.h holds the two passes, compiled
 * once for each value type.
 */
#include "solver.h"

#include <float.h>
#include <math.h>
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

int el_supernodal_use_single(ElSupernodal *s)
{
  const cholmod_factor *L = s->L;
  const size_t count = L != NULL ? (size_t)L->xsize : 0;
  if (L == NULL || s->single != NULL) {
    return L != NULL;
  }
  float *single = malloc(sizeof(float) * (count > 0 ? count : 1));
  if (single == NULL) {
    return 0;
  }
  const double *x = L->x;
  int fits = 1;
  for (size_t i = 0; i < count; i++) {
    /* converting a double beyond float's range is undefined: checked first */
    const int in_range = fabs(x[i]) <= FLT_MAX;
    single[i] = in_range ? (float)x[i] : 0.0f;
    fits &= in_range;
  }
  /* the diagonal must stay a normal positive float (an off-diagonal value below float's range
   * may become 0 or subnormal, an error far below the matrix's size: L~ L~^T stays positive
   * definite) */
  const SuiteSparse_long *Super = L->super, *Pi = L->pi, *Px = L->px;
  for (size_t k = 0; k < L->nsuper && fits; k++) {
    const SuiteSparse_long nscol = Super[k + 1] - Super[k], nsrow = Pi[k + 1] - Pi[k];
    for (SuiteSparse_long j = 0; j < nscol; j++) {
      fits &= single[Px[k] + j * nsrow + j] >= FLT_MIN;
    }
  }
  if (!fits) {
    /* out of float's range (a factor of a badly scaled system): the solves stay in double */
    free(single);
    return 0;
  }
  s->single = single;
  s->bytes += sizeof(float) * count;
  return 1;
}

void el_supernodal_use_double(ElSupernodal *s)
{
  if (s->single != NULL) {
    s->bytes -= sizeof(float) * (size_t)s->L->xsize;
    free(s->single);
    s->single = NULL;
  }
}

void el_supernodal_free(ElSupernodal *s)
{
  free(s->single);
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

#define EL_SN_CAT(a, b) a##b
#define EL_SN_PASTE(a, b) EL_SN_CAT(a, b)

#define EL_SN_VALUE double
#define EL_SN_FN(name) EL_SN_PASTE(name, _double)
#include "supernodal_kernels.h"
#undef EL_SN_FN
#undef EL_SN_VALUE

#define EL_SN_VALUE float
#define EL_SN_FN(name) EL_SN_PASTE(name, _single)
#include "supernodal_kernels.h"
#undef EL_SN_FN
#undef EL_SN_VALUE

/* The forward pass over [lo, hi) with the values the solve uses. */
static void forward(const ElSupernodal *s,
                    size_t lo,
                    size_t hi,
                    double *w,
                    double *loc,
                    SuiteSparse_long top_col,
                    double *top)
{
  if (s->single != NULL) {
    forward_single(s->L, s->single, lo, hi, w, loc, s->stride, top_col, top);
  }
  else {
    forward_double(s->L, s->L->x, lo, hi, w, loc, s->stride, top_col, top);
  }
}

static void backward(const ElSupernodal *s, size_t lo, size_t hi, double *w, double *loc)
{
  if (s->single != NULL) {
    backward_single(s->L, s->single, lo, hi, w, loc, s->stride);
  }
  else {
    backward_double(s->L, s->L->x, lo, hi, w, loc, s->stride);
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
      backward(s, first, end, s->work, loc);
    }
    else {
      forward(s,
              first,
              end,
              s->work,
              loc,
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
    forward(s, s->b_end, ns, w, s->gather, none, NULL);
    backward(s, s->b_end, ns, w, s->gather);
    run_ranges(s, threads, 1);
  }
  else {
    forward(s, 0, ns, w, s->gather, none, NULL);
    backward(s, 0, ns, w, s->gather);
  }
  for (size_t k = 0; k < n; k++) {
    const size_t p = (size_t)Perm[k];
    x[p] = w[3 * k];
    x[n + p] = w[3 * k + 1];
    x[2 * n + p] = w[3 * k + 2];
  }
}
