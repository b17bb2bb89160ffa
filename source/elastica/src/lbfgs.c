/*
 * lbfgs.c - the limited-memory BFGS product H g (Nocedal, "Updating quasi-Newton matrices
 * with limited storage", Math. Comp. 1980; Nocedal and Wright, Numerical Optimization,
 * algorithm 7.4), with a sparse factored matrix as the initial inverse Hessian H_0 = K^-1, as
 * Liu, Bouaziz and Kavan use it for local-global solvers ("Quasi-Newton methods for real-time
 * simulation of hyperelastic materials", TOG 2017).
 *
 * From the last m pairs s_i = x_{i+1} - x_i, y_i = g_{i+1} - g_i (rho_i = 1 / y_i . s_i):
 *     q = g;  for i = newest..oldest: alpha_i = rho_i s_i . q,  q -= alpha_i y_i
 *     r = H_0 q                                    (the caller's solve)
 *     for i = oldest..newest: beta = rho_i y_i . r,  r += (alpha_i - beta) s_i
 * The two loops are el_lbfgs_first_loop and el_lbfgs_second_loop. A pair is kept only when
 * y . s > 1e-12 |y| |s| (the curvature condition, with a margin for rounding), so H stays positive
 * definite and -H g is a descent direction. Every reduction is a plain serial loop, so the result
 * does not depend on the number of threads. Nothing here allocates after el_lbfgs_init.
 */
#include "solver.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

ElStatus el_lbfgs_init(ElLbfgs *lb, int depth, size_t len, ElError *err)
{
  memset(lb, 0, sizeof(*lb));
  lb->depth = depth;
  lb->len = len;
  const size_t m = (size_t)depth, l = len > 0 ? len : 1;
  lb->s = malloc(sizeof(double) * m * l);
  lb->y = malloc(sizeof(double) * m * l);
  lb->rho = malloc(sizeof(double) * m);
  lb->alpha = malloc(sizeof(double) * m);
  lb->bytes = sizeof(double) * (2 * m * l + 2 * m);
  if (!lb->s || !lb->y || !lb->rho || !lb->alpha) {
    const size_t bytes = lb->bytes;
    el_lbfgs_free(lb);
    return el_error_set(err,
                        EL_ERR_NO_MEMORY,
                        "out of memory allocating the quasi-Newton history (%zu bytes)",
                        bytes);
  }
  return EL_OK;
}

void el_lbfgs_free(ElLbfgs *lb)
{
  if (lb == NULL) {
    return;
  }
  free(lb->s);
  free(lb->y);
  free(lb->rho);
  free(lb->alpha);
  memset(lb, 0, sizeof(*lb));
}

void el_lbfgs_reset(ElLbfgs *lb)
{
  lb->count = 0;
  lb->head = 0;
}

/* Slot k of the ring, counted from the oldest kept pair (0) to the newest (count - 1). */
static int slot(const ElLbfgs *lb, int k)
{
  return (lb->head - lb->count + k + 2 * lb->depth) % lb->depth;
}

int el_lbfgs_push(ElLbfgs *lb,
                  const double *x_new,
                  const double *x_old,
                  const double *g_new,
                  const double *g_old)
{
  const size_t l = lb->len;
  /* the curvature condition, relative to the pair's own size, before anything is written:
   * when the ring is full, the next slot holds the oldest kept pair */
  double ys = 0.0, ss = 0.0, yy = 0.0;
  for (size_t i = 0; i < l; i++) {
    const double s = x_new[i] - x_old[i], y = g_new[i] - g_old[i];
    ys += y * s;
    ss += s * s;
    yy += y * y;
  }
  if (!(ys > 1e-12 * sqrt(ss * yy)) || !isfinite(ys)) {
    return 0;
  }
  double *s = lb->s + (size_t)lb->head * l, *y = lb->y + (size_t)lb->head * l;
  for (size_t i = 0; i < l; i++) {
    s[i] = x_new[i] - x_old[i];
    y[i] = g_new[i] - g_old[i];
  }
  lb->rho[lb->head] = 1.0 / ys;
  lb->head = (lb->head + 1) % lb->depth;
  if (lb->count < lb->depth) {
    lb->count++;
  }
  return 1;
}

void el_lbfgs_first_loop(ElLbfgs *lb, double *q)
{
  const size_t l = lb->len;
  for (int k = lb->count - 1; k >= 0; k--) {
    const int i = slot(lb, k);
    const double *s = lb->s + (size_t)i * l, *y = lb->y + (size_t)i * l;
    const double a = lb->rho[i] * el_dot(s, q, l);
    lb->alpha[i] = a;
    for (size_t t = 0; t < l; t++) {
      q[t] -= a * y[t];
    }
  }
}

void el_lbfgs_second_loop(const ElLbfgs *lb, double *r)
{
  const size_t l = lb->len;
  for (int k = 0; k < lb->count; k++) {
    const int i = slot(lb, k);
    const double *s = lb->s + (size_t)i * l, *y = lb->y + (size_t)i * l;
    const double beta = lb->rho[i] * el_dot(y, r, l);
    const double c = lb->alpha[i] - beta;
    for (size_t t = 0; t < l; t++) {
      r[t] += c * s[t];
    }
  }
}
