/*
 * alternation.c - DEND's and SR-ARAP's iteration after the first solve, el_detail_alternation,
 * called by el_detail_deform (detail.c).
 *
 * Their rotations (DEND's corner fit, SR-ARAP's Jacobi sweep) do not minimize the merit for
 * the positions, so its gradient is not M x - rhs and quasi_newton.c does not apply. Each
 * iteration also forms the Anderson-accelerated candidate from the last iterates (anderson.c,
 * Peng et al., "Anderson acceleration for geometry optimization and physics simulation",
 * SIGGRAPH 2018) and keeps whichever of the plain step and the candidate has the lower merit;
 * a rejected candidate restarts the acceleration.
 */
#include "detail.h"

#include <math.h>
#include <string.h>

/* DEND's and SR-ARAP's iteration after the first solve: the alternation, each iteration
 * also forming the Anderson-accelerated candidate from the last iterates and keeping
 * whichever of the plain step and the candidate has the lower merit (Peng et al.'s
 * safeguard); a rejected candidate restarts the acceleration. (DEND's corner rotations and
 * SR-ARAP's Jacobi sweep do not minimize the merit for the positions, so its gradient is not
 * M x - rhs and the quasi-Newton iteration does not apply.) */
ElStatus el_detail_alternation(
    ElBind *b, ElIterativeResult *res, int *r_count, double merit, ElError *err)
{
  ElDetailState *ds = &b->detail;
  const size_t n = (size_t)b->sys.n;
  int count = *r_count;
  el_anderson_reset(&ds->aa);
  while (count < ds->max_outer) {
    el_detail_build_rhs(b);
    const ElStatus st = el_bind_solve(b, b->rhs, b->sol, res, err);
    if (st != EL_OK) {
      return st;
    }
    count++;
    const double *g = b->sol;
    const double step = el_detail_max_step(b, g, ds->cur);
    if (!isfinite(step)) {
      return el_detail_nonfinite_error(err);
    }
    if (step <= ds->stop_distance || count == ds->max_outer) {
      memcpy(ds->cur, g, sizeof(double) * 3 * n);
      break;
    }
    /* the accelerated candidate, kept if it lowers the merit below the current iterate's;
     * otherwise the plain step g */
    el_anderson_step(&ds->aa, ds->cur, g, ds->cand);
    double merit_cand = INFINITY;
    if (ds->aa.count > 0) {
      merit_cand = el_detail_local_step(b, ds->cand, ds->rot_cand, NULL);
    }
    if (merit_cand <= merit) {
      el_detail_swap(&ds->cur, &ds->cand);
      el_detail_swap(&ds->rot, &ds->rot_cand);
      merit = merit_cand;
    }
    else {
      memcpy(ds->cur, g, sizeof(double) * 3 * n);
      merit = el_detail_local_step(b, g, ds->rot_plain, NULL);
      el_detail_swap(&ds->rot, &ds->rot_plain);
      if (ds->aa.count > 0) {
        el_anderson_reset(&ds->aa);
      }
    }
    if (ds->merit_trace != NULL && count - 1 < ds->max_outer) {
      ds->merit_trace[count - 1] = merit;
    }
  }
  *r_count = count;
  return EL_OK;
}
