/*
 * test_lbfgs.c - the limited-memory BFGS product of lbfgs.c, which ARAP's quasi-Newton
 * iteration (quasi_newton.c) uses with the bind's factor as the initial inverse Hessian.
 *
 * Asserted, with a diagonal H_0 and pairs (s, y = A s) of a random symmetric positive
 * definite A (the curvature pairs of the quadratic x^T A x / 2):
 *   - the secant condition of the newest pair, H y = s, to 1e-10 relative, after 1, 3 and
 *     depth pairs, and after the ring has wrapped (2 depth + 1 pushes);
 *   - H is symmetric positive definite on random vectors: u^T H v = v^T H u, v^T H v > 0;
 *   - with n A-conjugate steps of a quadratic in n unknowns (as exact line searches make
 *     them) and depth >= n, H = A^-1 (the hereditary property of the BFGS update);
 *   - a pair with y^T s <= 0 is refused and leaves the product unchanged; after a reset the
 *     product is H_0 itself.
 */
#include "solver.h"
#include "testmesh.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define N 6

static unsigned g_rng_state = 4242u;
static double rnd(void)
{
  g_rng_state = g_rng_state * 1664525u + 1013904223u;
  return (double)(g_rng_state >> 8) / (double)(1u << 24) * 2.0 - 1.0;
}

static double g_A[N * N], g_h0[N];

static void mul_A(const double *x, double *y)
{
  for (int i = 0; i < N; i++) {
    y[i] = 0.0;
    for (int j = 0; j < N; j++) {
      y[i] += g_A[i * N + j] * x[j];
    }
  }
}

/* r = H g */
static void apply(ElLbfgs *lb, const double *g, double *r)
{
  memcpy(r, g, sizeof(double) * N);
  el_lbfgs_first_loop(lb, r);
  for (int i = 0; i < N; i++) {
    r[i] *= g_h0[i];
  }
  el_lbfgs_second_loop(lb, r);
}

static double dot(const double *a, const double *b)
{
  double s = 0.0;
  for (int i = 0; i < N; i++) {
    s += a[i] * b[i];
  }
  return s;
}

/* Pushes the pair of a random step from x (x moves on); returns what el_lbfgs_push did. */
static int push_random(ElLbfgs *lb, double *x, double *s_out, double *y_out)
{
  double x_new[N], g_old[N], g_new[N];
  for (int i = 0; i < N; i++) {
    x_new[i] = x[i] + rnd();
  }
  mul_A(x, g_old);
  mul_A(x_new, g_new);
  for (int i = 0; i < N; i++) {
    s_out[i] = x_new[i] - x[i];
    y_out[i] = g_new[i] - g_old[i];
  }
  const int kept = el_lbfgs_push(lb, x_new, x, g_new, g_old);
  memcpy(x, x_new, sizeof(double) * N);
  return kept;
}

static void check_secant(ElLbfgs *lb, const double *s, const double *y, const char *what)
{
  double r[N];
  apply(lb, y, r);
  double err = 0.0;
  for (int i = 0; i < N; i++) {
    err = fmax(err, fabs(r[i] - s[i]));
  }
  TM_CHECK(err <= 1e-10 * sqrt(dot(s, s)), "secant condition H y = s (%s): error %.3e", what, err);
}

static void check_spd(ElLbfgs *lb, const char *what)
{
  for (int t = 0; t < 20; t++) {
    double u[N], v[N], Hu[N], Hv[N];
    for (int i = 0; i < N; i++) {
      u[i] = rnd();
      v[i] = rnd();
    }
    apply(lb, u, Hu);
    apply(lb, v, Hv);
    const double a = dot(u, Hv), b = dot(v, Hu);
    TM_CHECK(fabs(a - b) <= 1e-10 * (fabs(a) + fabs(b) + 1e-300), "H symmetric (%s)", what);
    TM_CHECK(dot(v, Hv) > 0.0, "H positive definite (%s): v^T H v = %.3e", what, dot(v, Hv));
  }
}

int main(void)
{
  /* A = B B^T + I, H_0 = a diagonal unrelated to A */
  double B[N * N];
  for (int i = 0; i < N * N; i++) {
    B[i] = rnd();
  }
  for (int i = 0; i < N; i++) {
    for (int j = 0; j < N; j++) {
      double s = i == j ? 1.0 : 0.0;
      for (int k = 0; k < N; k++) {
        s += B[i * N + k] * B[j * N + k];
      }
      g_A[i * N + j] = s;
    }
    g_h0[i] = 0.5 + 0.25 * (double)i;
  }
  ElError err;
  const int depth = 4;
  ElLbfgs lb;
  TM_CHECK(el_lbfgs_init(&lb, depth, N, &err) == EL_OK, "init: %s", err.message);
  double x[N] = {0}, s[N], y[N];
  char what[64];
  for (int k = 1; k <= 2 * depth + 1; k++) {
    TM_CHECK(push_random(&lb, x, s, y) == 1, "a pair of an SPD quadratic is kept");
    TM_CHECK(lb.count == (k < depth ? k : depth), "pairs kept: %d after %d pushes", lb.count, k);
    snprintf(what, sizeof(what), "%d pushes", k);
    check_secant(&lb, s, y, what);
    check_spd(&lb, what);
  }

  /* a pair against the curvature condition is refused and changes nothing */
  double g[N], before[N], after[N];
  for (int i = 0; i < N; i++) {
    g[i] = rnd();
  }
  apply(&lb, g, before);
  double x_new[N], g_old[N], g_new[N];
  for (int i = 0; i < N; i++) {
    x_new[i] = x[i] + 1.0;
    g_old[i] = 0.0;
    g_new[i] = -1.0; /* y^T s = -N */
  }
  TM_CHECK(el_lbfgs_push(&lb, x_new, x, g_new, g_old) == 0, "a pair with y^T s < 0 is refused");
  apply(&lb, g, after);
  for (int i = 0; i < N; i++) {
    TM_CHECK(after[i] == before[i], "a refused pair leaves H unchanged");
  }
  el_lbfgs_reset(&lb);
  apply(&lb, g, after);
  for (int i = 0; i < N; i++) {
    TM_CHECK(after[i] == g_h0[i] * g[i], "after a reset H = H_0");
  }
  el_lbfgs_free(&lb);

  /* N A-conjugate steps of the quadratic (s_i^T A s_j = 0, as exact line searches give), depth
   * N: the updates are hereditary, so H = A^-1 */
  TM_CHECK(el_lbfgs_init(&lb, N, N, &err) == EL_OK, "init: %s", err.message);
  double conj[N][N];
  for (int k = 0; k < N; k++) {
    for (int i = 0; i < N; i++) {
      conj[k][i] = rnd();
    }
    for (int j = 0; j < k; j++) { /* Gram-Schmidt in the A inner product */
      double Aj[N];
      mul_A(conj[j], Aj);
      const double c = dot(conj[k], Aj) / dot(conj[j], Aj);
      for (int i = 0; i < N; i++) {
        conj[k][i] -= c * conj[j][i];
      }
    }
    double x_next[N], gx[N], gn[N];
    for (int i = 0; i < N; i++) {
      x_next[i] = x[i] + conj[k][i];
    }
    mul_A(x, gx);
    mul_A(x_next, gn);
    TM_CHECK(el_lbfgs_push(&lb, x_next, x, gn, gx) == 1, "pair kept");
    memcpy(x, x_next, sizeof(x));
  }
  for (int c = 0; c < N; c++) {
    double e[N] = {0}, col[N], Acol[N];
    e[c] = 1.0;
    apply(&lb, e, col); /* column c of H */
    mul_A(col, Acol);
    for (int i = 0; i < N; i++) {
      TM_CHECK(fabs(Acol[i] - e[i]) <= 1e-8, "A H = I: entry (%d, %d) %.3e", i, c, Acol[i]);
    }
  }
  el_lbfgs_free(&lb);
  printf("test_lbfgs: all checks passed\n");
  return 0;
}
