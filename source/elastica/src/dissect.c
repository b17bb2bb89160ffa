/*
 * dissect.c - the nested dissection ordering of the system's graph, in steps a bind can
 * cancel between.
 *
 * The graph is the pattern of the system matrix (for the bending energy L^2: the 2-ring of
 * every vertex). A METIS vertex separator (cholmod_l_metis_bisector, METIS's
 * ComputeVertexSeparator) splits it into two parts with no edge between them; each part is
 * split again the same way until it has at most `leaf_max` nodes, and a leaf is ordered by
 * METIS's own nested dissection (cholmod_l_metis, METIS_NodeND). The ordering is: the first
 * part's order, the second part's, then the separator, at every level, so that no fill
 * crosses a separator. It is METIS_NodeND's own recursion, cut into calls of bounded size:
 * the progress callback is called before each one, so a cancel takes effect within one
 * METIS call on at most the whole graph's top separator or one leaf.
 *
 * Measured on the bars of bench/ (bench/README.md): at 1M vertices one METIS_NodeND call
 * takes 10-17 s; this one about as long in calls of at most 1.3-2.2 s, and its factor needs
 * 9 % fewer flops (METIS's own top separators, with leaves of 32k nodes ordered better than
 * NodeND's deeper levels). A graph of at most leaf_max nodes is one METIS_NodeND call: the
 * METIS ordering itself.
 *
 * Ordering on the 1-ring graph (the Laplacian's pattern, 3 times fewer edges) instead was
 * measured and rejected: its separators do not separate the 2-ring graph, and the factor of
 * L^2 came out 7 times (100k) and 18 times (1M) bigger than METIS's.
 *
 * Deterministic: METIS restarts its random number generator from the same state in every call, and
 * the recursion runs on the calling thread in a fixed order.
 */
#include "solver.h"

#include <stdlib.h>

typedef struct Dissect {
  cholmod_common *cc;
  ElProgress *progress;
  double within_lo, within_hi; /* the part of the ordering stage this ordering covers */
  SuiteSparse_long n_total, placed, leaf_max;
  int cancelled, failed;
} Dissect;

static int dissect_tick(Dissect *w)
{
  const double within = w->within_lo + (w->within_hi - w->within_lo) * (double)w->placed /
                                           (double)(w->n_total > 0 ? w->n_total : 1);
  if (el_progress(w->progress, EL_STAGE_ORDERING, within)) {
    w->cancelled = 1;
  }
  return w->cancelled;
}

/* A leaf: METIS_NodeND of G (full pattern, no diagonal), written as global ids. */
static void dissect_leaf(Dissect *w,
                         cholmod_sparse *G,
                         const SuiteSparse_long *ids,
                         SuiteSparse_long *out)
{
  const SuiteSparse_long n = (SuiteSparse_long)G->ncol;
  SuiteSparse_long *p = malloc(sizeof(SuiteSparse_long) * (size_t)(n > 0 ? n : 1));
  if (p == NULL) {
    w->cc->status = CHOLMOD_OUT_OF_MEMORY;
    w->failed = 1;
    return;
  }
  G->stype = 1; /* its upper part: cholmod_l_metis orders A, not A A^T */
  const int ok = cholmod_l_metis(G, NULL, 0, 0, p, w->cc);
  G->stype = 0;
  if (!ok) {
    w->failed = 1;
  }
  else {
    for (SuiteSparse_long k = 0; k < n; k++) {
      out[k] = ids[p[k]];
    }
    w->placed += n;
  }
  free(p);
}

/* Orders the nodes of G (full symmetric pattern without diagonal, stype 0; ids: their
 * global numbers) into out[0 .. n). */
static void dissect_node(Dissect *w,
                         cholmod_sparse *G,
                         const SuiteSparse_long *ids,
                         SuiteSparse_long *out)
{
  if (dissect_tick(w)) {
    return;
  }
  const SuiteSparse_long n = (SuiteSparse_long)G->ncol;
  if (n <= w->leaf_max) {
    dissect_leaf(w, G, ids, out);
    return;
  }
  SuiteSparse_long *part = malloc(sizeof(SuiteSparse_long) * (size_t)n);
  SuiteSparse_long *loc = malloc(sizeof(SuiteSparse_long) * (size_t)n);
  SuiteSparse_long *sub_ids = malloc(sizeof(SuiteSparse_long) * (size_t)n);
  if (part == NULL || loc == NULL || sub_ids == NULL) {
    free(part);
    free(loc);
    free(sub_ids);
    w->cc->status = CHOLMOD_OUT_OF_MEMORY;
    w->failed = 1;
    return;
  }
  const SuiteSparse_long sep = cholmod_l_metis_bisector(G, NULL, NULL, part, w->cc);
  SuiteSparse_long count[3] = {0, 0, 0};
  if (sep >= 0) {
    for (SuiteSparse_long k = 0; k < n; k++) {
      count[part[k]]++;
    }
  }
  if (sep < 0 || count[0] == 0 || count[1] == 0) {
    /* no separator (failed, or the graph does not split): order it whole */
    free(part);
    free(loc);
    free(sub_ids);
    if (sep < 0) {
      w->failed = 1;
      return;
    }
    dissect_leaf(w, G, ids, out);
    return;
  }
  SuiteSparse_long pos = 0;
  for (int side = 0; side < 2 && !w->failed && !w->cancelled; side++) {
    SuiteSparse_long m = 0;
    for (SuiteSparse_long k = 0; k < n; k++) {
      if (part[k] == side) {
        loc[m] = k;
        sub_ids[m] = ids[k];
        m++;
      }
    }
    cholmod_sparse *S = cholmod_l_submatrix(G, loc, m, loc, m, 0, 1, w->cc);
    if (S == NULL) {
      w->failed = 1;
      break;
    }
    dissect_node(w, S, sub_ids, out + pos);
    cholmod_l_free_sparse(&S, w->cc);
    pos += m;
  }
  if (!w->failed && !w->cancelled) {
    for (SuiteSparse_long k = 0; k < n; k++) {
      if (part[k] == 2) {
        out[pos++] = ids[k];
      }
    }
    w->placed += count[2];
  }
  free(part);
  free(loc);
  free(sub_ids);
}

int el_dissect_order(const cholmod_sparse *M,
                     SuiteSparse_long leaf_max,
                     ElProgress *progress,
                     double within_lo,
                     double within_hi,
                     SuiteSparse_long *perm,
                     int *r_cancelled,
                     cholmod_common *cc)
{
  *r_cancelled = 0;
  const SuiteSparse_long n = (SuiteSparse_long)M->ncol;
  Dissect w = {cc, progress, within_lo, within_hi, n, 0, leaf_max > 0 ? leaf_max : 1, 0, 0};
  /* the full pattern without diagonal of the upper triangle (what the solver factors) */
  cholmod_sparse upper = *M;
  upper.stype = 1;
  cholmod_sparse *G = cholmod_l_copy(&upper, 0, -1, cc);
  SuiteSparse_long *ids = malloc(sizeof(SuiteSparse_long) * (size_t)(n > 0 ? n : 1));
  if (G == NULL || ids == NULL) {
    cholmod_l_free_sparse(&G, cc);
    free(ids);
    if (cc->status == CHOLMOD_OK) {
      cc->status = CHOLMOD_OUT_OF_MEMORY;
    }
    return 0;
  }
  for (SuiteSparse_long k = 0; k < n; k++) {
    ids[k] = k;
  }
  dissect_node(&w, G, ids, perm);
  cholmod_l_free_sparse(&G, cc);
  free(ids);
  *r_cancelled = w.cancelled;
  return !w.failed && !w.cancelled;
}
