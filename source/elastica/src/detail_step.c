/*
 * detail_step.c - the pieces of the detail modes' iteration (detail.c, quasi_newton.c,
 * alternation.c) at one iterate x (the unknowns' displacements, by coordinate): the local step
 * (the rotations fitted at x and the merit there), the global step's right-hand side, the
 * merit's gradient M x - rhs(R(x)), the direction's solve, the trial iterate x - sol and the
 * longest move between two iterates. Every per-unknown loop runs in parallel with a fixed
 * split and every sum over vertices is serial, so nothing depends on the thread count.
 */
#include "detail.h"

#include <float.h>
#include <math.h>
#include <stdint.h>
#include <string.h>

/* The merit's rounding error in units of DBL_EPSILON times the sum of the squares it is the
 * difference of (a generous bound for the per-vertex sums and the serial total). */
#define EL_DETAIL_ROUNDING 64.0

/* The positions of the iterate x (unknowns' displacements) where the local step reads them:
 * for ARAP with slots ds->arap.X_l, otherwise b->out (vertex order). */
static const double *local_positions(ElBind *b, const double *x)
{
  ElDetailState *ds = &b->detail;
  if (ds->arap.order != NULL) {
    el_arap_gather_unknowns(&ds->arap, &b->threads, x, b->sys.n);
    return ds->arap.X_l;
  }
  el_scatter_solution(b, x, b->out);
  return b->out;
}

/* The merit of the iterate x, whose positions X are local_positions': the local step's
 * energy (ARAP: sum w |e' - R e|^2 / 4, the global step's objective; DEND: the same with Q)
 * plus the soft penalty 1/2 sum p_i |x_i - d_c|^2. The rotations go to out_rot. ARAP,
 * SR-ARAP: *r_slack = the merit's rounding error (el_arap_fit_rotations), DEND: 0. */
static double local_fit(
    ElBind *b, const double *x, const double *X, double *out_rot, double *r_slack)
{
  ElDetailState *ds = &b->detail;
  double scale = 0.0;
  const double e = ds->mode == EL_DETAIL_DEND ?
                       el_dend_rotations(ds, &b->threads, b->rest, X, out_rot) :
                       el_arap_fit_rotations(
                           ds, &b->threads, b->rest, X, ds->rot, out_rot, &scale);
  if (r_slack != NULL) {
    *r_slack = 0.25 * EL_DETAIL_ROUNDING * DBL_EPSILON * scale;
  }
  double merit = 0.25 * e;
  if (b->sys.soft) {
    const size_t n = (size_t)b->sys.n, nc = (size_t)b->part.num_con;
    for (size_t i = 0; i < n; i++) {
      if (b->sys.penalty[i] > 0.0) {
        const size_t c = (size_t)b->part.vert_slot[b->sys.unknown_verts[i]];
        for (size_t k = 0; k < 3; k++) {
          const double r = x[k * n + i] - b->dc[k * nc + c];
          merit += 0.5 * b->sys.penalty[i] * r * r;
        }
      }
    }
  }
  return merit;
}

/* The local step at the iterate x: local_fit at its positions. */
double el_detail_local_step(ElBind *b, const double *x, double *out_rot, double *r_slack)
{
  return local_fit(b, x, local_positions(b, x), out_rot, r_slack);
}

/* Where each unknown's entries are in the local step's arrays (ds->corr, the rotations): its
 * slot where arap_order.c made slots, else its vertex. */
static const int *unknown_index(const ElBind *b)
{
  return b->detail.arap.order != NULL ? b->detail.arap.unknown_slot : b->sys.unknown_verts;
}

/* rhs = rhs_con + corr on the unknowns, corr from ds->rot (by vertex, or by slot). */
void el_detail_build_rhs(ElBind *b)
{
  ElDetailState *ds = &b->detail;
  const size_t n = (size_t)b->sys.n, nvs = (size_t)ds->num_verts;
  const int *at = unknown_index(b);
  el_arap_correction(
      ds, &b->threads, b->rest, ds->mode == EL_DETAIL_DEND ? ds->dend.strength : 1.0);
  for (size_t k = 0; k < 3; k++) {
    const double *corr = ds->corr + k * nvs;
    const double *rc = b->rhs_con + k * n;
    double *r = b->rhs + k * n;
    for (size_t i = 0; i < n; i++) {
      r[i] = rc[i] + corr[at[i]];
    }
  }
}

/* The larger of longest and s, NaN if either is: a NaN anywhere stays the result. */
static double longer(double longest, double s)
{
  if (longest != longest) {
    return longest;
  }
  return s > longest || s != s ? s : longest;
}

double el_detail_max_step(const ElBind *b, const double *x, const double *y)
{
  const size_t n = (size_t)b->sys.n;
  double step = 0.0;
  for (size_t i = 0; i < n; i++) {
    const double dx = x[i] - y[i], dy = x[n + i] - y[n + i], dz = x[2 * n + i] - y[2 * n + i];
    step = longer(step, sqrt(dx * dx + dy * dy + dz * dz));
  }
  return step;
}

typedef struct GradientRange {
  const ElBind *b;
  const double *x;
  double *g;
} GradientRange;

/* M is symmetric, so row j of M x is column j's entries against x: a gather, independent
 * per unknown, in parallel with a fixed split. The right-hand side rhs_con + corr is read in
 * the same pass (build_rhs's sum, in its order), not written out. */
static void gradient_range(void *ctx, long lo, long hi)
{
  const GradientRange *cx = ctx;
  const ElBind *b = cx->b;
  const cholmod_sparse *M = b->sys.M;
  const SuiteSparse_long *Mp = M->p, *Mi = M->i;
  const double *Mx = M->x;
  const size_t n = (size_t)b->sys.n, nvs = (size_t)b->detail.num_verts;
  const int *at = unknown_index(b);
  const double *x = cx->x, *rc = b->rhs_con, *corr = b->detail.corr;
  double *g = cx->g;
  for (long j = lo; j < hi; j++) {
    double s0 = 0.0, s1 = 0.0, s2 = 0.0;
    for (SuiteSparse_long p = Mp[j]; p < Mp[j + 1]; p++) {
      const size_t i = (size_t)Mi[p];
      s0 += Mx[p] * x[i];
      s1 += Mx[p] * x[n + i];
      s2 += Mx[p] * x[2 * n + i];
    }
    const size_t v = (size_t)at[j];
    g[j] = s0 - (rc[j] + corr[v]);
    g[n + (size_t)j] = s1 - (rc[n + (size_t)j] + corr[nvs + v]);
    g[2 * n + (size_t)j] = s2 - (rc[2 * n + (size_t)j] + corr[2 * nvs + v]);
  }
}

/* g = M x - (rhs_con + corr(R)): the merit's gradient at x, with the rotations ds->rot
 * fitted at x (their own derivative drops out, since they minimize E for this x). */
void el_detail_merit_gradient(ElBind *b, const double *x, double *g)
{
  el_arap_correction(&b->detail, &b->threads, b->rest, 1.0);
  GradientRange cx = {b, x, g};
  el_parallel_range(&b->threads, (long)b->sys.n, gradient_range, &cx);
}

/* b->sol = M^-1 b->rhs for a direction, the iterative solvers starting from zero (a direct
 * solve overwrites b->sol). */
ElStatus el_detail_solve_direction(ElBind *b, ElIterativeResult *res, ElError *err)
{
  if (!b->use_direct) {
    memset(b->sol, 0, sizeof(double) * 3 * (size_t)b->sys.n);
  }
  return el_bind_solve(b, b->rhs, b->sol, res, err);
}

typedef struct TrialRange {
  ElBind *b;
  double *X;
  uint64_t longest; /* the longest squared move's bits (el_max_bits) */
} TrialRange;

/* The trial iterate cand = cur - sol, its positions (local_positions') and its longest
 * squared move from cur, in one pass. */
static void trial_range(void *ctx, long lo, long hi)
{
  TrialRange *cx = ctx;
  const ElBind *b = cx->b;
  const ElDetailState *ds = &b->detail;
  const size_t n = (size_t)b->sys.n;
  const int *at = unknown_index(b);
  const double *rest = ds->arap.order != NULL ? ds->arap.rest_l : b->rest;
  const double *cur = ds->cur, *sol = b->sol;
  double *cand = ds->cand, *X = cx->X;
  double longest = 0.0;
  for (long i = lo; i < hi; i++) {
    const size_t v = 3 * (size_t)at[i];
    double s2 = 0.0;
    for (size_t k = 0; k < 3; k++) {
      const size_t t = k * n + (size_t)i;
      const double c = cur[t] - sol[t], d = c - cur[t];
      cand[t] = c;
      X[v + k] = rest[v + k] + c;
      s2 += d * d;
    }
    longest = longer(longest, s2);
  }
  uint64_t bits;
  memcpy(&bits, &longest, sizeof(bits));
  el_max_bits(&cx->longest, bits);
}

/* The trial iterate ds->cand = ds->cur - b->sol, its rotations into ds->rot_cand; returns its
 * merit (local_fit), and in *r_step its longest move from ds->cur (NaN if any is). */
double el_detail_trial_step(ElBind *b, double *r_slack, double *r_step)
{
  ElDetailState *ds = &b->detail;
  TrialRange cx = {b, ds->arap.order != NULL ? ds->arap.X_l : b->out, 0};
  el_parallel_range(&b->threads, (long)b->sys.n, trial_range, &cx);
  double longest;
  memcpy(&longest, &cx.longest, sizeof(longest));
  *r_step = sqrt(longest);
  return local_fit(b, ds->cand, cx.X, ds->rot_cand, r_slack);
}

ElStatus el_detail_nonfinite_error(ElError *err)
{
  return el_error_set(err,
                      EL_ERR_NONFINITE,
                      "the detail-preserving iteration produced non-finite positions; "
                      "lower the detail strength or use detail none");
}
