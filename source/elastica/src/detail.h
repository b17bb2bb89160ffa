/*
 * detail.h - the detail modes' iteration inside the engine: what detail.c (setup and the
 * per-deform loop), detail_step.c (the pieces at one iterate), quasi_newton.c (ARAP's
 * iteration), alternation.c (DEND's and SR-ARAP's) and volume_correction.c (Preserve Volume)
 * share. An iterate x is the unknowns' displacements by coordinate (x[k * n + i]); the state
 * is b->detail (ElDetailState, solver.h).
 */
#ifndef ELASTICA_DETAIL_H
#define ELASTICA_DETAIL_H

#include "solver.h"

/* detail_step.c: the local step at x: the rotations fitted there into out_rot and the merit
 * (the local step's energy / 4 plus the soft penalty); *r_slack (may be NULL) the merit's
 * rounding error (ARAP, SR-ARAP; 0 for DEND). */
double el_detail_local_step(ElBind *b, const double *x, double *out_rot, double *r_slack);
/* detail_step.c: b->rhs = rhs_con + corr(ds->rot), the global step's right-hand side. */
void el_detail_build_rhs(ElBind *b);
/* detail_step.c: the longest move of an unknown vertex between the iterates x and y (NaN if
 * any is). */
double el_detail_max_step(const ElBind *b, const double *x, const double *y);
/* detail_step.c: g = M x - (rhs_con + corr(R)), the merit's gradient at x with ds->rot fitted
 * at x. */
void el_detail_merit_gradient(ElBind *b, const double *x, double *g);
/* detail_step.c: b->sol = M^-1 b->rhs for a direction (the iterative solvers from zero). */
ElStatus el_detail_solve_direction(ElBind *b, ElIterativeResult *res, ElError *err);
/* detail_step.c: the trial iterate ds->cand = ds->cur - b->sol with its rotations in
 * ds->rot_cand; returns its merit, *r_slack its rounding and *r_step its longest move. */
double el_detail_trial_step(ElBind *b, double *r_slack, double *r_step);
/* detail_step.c: EL_ERR_NONFINITE, "the iteration produced non-finite positions". */
ElStatus el_detail_nonfinite_error(ElError *err);

/* quasi_newton.c: ARAP's iteration after the first solve, from ds->cur with its merit and
 * slack; *r_count counts the solves (in and out). */
ElStatus el_detail_quasi_newton(
    ElBind *b, ElIterativeResult *res, int *r_count, double merit, double slack, ElError *err);
/* alternation.c: DEND's and SR-ARAP's iteration after the first solve, the same way. */
ElStatus el_detail_alternation(
    ElBind *b, ElIterativeResult *res, int *r_count, double merit, ElError *err);

/* volume_correction.c: Preserve Volume's correction of the result ds->cur. */
ElStatus el_detail_restore_volume(ElBind *b, ElIterativeResult *res, ElError *err);
/* volume_correction.c: the last correction taken back out of ds->cur (a warm start). */
void el_detail_undo_volume_correction(ElBind *b);

/* Swaps two arrays. */
static inline void el_detail_swap(double **a, double **b)
{
  double *t = *a;
  *a = *b;
  *b = t;
}

#endif /* ELASTICA_DETAIL_H */
