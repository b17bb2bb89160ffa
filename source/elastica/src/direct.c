/*
 * direct.c - the direct solver: factor the system matrix once at bind, solve per deform
 * without allocating.
 *
 * Symmetric matrix: CHOLMOD LL^T (supernodal when worthwhile; el_cholmod_start picks the
 * settings) of the upper triangle (stype = 1 view of the stored full matrix; CHOLMOD
 * ignores the lower entries). If CHOLMOD reports the matrix not positive definite (an
 * obtuse cotangent membrane can be indefinite) the same matrix goes to UMFPACK.
 * Unsymmetric matrix: UMFPACK LU (umfpack_dl_symbolic + umfpack_dl_numeric).
 *
 * Singularity: CHOLMOD's rcond estimate (min/max diagonal of L, squared) or UMFPACK's
 * status UMFPACK_WARNING_singular_matrix / its rcond estimate below EL_DIRECT_RCOND_MIN
 * -> EL_ERR_SINGULAR. Out of memory -> EL_ERR_NO_MEMORY with the size CHOLMOD/UMFPACK
 * estimated; the caller (bind.c) may then fall back to the iterative solver.
 *
 * Ordering: the CHOLMOD analysis is run once per fill-reducing ordering tried (AMD on
 * systems up to EL_AMD_MAX_UNKNOWNS unknowns, then the nested dissection of dissect.c where
 * CHOLMOD was built with METIS, as Debian's is; an ordering it lacks reports
 * CHOLMOD_NOT_INSTALLED and is skipped) and the symbolic factor with the fewest predicted
 * nonzeros is kept (ties: the earlier one), reported in ElDirect.orderings. The orderings
 * are deterministic (METIS starts its random numbers at a fixed value), so the choice is
 * the same on every machine. Progress (stage ORDERING) is reported between the orderings
 * and between the dissection's METIS calls.
 *
 * Solves: the three coordinates at once (n x 3 dense right-hand side): with a supernodal
 * factor by supernodal.c's plain loops (workspaces allocated here), otherwise by
 * cholmod_l_solve2 and the X/Y/E workspaces allocated by the warm-up solve done here, so
 * later solves allocate nothing; UMFPACK solves one column at a time with umfpack_dl_wsolve
 * and the preallocated Wi (n) and W (5 n, iterative refinement) arrays.
 */
#include "solver.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Below this reciprocal condition estimate the factorization is reported singular. */
#define EL_DIRECT_RCOND_MIN 1.0e-14

void el_direct_free(ElDirect *d, cholmod_common *cc)
{
  if (d == NULL) {
    return;
  }
  if (d->L) {
    cholmod_l_free_factor(&d->L, cc);
  }
  if (d->B) {
    cholmod_l_free_dense(&d->B, cc);
  }
  if (d->X) {
    cholmod_l_free_dense(&d->X, cc);
  }
  if (d->Y) {
    cholmod_l_free_dense(&d->Y, cc);
  }
  if (d->E) {
    cholmod_l_free_dense(&d->E, cc);
  }
  if (d->numeric) {
    umfpack_dl_free_numeric(&d->numeric);
  }
  el_supernodal_free(&d->super);
  free(d->Wi);
  free(d->W);
  memset(d, 0, sizeof(*d));
}

/* ---- CHOLMOD -------------------------------------------------------------------------- */

/* The orderings tried (EL_ORDERING_*; bench/README.md has the measurements):
 *  - AMD (CHOLMOD's analysis with AMD), on systems of at most EL_AMD_MAX_UNKNOWNS unknowns
 *    (and on any system where the dissection could not run: a CHOLMOD without METIS).
 *    Above that it was never the smaller factor on the bars of bench/ (1.3 times the
 *    dissection's nonzeros at 100k vertices, 1.5 times at 1M, the gap growing with the
 *    size), and its one call (2.7 s at 1M) would hold a cancel for longer than 2 s;
 *  - nested dissection (dissect.c) where CHOLMOD has METIS (Debian's has): reported as METIS
 *    when the system has at most EL_DISSECT_LEAF unknowns (then it is one METIS_NodeND call),
 *    as DISSECT above. Its permutation goes to cholmod_l_analyze_p (ordering GIVEN, one
 *    method: CHOLMOD tries nothing else; it postorders the elimination tree as usual).
 * The symbolic factor with the fewest predicted nonzeros is kept (ties: the earlier one). */
#define EL_AMD_MAX_UNKNOWNS 300000
#define EL_DISSECT_LEAF 32768

static cholmod_factor *analyze_amd(cholmod_sparse *view, cholmod_common *cc)
{
  cc->nmethods = 1;
  cc->method[0].ordering = CHOLMOD_AMD;
  return cholmod_l_analyze(view, cc);
}

/* NULL with cc->status on failure or cancel (*r_cancelled). */
static cholmod_factor *analyze_dissect(cholmod_sparse *view,
                                       ElProgress *progress,
                                       double within_lo,
                                       cholmod_common *cc,
                                       int *r_cancelled)
{
  const size_t n = view->ncol;
  SuiteSparse_long *perm = malloc(sizeof(SuiteSparse_long) * (n > 0 ? n : 1));
  if (perm == NULL) {
    cc->status = CHOLMOD_OUT_OF_MEMORY;
    return NULL;
  }
  cholmod_factor *L = NULL;
  if (el_dissect_order(view, EL_DISSECT_LEAF, progress, within_lo, 0.95, perm, r_cancelled, cc)) {
    cc->nmethods = 1;
    cc->method[0].ordering = CHOLMOD_GIVEN;
    L = cholmod_l_analyze_p(view, perm, NULL, 0, cc);
  }
  free(perm);
  return L;
}

/* d->L = the symbolic factor of the best ordering; NULL with cc->status on failure (or
 * cancel: *r_cancelled). */
static void direct_analyze(
    ElDirect *d, cholmod_sparse *view, ElProgress *progress, cholmod_common *cc, int *r_cancelled)
{
  *r_cancelled = 0;
  const int saved_nmethods = cc->nmethods, saved_ordering = cc->method[0].ordering;
  const int try_amd = d->n <= EL_AMD_MAX_UNKNOWNS;
  const double dissect_from = try_amd ? 0.2 : 0.0;
  double best_lnz = 0.0;
  int fatal_status = CHOLMOD_OK;
  d->num_orderings = 0;
  /* m = 0: AMD, 1: the dissection, 2: AMD after all, when the dissection failed (a CHOLMOD
   * without METIS) and AMD was not tried */
  for (int m = try_amd ? 0 : 1; m < 3 && !*r_cancelled; m++) {
    if (m == 2 && (try_amd || d->L != NULL || fatal_status != CHOLMOD_OK)) {
      break;
    }
    if (el_progress(progress, EL_STAGE_ORDERING, m == 1 ? dissect_from : (m == 0 ? 0.0 : 0.95))) {
      *r_cancelled = 1;
      break;
    }
    cc->status = CHOLMOD_OK;
    const double t0 = el_now_seconds();
    cholmod_factor *L = m != 1 ? analyze_amd(view, cc) :
                                 analyze_dissect(view, progress, dissect_from, cc, r_cancelled);
    const double seconds = el_now_seconds() - t0;
    if (L == NULL) {
      if (cc->status == CHOLMOD_OUT_OF_MEMORY) {
        fatal_status = cc->status;
      }
      continue; /* cancelled, not installed or failed */
    }
    const double lnz = cc->lnz;
    const int name = m != 1 ? EL_ORDERING_AMD :
                              (d->n <= EL_DISSECT_LEAF ? EL_ORDERING_METIS : EL_ORDERING_DISSECT);
    d->orderings_tried[d->num_orderings] = name;
    d->ordering_lnz[d->num_orderings] = lnz;
    d->ordering_seconds[d->num_orderings] = seconds;
    d->num_orderings++;
    if (d->L == NULL || lnz < best_lnz) {
      if (d->L != NULL) {
        cholmod_l_free_factor(&d->L, cc);
      }
      d->L = L;
      best_lnz = lnz;
      d->ordering_chosen = name;
    }
    else {
      cholmod_l_free_factor(&L, cc);
    }
  }
  cc->nmethods = saved_nmethods;
  cc->method[0].ordering = saved_ordering;
  if (*r_cancelled && d->L != NULL) {
    cholmod_l_free_factor(&d->L, cc);
  }
  if (d->L != NULL) {
    cc->status = CHOLMOD_OK;
    cc->lnz = best_lnz;
  }
  else if (fatal_status != CHOLMOD_OK) {
    cc->status = fatal_status;
  }
}

/* Work units per second of CHOLMOD's supernodal factorization for the ticker's estimate
 * (measured 1.6-5.4 G on the 100k bar and the armadillo, one thread, 2026-12-17). */
#define EL_FACTOR_RATE 3.0e9

/* The supernodal factorization's work: sum over its columns of the rows at and below the
 * diagonal, squared (proportional to the flops); 0 for a simplicial factor. */
static double factor_work(const cholmod_factor *L)
{
  if (L == NULL || !L->is_super) {
    return 0.0;
  }
  const SuiteSparse_long *Super = L->super, *Pi = L->pi;
  double work = 0.0;
  for (size_t k = 0; k < L->nsuper; k++) {
    const double nsrow = (double)(Pi[k + 1] - Pi[k]);
    for (SuiteSparse_long j = 0; j < Super[k + 1] - Super[k]; j++) {
      work += (nsrow - (double)j) * (nsrow - (double)j);
    }
  }
  return work;
}

static ElStatus direct_cholmod(ElDirect *d,
                               const cholmod_sparse *A,
                               ElProgress *progress,
                               cholmod_common *cc,
                               int *r_not_posdef,
                               ElError *err)
{
  *r_not_posdef = 0;
  cholmod_sparse view = *A;
  view.stype = 1; /* upper triangle of the symmetric matrix */
  int cancelled = 0;
  direct_analyze(d, &view, progress, cc, &cancelled);
  if (cancelled) {
    return el_progress_cancelled(err, EL_STAGE_ORDERING);
  }
  if (d->L == NULL) {
    return el_cholmod_error(cc, err, "analyzing the %lld x %lld system", d->n, d->n);
  }
  const double est_nnz = cc->lnz;
  if (el_progress(progress, EL_STAGE_FACTORIZATION, 0.0)) {
    cholmod_l_free_factor(&d->L, cc);
    return el_progress_cancelled(err, EL_STAGE_FACTORIZATION);
  }
  /* the numeric factor allocated here, not by cholmod_l_factorize (which reuses a numeric
   * factor of the same pattern), so that its memory gets huge pages before CHOLMOD first
   * writes it (hugepages.c: a third of the 1M factorization's time was page faults) */
  if (d->L->is_super && cholmod_l_change_factor(CHOLMOD_REAL, 1, 1, 1, 1, d->L, cc)) {
    el_advise_huge_pages(d->L->x, sizeof(double) * d->L->xsize);
  }
  /* the factorization reports nothing itself: the ticker moves the progress meanwhile,
   * expecting the supernodal factor's work (sum over its columns of the rows below, squared)
   * at EL_FACTOR_RATE */
  ElProgressTicker ticker;
  el_progress_ticker_start(
      &ticker, progress, EL_STAGE_FACTORIZATION, factor_work(d->L) / EL_FACTOR_RATE, 0.0);
  const int ok = cc->status >= CHOLMOD_OK && cholmod_l_factorize(&view, d->L, cc);
  const int cancel_asked = el_progress_ticker_stop(&ticker);
  if (!ok || cc->status < CHOLMOD_OK || cc->status == CHOLMOD_NOT_POSDEF) {
    *r_not_posdef = cc->status == CHOLMOD_NOT_POSDEF;
    cholmod_l_free_factor(&d->L, cc);
    return el_cholmod_error(cc,
                            err,
                            "factoring the %lld x %lld system (Cholesky factor of %.0f "
                            "nonzeros, %.1f MB)",
                            d->n,
                            d->n,
                            est_nnz,
                            est_nnz * sizeof(double) / 1.0e6);
  }
  /* a cancel asked for during the numeric factorization takes effect as soon as it ends */
  if (el_progress(progress, EL_STAGE_FACTORIZATION, 0.9) || cancel_asked) {
    cholmod_l_free_factor(&d->L, cc);
    return el_progress_cancelled(err, EL_STAGE_FACTORIZATION);
  }
  d->rcond = cholmod_l_rcond(d->L, cc);
  if (!(d->rcond >= EL_DIRECT_RCOND_MIN)) {
    const double rc = d->rcond;
    cholmod_l_free_factor(&d->L, cc);
    return el_error_set(err,
                        EL_ERR_SINGULAR,
                        "the system matrix is numerically singular (CHOLMOD reciprocal "
                        "condition estimate %.3g); check for unconnected or degenerate "
                        "parts of the mesh",
                        rc);
  }
  d->factor_nnz = d->L->is_super ? (long long)d->L->xsize : (long long)est_nnz;
  d->kind = EL_DIRECT_CHOLMOD;

  /* workspaces: rhs block, then one warm-up solve allocates X, Y, E */
  d->B = cholmod_l_zeros((size_t)d->n, 3, CHOLMOD_REAL, cc);
  if (d->B == NULL ||
      !cholmod_l_solve2(CHOLMOD_A, d->L, d->B, NULL, &d->X, NULL, &d->Y, &d->E, cc)) {
    return el_cholmod_error(
        cc, err, "allocating the solve workspace for %lld unknowns x 3 coordinates", d->n);
  }
  /* the engine's own solve where it applies; without memory for its workspaces the solves
   * stay cholmod_l_solve2's (workspaces above) */
  if (el_supernodal_applies(d->L)) {
    el_supernodal_init(&d->super, d->L);
  }
  return EL_OK;
}

/* ---- UMFPACK -------------------------------------------------------------------------- */

static ElStatus direct_umfpack(ElDirect *d, const cholmod_sparse *A, ElError *err)
{
  const SuiteSparse_long *Ap = A->p, *Ai = A->i;
  const double *Ax = A->x;
  umfpack_dl_defaults(d->control);
  void *symbolic = NULL;
  SuiteSparse_long st = umfpack_dl_symbolic(
      d->n, d->n, Ap, Ai, Ax, &symbolic, d->control, d->info);
  if (st != UMFPACK_OK) {
    if (symbolic) {
      umfpack_dl_free_symbolic(&symbolic);
    }
    return el_umfpack_error(
        st, d->info, err, "the UMFPACK analysis of the %lld x %lld system", d->n, d->n);
  }
  st = umfpack_dl_numeric(Ap, Ai, Ax, symbolic, &d->numeric, d->control, d->info);
  umfpack_dl_free_symbolic(&symbolic);
  if (st != UMFPACK_OK) {
    return el_umfpack_error(
        st, d->info, err, "the UMFPACK factorization of the %lld x %lld system", d->n, d->n);
  }
  d->rcond = d->info[UMFPACK_RCOND];
  if (!(d->rcond >= EL_DIRECT_RCOND_MIN)) {
    return el_error_set(err,
                        EL_ERR_SINGULAR,
                        "the system matrix is numerically singular (UMFPACK reciprocal "
                        "condition estimate %.3g); check for unconnected or degenerate "
                        "parts of the mesh",
                        d->rcond);
  }
  d->kind = EL_DIRECT_UMFPACK;
  d->factor_nnz = (long long)(d->info[UMFPACK_LNZ] + d->info[UMFPACK_UNZ]);
  d->factor_bytes = (size_t)(d->info[UMFPACK_NUMERIC_SIZE] * d->info[UMFPACK_SIZE_OF_UNIT]);
  d->Wi = malloc(sizeof(SuiteSparse_long) * (size_t)d->n);
  d->W = malloc(sizeof(double) * 5 * (size_t)d->n);
  if (d->Wi == NULL || d->W == NULL) {
    return el_error_set(err,
                        EL_ERR_NO_MEMORY,
                        "out of memory allocating the UMFPACK solve workspace (%zu bytes)",
                        (size_t)d->n * (sizeof(SuiteSparse_long) + 5 * sizeof(double)));
  }
  return EL_OK;
}

ElStatus el_direct_factor(
    ElDirect *d, const cholmod_sparse *A, int symmetric, cholmod_common *cc, ElError *err)
{
  return el_direct_factor_watched(d, A, symmetric, NULL, cc, err);
}

ElStatus el_direct_factor_watched(ElDirect *d,
                                  const cholmod_sparse *A,
                                  int symmetric,
                                  ElProgress *progress,
                                  cholmod_common *cc,
                                  ElError *err)
{
  memset(d, 0, sizeof(*d));
  d->n = (long long)A->nrow;
  d->A = A;
  if (d->n == 0) {
    return EL_OK; /* nothing to solve (every vertex constrained) */
  }
  ElStatus status;
  if (symmetric) {
    int not_posdef = 0;
    status = direct_cholmod(d, A, progress, cc, &not_posdef, err);
    if (status == EL_OK || !not_posdef) {
      if (status != EL_OK) {
        el_direct_free(d, cc);
      }
      return status;
    }
    el_direct_free(d, cc);
    d->n = (long long)A->nrow;
    d->A = A;
    d->cholmod_not_posdef = 1;
  }
  if (el_progress(progress, EL_STAGE_FACTORIZATION, 0.0)) {
    el_direct_free(d, cc);
    return el_progress_cancelled(err, EL_STAGE_FACTORIZATION);
  }
  status = direct_umfpack(d, A, err);
  if (status != EL_OK) {
    const int not_posdef = d->cholmod_not_posdef;
    el_direct_free(d, cc);
    d->cholmod_not_posdef = not_posdef;
    return status;
  }
  el_error_clear(err);
  return EL_OK;
}

ElStatus el_direct_solve(
    ElDirect *d, const double *rhs, double *sol, cholmod_common *cc, ElError *err)
{
  const size_t n = (size_t)d->n;
  if (n == 0) {
    return EL_OK;
  }
  if (d->kind == EL_DIRECT_CHOLMOD && d->super.L != NULL) {
    el_supernodal_solve3(&d->super, NULL, rhs, sol);
    return EL_OK;
  }
  if (d->kind == EL_DIRECT_CHOLMOD) {
    memcpy(d->B->x, rhs, sizeof(double) * 3 * n);
    if (!cholmod_l_solve2(CHOLMOD_A, d->L, d->B, NULL, &d->X, NULL, &d->Y, &d->E, cc)) {
      return el_cholmod_error(cc, err, "solving the %lld x %lld system", d->n, d->n);
    }
    memcpy(sol, d->X->x, sizeof(double) * 3 * n);
    return EL_OK;
  }
  if (d->kind == EL_DIRECT_UMFPACK) {
    const SuiteSparse_long *Ap = d->A->p, *Ai = d->A->i;
    const double *Ax = d->A->x;
    double info[UMFPACK_INFO];
    for (int k = 0; k < 3; k++) {
      const SuiteSparse_long st = umfpack_dl_wsolve(UMFPACK_A,
                                                    Ap,
                                                    Ai,
                                                    Ax,
                                                    sol + (size_t)k * n,
                                                    rhs + (size_t)k * n,
                                                    d->numeric,
                                                    d->control,
                                                    info,
                                                    d->Wi,
                                                    d->W);
      if (st != UMFPACK_OK) {
        return el_umfpack_error(st, NULL, err, "the UMFPACK solve");
      }
    }
    return EL_OK;
  }
  return el_error_set(err, EL_ERR_INVALID_ARGUMENT, "no factorization to solve with");
}

ElStatus el_direct_solve_block(
    ElDirect *d, const double *rhs, double *sol, int ncols, cholmod_common *cc, ElError *err)
{
  const size_t n = (size_t)d->n;
  if (n == 0 || ncols <= 0) {
    return EL_OK;
  }
  if (d->kind != EL_DIRECT_CHOLMOD) {
    return el_error_set(err, EL_ERR_INVALID_ARGUMENT, "no CHOLMOD factor to solve with");
  }
  cholmod_dense B;
  memset(&B, 0, sizeof(B));
  B.nrow = n;
  B.ncol = (size_t)ncols;
  B.nzmax = n * (size_t)ncols;
  B.d = n;
  B.x = (void *)rhs; /* read only */
  B.xtype = CHOLMOD_REAL;
  B.dtype = CHOLMOD_DOUBLE;
  cholmod_dense *X = cholmod_l_solve(CHOLMOD_A, d->L, &B, cc);
  if (X == NULL) {
    return el_cholmod_error(
        cc, err, "solving the %lld x %lld system for %d columns", d->n, d->n, ncols);
  }
  memcpy(sol, X->x, sizeof(double) * n * (size_t)ncols);
  cholmod_l_free_dense(&X, cc);
  return EL_OK;
}

const char *el_ordering_name(int ordering)
{
  switch (ordering) {
    case EL_ORDERING_AMD:
      return "AMD";
    case EL_ORDERING_METIS:
      return "METIS";
    case EL_ORDERING_NESDIS:
      return "NESDIS";
    case EL_ORDERING_DISSECT:
      return "DISSECT";
    default:
      return "none";
  }
}
