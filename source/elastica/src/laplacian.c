/*
 * laplacian.c - the six Laplacian discretizations of docs/method.md (thesis eqs. (42)-(48)).
 *
 * Convention (elastica.h): L_ij is the edge weight of the discretization, L_ii is minus
 * the sum of the off-diagonal entries of row i, so every row sums to zero (L * 1 = 0).
 * The output is an n x n cholmod_sparse (real, packed, sorted, stype 0), assembled in place
 * (see Assembly below: the values of a triplet assembly, duplicates summed in order). Rows and
 * columns of loose vertices (in no used triangle) are empty; unused triangles (a repeated index or
 * a zero-length edge, topology.c) are skipped, so the zero-length guards below are only a second
 * line.
 *
 *   CONSTANT        L_ij = 1 for every unique edge, L_ii = -deg(i)            (42)
 *   UMBRELLA        L_ij = 1 / deg(i), L_ii = -1                               (44)
 *   FUJIWARA        L_ij = 2 / (E_i |e_ij|), E_i = sum_j |e_ij|                (43)
 *   COTAN           L_ij = sum over the triangles containing edge ij of cot of the angle
 *                   opposite the edge (boundary edge: one angle, non-manifold: all) (48)
 *   COTAN_VORONOI   row i of COTAN divided by 2 A_i, A_i the mixed Voronoi area, so that
 *                   (L X)_i = -2 H_i n_i (Meyer et al. 2003)                   (45-46)
 *   MEAN_VALUE      L_ij = sum over the triangles at v_i containing edge ij of
 *                   tan(theta/2) / |e_ij|, theta the angle at v_i of that triangle, with
 *                   tan(theta/2) = |a x b| / (|a||b| + a.b) (stable form)      (47)
 * COTAN and CONSTANT are symmetric; the others are not in general.
 *
 * Guards (all weights are finite for any finite input):
 *   - the mesh has a triangle of non-zero area (el_topology_build returns
 *     EL_ERR_DEGENERATE otherwise, via el_mesh_check_area);
 *   - cotangents come from el_cot: clamped to +-EL_COT_MAX, 0 at a zero-length edge;
 *   - zero-length edges: every edge length used as a divisor (FUJIWARA, MEAN_VALUE) is
 *     floored at EDGE_FLOOR times the longest edge at the vertex (FUJIWARA) or of the
 *     corner (MEAN_VALUE), a local floor that no other part of the mesh and no change of
 *     units moves (used triangles have no edge that short, topology.c); E_i is the sum of
 *     floored lengths. A mean-value corner with a zero-length edge has no defined angle and
 *     contributes 0; an angle of pi gives tan(theta/2) clamped to EL_COT_MAX;
 *   - the mixed areas are floored (el_mixed_area, EL_AREA_FLOOR times the area of the
 *     vertex's largest triangle).
 */
#include "internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define EDGE_FLOOR 1.0e-6

/* L is assembled in place: its pattern (every vertex's sorted neighbours, and the vertex
 * itself if it is in a used triangle) is laid out first, each weight is added at its
 * position (binary search in the column), and the positions no weight reached are removed
 * at the end. The sums are made in the order of the calls to put, as CHOLMOD's
 * cholmod_l_triplet_to_sparse sums the duplicates of a triplet list in list order, so the
 * values are the bits of that assembly, without its list of 6 entries per triangle and its
 * two sorting passes (at 1M vertices: 300 MB and 2.4 s, against 0.7 s here). */
typedef struct Assembly {
  cholmod_sparse *L;
  unsigned char *touched; /* per stored position: a weight was added there */
  double *diag;           /* accumulates -sum_j L_ij per row */
} Assembly;

static void put(Assembly *a, int i, int j, double w)
{
  const SuiteSparse_long *Lp = a->L->p, *Li = a->L->i;
  const SuiteSparse_long q = el_sorted_find(Li, Lp[j], Lp[j + 1], i);
  if (q < 0) {
    return; /* not reached: the two vertices of a weight share a triangle */
  }
  double *Lx = a->L->x;
  Lx[q] += w;
  a->touched[q] = 1;
  a->diag[i] -= w;
}

/* The pattern of L (see above) into a->L, values 0. */
static void lay_out(const ElTopology *topo, Assembly *a)
{
  SuiteSparse_long *Lp = a->L->p, *Li = a->L->i;
  SuiteSparse_long q = 0;
  for (int j = 0; j < topo->num_verts; j++) {
    Lp[j] = q;
    int self = topo->component[j] >= 0;
    for (int p = topo->vert_adj_start[j]; p < topo->vert_adj_start[j + 1]; p++) {
      const int i = topo->vert_adj[p];
      if (self && i > j) {
        Li[q++] = j;
        self = 0;
      }
      Li[q++] = i;
    }
    if (self) {
      Li[q++] = j;
    }
  }
  Lp[topo->num_verts] = q;
}

/* Sets the diagonal and keeps only the positions that were reached. */
static void finish(const ElTopology *topo, Assembly *a)
{
  SuiteSparse_long *Lp = a->L->p, *Li = a->L->i;
  double *Lx = a->L->x;
  SuiteSparse_long out = 0, start = 0;
  for (int j = 0; j < topo->num_verts; j++) {
    const SuiteSparse_long end = Lp[j + 1];
    for (SuiteSparse_long q = start; q < end; q++) {
      const int diagonal = Li[q] == j;
      if (diagonal) {
        Lx[q] = a->diag[j];
      }
      if (diagonal || a->touched[q]) {
        Li[out] = Li[q];
        Lx[out] = Lx[q];
        out++;
      }
    }
    start = end;
    Lp[j + 1] = out;
  }
  Lp[0] = 0;
}

static void graph_weights(const ElTopology *topo, const double *co, ElLaplacian type, Assembly *a)
{
  for (int i = 0; i < topo->num_verts; i++) {
    const int begin = topo->vert_adj_start[i], end = topo->vert_adj_start[i + 1];
    const int deg = end - begin;
    if (deg == 0) {
      continue;
    }
    double e_sum = 0.0, len_floor = 0.0;
    if (type == EL_LAPLACIAN_FUJIWARA) {
      /* floor: EDGE_FLOOR x the longest edge at i (local: no other part of the mesh and no
       * unit changes it) */
      for (int p = begin; p < end; p++) {
        len_floor = fmax(len_floor, el_v3_dist(el_v3_at(co, i), el_v3_at(co, topo->vert_adj[p])));
      }
      len_floor *= EDGE_FLOOR;
      for (int p = begin; p < end; p++) {
        e_sum += fmax(el_v3_dist(el_v3_at(co, i), el_v3_at(co, topo->vert_adj[p])), len_floor);
      }
    }
    for (int p = begin; p < end; p++) {
      const int j = topo->vert_adj[p];
      double w;
      if (type == EL_LAPLACIAN_CONSTANT) {
        w = 1.0;
      }
      else if (type == EL_LAPLACIAN_UMBRELLA) {
        w = 1.0 / deg;
      }
      else { /* FUJIWARA */
        const double len = fmax(el_v3_dist(el_v3_at(co, i), el_v3_at(co, j)), len_floor);
        w = 2.0 / (e_sum * len);
      }
      put(a, i, j, w);
    }
  }
}

static void cotan_weights(const ElTopology *topo,
                          const double *co,
                          const double *area,
                          Assembly *a)
{
  for (int c = 0; c < 3 * topo->num_tris; c++) {
    /* The angle at the corner is opposite the edge (i, j). */
    ElCorner cn;
    if (!el_corner(topo, co, c, &cn)) {
      continue;
    }
    const int i = cn.i, j = cn.j;
    const double w = el_cot(cn.ea, cn.eb);
    if (area != NULL) {
      put(a, i, j, w / (2.0 * area[i]));
      put(a, j, i, w / (2.0 * area[j]));
    }
    else {
      put(a, i, j, w);
      put(a, j, i, w);
    }
  }
}

static void mean_value_weights(const ElTopology *topo, const double *co, Assembly *a)
{
  for (int c = 0; c < 3 * topo->num_tris; c++) {
    /* v_i is the corner's vertex, j and l the other two */
    ElCorner cn;
    if (!el_corner(topo, co, c, &cn)) {
      continue;
    }
    const int i = cn.o, j = cn.i, l = cn.j;
    const double *e1 = cn.ea, *e2 = cn.eb;
    const double n1 = el_v3_norm(e1), n2 = el_v3_norm(e2);
    const double cr = el_v3_cross_norm(e1, e2);
    const double den = n1 * n2 + el_v3_dot(e1, e2);
    double tan_half;
    if (n1 == 0.0 || n2 == 0.0) {
      tan_half = 0.0;
    }
    else if (den > 0.0 && cr < EL_COT_MAX * den) {
      tan_half = cr / den;
    }
    else {
      tan_half = EL_COT_MAX;
    }
    const double len_floor = EDGE_FLOOR * fmax(n1, n2); /* local, as for Fujiwara */
    put(a, i, j, tan_half / fmax(n1, len_floor));
    put(a, i, l, tan_half / fmax(n2, len_floor));
  }
}

cholmod_sparse *el_build_laplacian(
    const ElTopology *topo, const double *co, ElLaplacian type, cholmod_common *cc, ElError *err)
{
  if (topo == NULL || co == NULL || cc == NULL) {
    el_error_set(err,
                 EL_ERR_INVALID_ARGUMENT,
                 "internal error: el_build_laplacian called with a NULL argument");
    return NULL;
  }
  if ((int)type < 0 || (int)type >= EL_LAPLACIAN_COUNT) {
    el_error_set(err,
                 EL_ERR_INVALID_ARGUMENT,
                 "unknown Laplacian type %d; use a value from 0 to %d",
                 (int)type,
                 EL_LAPLACIAN_COUNT - 1);
    return NULL;
  }
  /* el_topology_build has checked that a triangle of non-zero area exists */
  const int nv = topo->num_verts;
  const size_t nnz_max = (size_t)topo->vert_adj_start[nv] + (size_t)nv;

  Assembly a;
  a.diag = calloc((size_t)nv, sizeof(double));
  a.touched = calloc(nnz_max > 0 ? nnz_max : 1, 1);
  double *area = NULL;
  if (type == EL_LAPLACIAN_COTAN_VORONOI) {
    area = malloc((size_t)nv * sizeof(double));
  }
  if (a.diag == NULL || a.touched == NULL ||
      (type == EL_LAPLACIAN_COTAN_VORONOI && area == NULL)) {
    free(a.diag);
    free(a.touched);
    free(area);
    el_error_set(err,
                 EL_ERR_NO_MEMORY,
                 "out of memory building the Laplacian (%zu bytes of work arrays)",
                 2 * (size_t)nv * sizeof(double) + nnz_max);
    return NULL;
  }
  a.L = cholmod_l_allocate_sparse((size_t)nv, (size_t)nv, nnz_max, 1, 1, 0, CHOLMOD_REAL, cc);
  if (a.L == NULL) {
    free(a.diag);
    free(a.touched);
    free(area);
    el_cholmod_error(cc, err, "allocating the Laplacian");
    return NULL;
  }
  el_advise_huge_pages(a.L->i, sizeof(SuiteSparse_long) * nnz_max);
  el_advise_huge_pages(a.L->x, sizeof(double) * nnz_max);
  lay_out(topo, &a);
  memset(a.L->x, 0, sizeof(double) * nnz_max);

  switch (type) {
    case EL_LAPLACIAN_CONSTANT:
    case EL_LAPLACIAN_UMBRELLA:
    case EL_LAPLACIAN_FUJIWARA:
      graph_weights(topo, co, type, &a);
      break;
    case EL_LAPLACIAN_COTAN:
      cotan_weights(topo, co, NULL, &a);
      break;
    case EL_LAPLACIAN_COTAN_VORONOI:
      el_mixed_area(topo, co, area);
      cotan_weights(topo, co, area, &a);
      break;
    case EL_LAPLACIAN_MEAN_VALUE:
      mean_value_weights(topo, co, &a);
      break;
  }
  finish(topo, &a);
  free(a.diag);
  free(a.touched);
  free(area);
  cholmod_sparse *L = a.L;
  el_error_clear(err);
  return L;
}
