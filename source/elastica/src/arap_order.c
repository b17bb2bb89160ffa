/*
 * arap_order.c - the vertex order of ARAP's local step, for memory locality.
 *
 * The local step (arap.c) visits every vertex and reads its neighbours' positions, rest
 * positions and (SR-ARAP, and the right-hand side) rotations: 3 + 3 + 9 doubles a neighbour.
 * In a mesh whose numbering keeps neighbours close (a generated grid, most modelled meshes)
 * those reads hit the cache; in one whose numbering does not (a subdivided or decimated scan,
 * whose new vertices are appended in face order) nearly every neighbour is a cache miss. The
 * 104k-vertex armadillo subdivided from the 26k one spent 20 ms of a 58 ms iteration in the
 * rotation fit and 10 ms in the right-hand side; renumbered breadth-first, 13 and 3 ms
 * (bench/README.md).
 *
 * So at bind the local step gets its own numbering, the slots: a breadth-first order of the
 * mesh graph from a pseudo-peripheral vertex of each component (George and Liu's start: the
 * last vertex reached from the component's first vertex), in which a vertex's neighbours lie
 * within about one front (about the square root of the component's size) of it. It is kept
 * only if it brings at least half of the edges that are far apart in the mesh's own order
 * (EL_ORDER_WINDOW) close; otherwise the local step keeps the vertex order and nothing here is
 * allocated. With the slots, W, the rest positions, the rotations and the correction are
 * stored by slot; each local step gathers the iterate's positions by slot (one pass, as the
 * scatter to vertex order it replaces) and the global step reads the correction through
 * unknown_slot. DEND keeps the vertex order (its corner fit reads the triangles).
 */
#include "solver.h"

#include <stdlib.h>
#include <string.h>

/* Two vertices count as far apart when their numbers differ by more than this: 4096 vertices
 * are 96 KB of positions and 288 KB of rotations, about what a core's cache keeps close. */
#define EL_ORDER_WINDOW 4096

void el_arap_order_free(ElArap *ar, cholmod_common *cc)
{
  free(ar->order);
  free(ar->unknown_slot);
  free(ar->rest_l);
  free(ar->X_l);
  if (ar->Wl != NULL) {
    cholmod_l_free_sparse(&ar->Wl, cc);
  }
  ar->order = ar->unknown_slot = NULL;
  ar->rest_l = ar->X_l = NULL;
  ar->order_bytes = 0;
}

/* Breadth-first order of the component of `start` into order[*r_len ...], marking seen; the
 * neighbours in W's column order. Returns the last vertex reached. */
static int breadth_first(
    const cholmod_sparse *W, int start, int *order, int *r_len, unsigned char *seen)
{
  const SuiteSparse_long *Wp = W->p, *Wi = W->i;
  int head = *r_len, tail = *r_len;
  order[tail++] = start;
  seen[start] = 1;
  while (head < tail) {
    const int v = order[head++];
    for (SuiteSparse_long q = Wp[v]; q < Wp[v + 1]; q++) {
      const int j = (int)Wi[q];
      if (!seen[j]) {
        seen[j] = 1;
        order[tail++] = j;
      }
    }
  }
  *r_len = tail;
  return order[tail - 1];
}

/* Edges (off-diagonal entries of W) whose ends' numbers under num differ by more than
 * EL_ORDER_WINDOW; num NULL: the vertex numbers themselves. */
static size_t far_edges(const cholmod_sparse *W, const int *num)
{
  const SuiteSparse_long *Wp = W->p, *Wi = W->i;
  const long nv = (long)W->ncol;
  size_t far = 0;
  for (long v = 0; v < nv; v++) {
    const long a = num ? num[v] : v;
    for (SuiteSparse_long q = Wp[v]; q < Wp[v + 1]; q++) {
      const long b = num ? num[Wi[q]] : (long)Wi[q];
      far += (a - b > EL_ORDER_WINDOW || b - a > EL_ORDER_WINDOW);
    }
  }
  return far;
}

/* Wl = W with rows and columns renumbered by slot (column k: vertex order[k]). */
static cholmod_sparse *renumbered(const cholmod_sparse *W,
                                  const int *order,
                                  const int *slot,
                                  cholmod_common *cc)
{
  const SuiteSparse_long *Wp = W->p, *Wi = W->i;
  const double *Wx = W->x;
  const size_t nv = W->ncol, nnz = (size_t)Wp[nv];
  cholmod_sparse *Wl = cholmod_l_allocate_sparse(nv, nv, nnz, 0, 1, 0, CHOLMOD_REAL, cc);
  if (Wl == NULL) {
    return NULL;
  }
  SuiteSparse_long *Lp = Wl->p, *Li = Wl->i;
  double *Lx = Wl->x;
  SuiteSparse_long nz = 0;
  for (size_t k = 0; k < nv; k++) {
    const int v = order[k];
    Lp[k] = nz;
    for (SuiteSparse_long q = Wp[v]; q < Wp[v + 1]; q++) {
      Li[nz] = slot[Wi[q]];
      Lx[nz++] = Wx[q];
    }
  }
  Lp[nv] = nz;
  return Wl;
}

ElStatus el_arap_order_setup(ElArap *ar,
                             const ElPartition *part,
                             int soft,
                             const double *rest,
                             cholmod_common *cc,
                             ElError *err)
{
  const cholmod_sparse *W = ar->W;
  const int nv = (int)W->ncol;
  const int n = soft ? part->num_active : part->num_free;
  const int *unknown_verts = soft ? part->active_verts : part->free_verts;
  int *order = malloc(sizeof(int) * (size_t)(nv > 0 ? nv : 1));
  int *slot = malloc(sizeof(int) * (size_t)(nv > 0 ? nv : 1));
  unsigned char *seen = calloc((size_t)(nv > 0 ? nv : 1), 1);
  ElStatus st = EL_OK;
  if (order == NULL || slot == NULL || seen == NULL) {
    st = el_error_set(err, EL_ERR_NO_MEMORY, "out of memory ordering the ARAP vertices");
    goto done;
  }
  /* per component: a first sweep from its lowest vertex finds the far end, a second sweep
   * from there is the order (the first sweep's entries are overwritten) */
  int len = 0;
  for (int v = 0; v < nv; v++) {
    if (seen[v]) {
      continue;
    }
    const int first = len;
    const int far_end = breadth_first(W, v, order, &len, seen);
    for (int k = first; k < len; k++) {
      seen[order[k]] = 0;
    }
    len = first;
    breadth_first(W, far_end, order, &len, seen);
  }
  for (int k = 0; k < nv; k++) {
    slot[order[k]] = k;
  }
  const size_t far_vertex = far_edges(W, NULL), far_slot = far_edges(W, slot);
  if (!(2 * far_slot < far_vertex)) {
    goto done; /* the mesh's own order is about as local: keep it */
  }
  ar->Wl = renumbered(W, order, slot, cc);
  ar->rest_l = malloc(sizeof(double) * 3 * (size_t)nv);
  ar->X_l = malloc(sizeof(double) * 3 * (size_t)nv);
  ar->unknown_slot = malloc(sizeof(int) * (size_t)(n > 0 ? n : 1));
  if (ar->Wl == NULL || ar->rest_l == NULL || ar->X_l == NULL || ar->unknown_slot == NULL) {
    st = el_error_set(err, EL_ERR_NO_MEMORY, "out of memory ordering the ARAP vertices");
    goto done;
  }
  for (int k = 0; k < nv; k++) {
    memcpy(ar->rest_l + 3 * (size_t)k, rest + 3 * (size_t)order[k], sizeof(double) * 3);
  }
  for (int i = 0; i < n; i++) {
    ar->unknown_slot[i] = slot[unknown_verts[i]];
  }
  ar->order = order;
  order = NULL;
  ar->order_bytes = (sizeof(int) + 6 * sizeof(double)) * (size_t)nv + sizeof(int) * (size_t)n +
                    sizeof(SuiteSparse_long) * ((size_t)nv + 1) +
                    (sizeof(SuiteSparse_long) + sizeof(double)) * (size_t)ar->Wl->nzmax;

done:
  free(order);
  free(slot);
  free(seen);
  if (st != EL_OK) {
    el_arap_order_free(ar, cc);
  }
  return st;
}

typedef struct GatherCtx {
  const ElArap *ar;
  const double *src;
  size_t n;
} GatherCtx;

static void gather_all_range(void *ctx, long lo, long hi)
{
  const GatherCtx *cx = ctx;
  const int *order = cx->ar->order;
  double *X = cx->ar->X_l;
  for (long k = lo; k < hi; k++) {
    memcpy(X + 3 * (size_t)k, cx->src + 3 * (size_t)order[k], sizeof(double) * 3);
  }
}

void el_arap_gather_all(ElArap *ar, const ElThreads *threads, const double *X, int num_verts)
{
  GatherCtx cx = {ar, X, 0};
  el_parallel_range(threads, num_verts, gather_all_range, &cx);
}

static void gather_unknowns_range(void *ctx, long lo, long hi)
{
  const GatherCtx *cx = ctx;
  const int *us = cx->ar->unknown_slot;
  const double *rest = cx->ar->rest_l, *x = cx->src;
  double *X = cx->ar->X_l;
  const size_t n = cx->n;
  for (long i = lo; i < hi; i++) {
    const size_t s = 3 * (size_t)us[i];
    for (size_t k = 0; k < 3; k++) {
      X[s + k] = rest[s + k] + x[k * n + (size_t)i];
    }
  }
}

void el_arap_gather_unknowns(ElArap *ar, const ElThreads *threads, const double *x, int n)
{
  GatherCtx cx = {ar, x, (size_t)n};
  el_parallel_range(threads, n, gather_unknowns_range, &cx);
}
