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
 * definite and -H g is a descent direction. Each pair's update shares its pass over the vector
 * with the next pair's dot product (so a loop makes count + 1 passes, not 2 count), and a new
 * pair is measured as it is written (to a spare block). Every reduction runs on one thread in a
 * fixed order (the loops' dot products in el_dot's, the push's three sums serially), so the
 * result does not depend on the number of threads. Nothing here
 * allocates after el_lbfgs_init.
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
  /* depth + 1 blocks: a new pair is written to the spare block while its curvature is
   * measured, so that a refused pair overwrites nothing kept */
  const size_t m = (size_t)depth, l = len > 0 ? len : 1;
  lb->s = malloc(sizeof(double) * (m + 1) * l);
  lb->y = malloc(sizeof(double) * (m + 1) * l);
  lb->rho = malloc(sizeof(double) * m);
  lb->alpha = malloc(sizeof(double) * m);
  lb->block = malloc(sizeof(int) * (m + 1));
  lb->bytes = sizeof(double) * (2 * (m + 1) * l + 2 * m) + sizeof(int) * (m + 1);
  if (!lb->s || !lb->y || !lb->rho || !lb->alpha || !lb->block) {
    const size_t bytes = lb->bytes;
    el_lbfgs_free(lb);
    return el_error_set(err,
                        EL_ERR_NO_MEMORY,
                        "out of memory allocating the quasi-Newton history (%zu bytes)",
                        bytes);
  }
  for (int i = 0; i <= depth; i++) {
    lb->block[i] = i;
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
  free(lb->block);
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

/* The pair of ring slot i (the spare block: i = depth). */
static double *s_of(const ElLbfgs *lb, int i)
{
  return lb->s + (size_t)lb->block[i] * lb->len;
}

static double *y_of(const ElLbfgs *lb, int i)
{
  return lb->y + (size_t)lb->block[i] * lb->len;
}

int el_lbfgs_push(ElLbfgs *lb,
                  const double *x_new,
                  const double *x_old,
                  const double *g_new,
                  const double *g_old)
{
  const size_t l = lb->len;
  /* the pair into the spare block, and the curvature condition relative to its own size */
  double *s = s_of(lb, lb->depth), *y = y_of(lb, lb->depth);
  double ys = 0.0, ss = 0.0, yy = 0.0;
  for (size_t i = 0; i < l; i++) {
    s[i] = x_new[i] - x_old[i];
    y[i] = g_new[i] - g_old[i];
    ys += y[i] * s[i];
    ss += s[i] * s[i];
    yy += y[i] * y[i];
  }
  if (!(ys > 1e-12 * sqrt(ss * yy)) || !isfinite(ys)) {
    return 0;
  }
  /* the spare block becomes the head slot's, whose block (the oldest pair's when the ring is
   * full) becomes the spare */
  const int taken = lb->block[lb->head];
  lb->block[lb->head] = lb->block[lb->depth];
  lb->block[lb->depth] = taken;
  lb->rho[lb->head] = 1.0 / ys;
  lb->head = (lb->head + 1) % lb->depth;
  if (lb->count < lb->depth) {
    lb->count++;
  }
  return 1;
}

/* v += c u, and returns w . v of the updated v (NULL w: 0), in one pass; the sum in el_dot's
 * order (four running sums), so that a pass equals an update followed by el_dot. */
static double update_dot(double *v, double c, const double *u, const double *w, size_t n)
{
  if (w == NULL) {
    for (size_t t = 0; t < n; t++) {
      v[t] += c * u[t];
    }
    return 0.0;
  }
  double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
  size_t t = 0;
  for (; t + 4 <= n; t += 4) {
    v[t] += c * u[t];
    v[t + 1] += c * u[t + 1];
    v[t + 2] += c * u[t + 2];
    v[t + 3] += c * u[t + 3];
    s0 += w[t] * v[t];
    s1 += w[t + 1] * v[t + 1];
    s2 += w[t + 2] * v[t + 2];
    s3 += w[t + 3] * v[t + 3];
  }
  double sum = (s0 + s1) + (s2 + s3);
  for (; t < n; t++) {
    v[t] += c * u[t];
    sum += w[t] * v[t];
  }
  return sum;
}

/* Each pair's update and the next pair's dot product share one pass over q (and over r). */
void el_lbfgs_first_loop(ElLbfgs *lb, double *q)
{
  const size_t l = lb->len;
  if (lb->count == 0) {
    return;
  }
  int i = slot(lb, lb->count - 1);
  double dot = el_dot(s_of(lb, i), q, l);
  for (int k = lb->count - 1; k >= 0; k--) {
    const double a = lb->rho[i] * dot;
    lb->alpha[i] = a;
    const int next = k > 0 ? slot(lb, k - 1) : -1;
    dot = update_dot(q, -a, y_of(lb, i), next >= 0 ? s_of(lb, next) : NULL, l);
    i = next;
  }
}

void el_lbfgs_second_loop(const ElLbfgs *lb, double *r)
{
  const size_t l = lb->len;
  if (lb->count == 0) {
    return;
  }
  int i = slot(lb, 0);
  double dot = el_dot(y_of(lb, i), r, l);
  for (int k = 0; k < lb->count; k++) {
    const double c = lb->alpha[i] - lb->rho[i] * dot;
    const int next = k + 1 < lb->count ? slot(lb, k + 1) : -1;
    dot = update_dot(r, c, s_of(lb, i), next >= 0 ? y_of(lb, next) : NULL, l);
    i = next;
  }
}
