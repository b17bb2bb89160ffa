/*
 * quasi_newton.c - ARAP's iteration after the first solve (and SR-ARAP's without smoothing),
 * el_detail_quasi_newton, called by el_detail_deform (detail.c).
 *
 * The plain alternation converges linearly, and slowly for large turns (a rigid motion of a
 * small bar takes over 1,000 iterations to reach 1e-9). Where the local step minimizes the
 * energy for the positions, the merit f(x) = min_R E(x, R) / 4 (+ the soft penalty) has the
 * gradient M x - rhs(R(x)), and the alternation is the step x - M^-1 grad f. The iteration is
 * L-BFGS on f with the bind's factor as H_0 = gamma M^-1 (lbfgs.c; Liu, Bouaziz and Kavan
 * 2017), so its first step is the plain one; gamma follows the step length that the merit's
 * parabola along the last step asked for. A step is kept if it satisfies Armijo's condition
 * up to the merit's rounding, otherwise the history is dropped and the plain step taken,
 * which never raises the merit: the accepted iterates decrease monotonically (test_arap
 * asserts it). Measured on the 104k armadillo turned 90 degrees (docs/method.md): the merit's
 * excess over its minimum after 10, 30 and 60 solves is 0.81, 0.20 and 0.02 times that of the
 * Anderson iteration ARAP used before, with half its history's memory.
 */
#include "detail.h"

#include <math.h>
#include <string.h>

/* The largest scale gamma of the quasi-Newton iteration's initial inverse Hessian gamma M^-1.
 * The merit is a minimum of quadratics that all have the Hessian M, so its own Hessian is at
 * most M and the plain step (gamma = 1) never too long; along the steps of a large turn it is
 * much smaller (the steps' parabolas asked for 2-3.3 x on the 104k armadillo). */
#define EL_DETAIL_QN_SCALE_MAX 4.0
/* Armijo's sufficient-decrease constant of the quasi-Newton step (Nocedal and Wright). */
#define EL_DETAIL_ARMIJO 1.0e-4

/* ARAP's iteration after the first solve: L-BFGS on the merit f(x) = min_R E(x, R) / 4
 * (+ soft penalty), whose gradient is M x - rhs(R(x)): the plain alternation is the step
 * x - M^-1 grad, so with H_0 = gamma M^-1 (the factor of the bind; gamma 1 while the history
 * is empty) the first quasi-Newton step is the plain one. Each iteration: one solve for the
 * direction, one rotation fit at the trial point, which is kept if it satisfies Armijo's
 * condition; otherwise the history is dropped and the plain step taken (it never raises the
 * merit). The iteration stops on a short plain step. */
ElStatus el_detail_quasi_newton(
    ElBind *b, ElIterativeResult *res, int *r_count, double merit, double slack, ElError *err)
{
  ElDetailState *ds = &b->detail;
  const size_t n3 = 3 * (size_t)b->sys.n;
  int count = *r_count;
  double gamma = 1.0; /* H_0 = gamma M^-1 */
  el_lbfgs_reset(&ds->qn);
  el_detail_merit_gradient(b, ds->cur, ds->grad);
  while (count < ds->max_outer) {
    int plain = ds->qn.count == 0; /* this step is the plain alternation's */
    memcpy(b->rhs, ds->grad, sizeof(double) * n3);
    el_lbfgs_first_loop(&ds->qn, b->rhs);
    ElStatus st = el_detail_solve_direction(b, res, err);
    if (st != EL_OK) {
      return st;
    }
    count++;
    if (ds->qn.count > 0) {
      for (size_t i = 0; i < n3; i++) {
        b->sol[i] *= gamma;
      }
    }
    el_lbfgs_second_loop(&ds->qn, b->sol);
    const double slope = -el_dot(ds->grad, b->sol, n3);
    double merit_t = INFINITY, slack_t = 0.0, step = INFINITY;
    if (slope < 0.0 || ds->qn.count == 0) {
      merit_t = el_detail_trial_step(b, &slack_t, &step);
    }
    /* Armijo's condition, up to the merits' rounding (near a rigid motion the merit is the
     * rounding-level difference of much larger sums): twice the current merit's, not the
     * trial's, whose own rounding grows with how far off it is and let a wild trial pass */
    if (ds->qn.count > 0 && !(merit_t <= merit + EL_DETAIL_ARMIJO * slope + 2.0 * slack)) {
      /* the plain step instead, with a fresh history: it never raises the merit; the rejected
       * solve left the iterate, and so the merit, where it was */
      el_lbfgs_reset(&ds->qn);
      gamma = 1.0;
      plain = 1;
      if (ds->merit_trace != NULL) {
        ds->merit_trace[count - 1] = merit;
      }
      if (count >= ds->max_outer) {
        break;
      }
      memcpy(b->rhs, ds->grad, sizeof(double) * n3);
      st = el_detail_solve_direction(b, res, err);
      if (st != EL_OK) {
        return st;
      }
      count++;
      merit_t = el_detail_trial_step(b, &slack_t, &step);
    }
    if (!isfinite(step)) {
      return el_detail_nonfinite_error(err);
    }
    /* the step length the merit's parabola along this step asks for: phi(t) = merit + slope t
     * + c t^2 through phi(1) = merit_t; the next step is scaled by it (within a factor of 2 a
     * step, and gamma within [1, EL_DETAIL_QN_SCALE_MAX]) */
    if (ds->qn.count > 0) {
      const double c = merit_t - merit - slope;
      const double t_best = c > 0.0 ? -slope / (2.0 * c) : 2.0;
      gamma = fmin(fmax(gamma * fmin(fmax(t_best, 0.5), 2.0), 1.0), EL_DETAIL_QN_SCALE_MAX);
    }
    el_detail_swap(&ds->cur, &ds->cand);
    el_detail_swap(&ds->rot, &ds->rot_cand);
    merit = merit_t;
    slack = slack_t;
    if (ds->merit_trace != NULL && count - 1 < ds->max_outer) {
      ds->merit_trace[count - 1] = merit;
    }
    if (count >= ds->max_outer || (step <= ds->stop_distance && plain)) {
      break;
    }
    el_detail_swap(&ds->grad, &ds->grad_prev);
    el_detail_merit_gradient(b, ds->cur, ds->grad);
    if (step <= ds->stop_distance) {
      /* a short quasi-Newton step need not mean a short plain one (the stop's measure): the
       * next step is the plain one, and stops the iteration if it is short too */
      el_lbfgs_reset(&ds->qn);
      gamma = 1.0;
    }
    else {
      el_lbfgs_push(&ds->qn, ds->cur, ds->cand, ds->grad, ds->grad_prev);
    }
  }
  *r_count = count;
  return EL_OK;
}
