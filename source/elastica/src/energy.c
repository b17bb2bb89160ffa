/*
 * energy.c - energy operators A built from the Laplacian.
 *
 * From elastica.h, with L the chosen Laplacian (L * 1 = 0, so A * 1 = 0 for all):
 *   MEMBRANE          A = -L
 *   BENDING           A = L * L
 *   COMBINED          A = -k_s L + k_b L * L          (k_s = params->stretch, k_b = bend)
 *   TOTAL_CURVATURE   A = L * L - 2 Gs L,  Gs = diag(s_i G_i),
 *                     G_i = max(H_i^2 - K_i, 0) of the rest mesh (curvature.c),
 *                     s_i = L_ii / Lvor_ii, Lvor the cotangent/Voronoi Laplacian
 *                     (s_i = 1 if either diagonal is 0; s_i = 1 when L is Lvor).
 * All results are real, packed, sorted, stype 0. Products use el_sparse_product (product.c:
 * the bits of cholmod_l_ssmult, sorted without its two transposes), sums cholmod_l_add, row
 * scaling cholmod_l_scale.
 */
#include "internal.h"

#include <math.h>
#include <stdlib.h>

/* C = alpha A + beta B. */
static cholmod_sparse *add_scaled(
    cholmod_sparse *A, cholmod_sparse *B, double alpha, double beta, cholmod_common *cc)
{
  double a[2] = {alpha, 0.0}, b[2] = {beta, 0.0};
  return cholmod_l_add(A, B, a, b, 1, 1, cc);
}

/* Gs L for TOTAL_CURVATURE, or NULL with err set. */
static cholmod_sparse *curvature_term(const ElTopology *topo,
                                      const double *co,
                                      ElLaplacian type,
                                      cholmod_sparse *L,
                                      cholmod_common *cc,
                                      ElError *err)
{
  const int nv = topo->num_verts;
  double *G = malloc((size_t)nv * sizeof(double));
  if (G == NULL) {
    el_error_set(err,
                 EL_ERR_NO_MEMORY,
                 "out of memory building the total curvature energy (%zu bytes)",
                 (size_t)nv * sizeof(double));
    return NULL;
  }
  if (el_build_curvature(topo, co, NULL, NULL, G, NULL, err) != EL_OK) {
    free(G);
    return NULL;
  }
  cholmod_dense *S = cholmod_l_allocate_dense((size_t)nv, 1, (size_t)nv, CHOLMOD_REAL, cc);
  cholmod_sparse *GL = cholmod_l_copy_sparse(L, cc);
  cholmod_sparse *Lvor = NULL;
  if (S == NULL || GL == NULL) {
    goto cholmod_fail;
  }
  if (type != EL_LAPLACIAN_COTAN_VORONOI) {
    Lvor = el_build_laplacian(topo, co, EL_LAPLACIAN_COTAN_VORONOI, cc, err);
    if (Lvor == NULL) {
      goto fail; /* err already set */
    }
  }
  double *s = S->x;
  for (int i = 0; i < nv; i++) {
    double scale = 1.0;
    if (Lvor != NULL) {
      const double li = el_csc_get(L, i, i), vi = el_csc_get(Lvor, i, i);
      if (li != 0.0 && vi != 0.0) {
        scale = li / vi;
      }
    }
    s[i] = scale * G[i];
  }
  if (!cholmod_l_scale(S, CHOLMOD_ROW, GL, cc)) {
    goto cholmod_fail;
  }
  free(G);
  cholmod_l_free_dense(&S, cc);
  cholmod_l_free_sparse(&Lvor, cc);
  return GL;

cholmod_fail:
  el_cholmod_error(cc, err, "building the total curvature energy");
fail:
  free(G);
  cholmod_l_free_dense(&S, cc);
  cholmod_l_free_sparse(&GL, cc);
  cholmod_l_free_sparse(&Lvor, cc);
  return NULL;
}

cholmod_sparse *el_energy_laplacian(const ElTopology *topo,
                                    const double *co,
                                    const ElParams *params,
                                    cholmod_common *cc,
                                    ElError *err)
{
  if (topo == NULL || co == NULL || params == NULL || cc == NULL) {
    el_error_set(err,
                 EL_ERR_INVALID_ARGUMENT,
                 "internal error: el_build_energy called with a NULL argument");
    return NULL;
  }
  if (el_validate_params(params, err) != EL_OK) {
    return NULL;
  }
  cholmod_sparse *L = el_build_laplacian(topo, co, params->laplacian, cc, err);
  if (L == NULL) {
    return NULL;
  }
  /* Exact zeros (the cotangent of a right angle, as on every grid primitive) are dropped
   * before the products: CHOLMOD orders and factors the pattern, so stored zeros would
   * only add fill (a 1 x 1 x 8.9 box bar: 32 % of L^2's stored entries, 30 % more factor).
   * Dropping only exact zeros leaves every value, and so every result, unchanged. */
  if (!cholmod_l_drop(0.0, L, cc)) {
    el_cholmod_error(cc, err, "building the energy operator");
    cholmod_l_free_sparse(&L, cc);
    return NULL;
  }
  return L;
}

cholmod_sparse *el_energy_from_laplacian(const ElTopology *topo,
                                         const double *co,
                                         const ElParams *params,
                                         cholmod_sparse *L,
                                         cholmod_common *cc,
                                         ElError *err)
{
  cholmod_sparse *A = NULL, *LL = NULL, *GL = NULL;
  const char *what = "building the energy operator";
  switch (params->energy) {
    case EL_ENERGY_MEMBRANE:
      A = add_scaled(L, L, -1.0, 0.0, cc);
      break;
    case EL_ENERGY_BENDING:
      A = el_sparse_product(L, L, cc);
      break;
    case EL_ENERGY_COMBINED:
      LL = el_sparse_product(L, L, cc);
      if (LL != NULL) {
        A = add_scaled(L, LL, -params->stretch, params->bend, cc);
      }
      break;
    case EL_ENERGY_TOTAL_CURVATURE:
      GL = curvature_term(topo, co, params->laplacian, L, cc, err);
      if (GL == NULL) {
        return NULL; /* err set */
      }
      LL = el_sparse_product(L, L, cc);
      if (LL != NULL) {
        A = add_scaled(LL, GL, 1.0, -2.0, cc);
      }
      break;
  }
  cholmod_l_free_sparse(&LL, cc);
  cholmod_l_free_sparse(&GL, cc);
  if (A == NULL || !cholmod_l_drop(0.0, A, cc)) {
    el_cholmod_error(cc, err, "%s", what);
    cholmod_l_free_sparse(&A, cc);
    return NULL;
  }
  el_error_clear(err);
  return A;
}

cholmod_sparse *el_build_energy(const ElTopology *topo,
                                const double *co,
                                const ElParams *params,
                                ElProgress *progress,
                                cholmod_sparse **r_L,
                                cholmod_common *cc,
                                ElError *err)
{
  cholmod_sparse *L = el_energy_laplacian(topo, co, params, cc, err);
  if (L == NULL) {
    return NULL;
  }
  if (el_progress(progress, EL_STAGE_OPERATORS, 0.25)) {
    cholmod_l_free_sparse(&L, cc);
    el_progress_cancelled(err, EL_STAGE_OPERATORS);
    return NULL;
  }
  cholmod_sparse *A = el_energy_from_laplacian(topo, co, params, L, cc, err);
  if (A != NULL && r_L != NULL) {
    *r_L = L;
  }
  else {
    cholmod_l_free_sparse(&L, cc);
  }
  return A;
}

int el_sparse_is_symmetric(const cholmod_sparse *A, cholmod_common *cc)
{
  if (A == NULL || A->nrow != A->ncol) {
    return 0;
  }
  if (A->stype != 0) {
    return 1; /* symmetric storage */
  }
  cholmod_sparse *Am = (cholmod_sparse *)A; /* CHOLMOD's API is not const-correct */
  /* Fast path, without a transpose (at 1M vertices one of 12M entries and 190 MB): when
   * the pattern is symmetric, every stored (i, j) below the diagonal has its (j, i), found
   * by a binary search in the sorted column i, and the largest |A_ij - A_ji| over them is
   * the largest entry of A - A^T. A missing mirror entry falls through to A - A^T. */
  if (A->packed && A->sorted) {
    const SuiteSparse_long n = (SuiteSparse_long)A->ncol;
    const SuiteSparse_long *Ap = A->p, *Ai = A->i;
    const double *Ax = A->x;
    int same_pattern = 1;
    double amax = 0.0, dmax = 0.0;
    for (SuiteSparse_long j = 0; j < n && same_pattern; j++) {
      for (SuiteSparse_long k = Ap[j]; k < Ap[j + 1]; k++) {
        const SuiteSparse_long i = Ai[k];
        amax = fmax(amax, fabs(Ax[k]));
        if (i <= j) {
          continue;
        }
        const SuiteSparse_long m = el_sorted_find(Ai, Ap[i], Ap[i + 1], j);
        if (m < 0) {
          same_pattern = 0;
          break;
        }
        dmax = fmax(dmax, fabs(Ax[k] - Ax[m]));
      }
    }
    /* every (i, j) above the diagonal is then the mirror of one below, when the counts agree */
    SuiteSparse_long lower = 0, upper = 0;
    for (SuiteSparse_long j = 0; j < n && same_pattern; j++) {
      for (SuiteSparse_long k = Ap[j]; k < Ap[j + 1]; k++) {
        lower += Ai[k] > j;
        upper += Ai[k] < j;
      }
    }
    if (same_pattern && lower == upper) {
      return dmax <= 1.0e-12 * amax;
    }
  }
  cholmod_sparse *AT = cholmod_l_transpose(Am, 1, cc);
  if (AT == NULL) {
    return 0;
  }
  cholmod_sparse *D = add_scaled(Am, AT, 1.0, -1.0, cc);
  cholmod_l_free_sparse(&AT, cc);
  if (D == NULL) {
    return 0;
  }
  const SuiteSparse_long *Ap = A->p;
  const double *Ax = A->x, *Dx = D->x;
  const SuiteSparse_long *Dp = D->p;
  double amax = 0.0, dmax = 0.0;
  for (SuiteSparse_long k = 0; k < Ap[A->ncol]; k++) {
    amax = fmax(amax, fabs(Ax[k]));
  }
  for (SuiteSparse_long k = 0; k < Dp[D->ncol]; k++) {
    dmax = fmax(dmax, fabs(Dx[k]));
  }
  cholmod_l_free_sparse(&D, cc);
  return dmax <= 1.0e-12 * amax;
}
