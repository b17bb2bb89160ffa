/*
 * detail.c - the detail-preserving modes' common part: the operator each mode solves with,
 * the start, and the per-deform iteration (DEND: dend.c; ARAP and SR-ARAP:
 * arap.c).
 *
 * Every mode alternates a local step (a rotation per vertex, from the current positions) and
 * a global step (one solve of the matrix factored at bind, reduced for hard constraints and
 * penalized for soft ones):
 *     K d = rhs_con + corr(R),   X' = X + d,
 *   ARAP, SR-ARAP:  R_i the best rotation of the 1-ring (arap.c), corr = b(R) - b(I);
 *   DEND:           R_i = Q_i of thesis eqs. (67)-(68) (dend.c), corr = lambda_2 s (b(Q) - b(I)).
 *
 * Acceleration. The plain alternation converges linearly, and slowly for large turns (a
 * rigid motion of a small bar takes over 1,000 iterations to reach 1e-9).
 *   ARAP (and SR-ARAP without smoothing): the local step minimizes the energy for the
 *   positions, so the merit f(x) = min_R E(x, R) / 4 (+ the soft penalty) has the gradient
 *   M x - rhs(R(x)), and the alternation is the step x - M^-1 grad f. The iteration is
 *   L-BFGS on f with the bind's factor as H_0 = gamma M^-1 (lbfgs.c; Liu, Bouaziz and Kavan
 *   2017), so its first step is the plain one; gamma follows the step length that the
 *   merit's parabola along the last step asked for. A step is kept if it satisfies Armijo's
 *   condition up to the merit's rounding, otherwise the history is dropped and the plain
 *   step taken, which never raises the merit: the accepted iterates decrease monotonically
 *   (test_arap asserts it). Measured on the 104k armadillo turned 90 degrees
 *   (docs/method.md): the merit's excess over its minimum after 10, 30 and 60 solves is
 *   0.81, 0.20 and 0.02 times that of the Anderson iteration ARAP used before, with half its
 *   history's memory.
 *   DEND and SR-ARAP: their rotations (DEND's corner fit, SR-ARAP's Jacobi sweep) do not
 *   minimize the merit, so each iteration also forms the Anderson-accelerated candidate from
 *   the last iterates (anderson.c, Peng et al. 2018) and keeps whichever of the plain step
 *   and the candidate has the lower merit; a rejected candidate restarts the acceleration.
 *
 * Start: the same targets as the previous deform return its result without a solve. A warm
 * start (the previous deform of the same handle, other targets) begins with the previous
 * deform's rotations. Without one (the first deform, or after el_bind_reset_warm_start) every
 * rotation is the identity, so the first solve is the mode's own linear solve (ARAP: the
 * membrane energy of W, as Sorkine and Alexa and CGAL start; DEND: the linear energy plus the
 * unturned edges), or, with detail_start LINEAR, the rotations are fitted to the linear
 * energy's solution for the same targets (b->linear_start; ARAP and SR-ARAP: the thin
 * plate), which already turns the surroundings of a turned handle. Measured with a 90 degree
 * turn after 10 iterations (docs/method.md): ARAP 0.80 x the identity start's rigidity error
 * on the armadillo but 1.02-1.08 x on the bar, the bunny and the elephant, so the identity
 * stays the default; at 104k vertices the linear start halves the distance to the converged
 * result after 30 iterations. A harmonic interpolation of the handles' rotations was
 * measured as a start before and rejected: on five of six real meshes it ended, after 10
 * iterations, with a higher rigidity error than the identity.
 *
 * Stop: when a solve moves no unknown vertex by more than detail_tolerance * bbox diagonal,
 * or after detail_iterations solves. Targets that leave the constraint right-hand side zero
 * (every target at rest) give X' = X, R = I, the exact fixed point, without a solve.
 */
#include "solver.h"

#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

static const double I3[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};

/* Differences kept by the Anderson acceleration. Measured on the armadillo subdivided to 104k
 * vertices, tail turned 90 degrees, stop at 1e-4 of the diagonal: ARAP took 73 iterations with
 * 5 or 8, 38 with 10, 36 with 16; each difference costs 2 x 3 n doubles. */
#define EL_DETAIL_ANDERSON_DEPTH 10
/* Pairs kept by ARAP's quasi-Newton iteration. Measured on the 104k armadillo (90 degree
 * turn): 5, 10, 20 and 40 pairs reach the same merit within 0.5 % after 10, 30 and 60
 * solves; each pair costs 2 x 3 n doubles and two passes over them per iteration. */
#define EL_DETAIL_QN_DEPTH 5
/* The merit's rounding error in units of DBL_EPSILON times the sum of the squares it is the
 * difference of (a generous bound for the per-vertex sums and the serial total). */
#define EL_DETAIL_ROUNDING 64.0
/* The largest scale gamma of the quasi-Newton iteration's initial inverse Hessian gamma M^-1.
 * The merit is a minimum of quadratics that all have the Hessian M, so its own Hessian is at
 * most M and the plain step (gamma = 1) never too long; along the steps of a large turn it is
 * much smaller (the steps' parabolas asked for 2-3.3 x on the 104k armadillo). */
#define EL_DETAIL_QN_SCALE_MAX 4.0
/* Armijo's sufficient-decrease constant of the quasi-Newton step (Nocedal and Wright). */
#define EL_DETAIL_ARMIJO 1.0e-4

void el_detail_free(ElDetailState *ds, cholmod_common *cc)
{
  if (ds == NULL) {
    return;
  }
  el_dend_free(&ds->dend);
  el_arap_free(&ds->arap, cc);
  el_volume_free(&ds->volume);
  free(ds->tris);
  free(ds->corner_start);
  free(ds->corners);
  free(ds->rot);
  free(ds->rot_plain);
  free(ds->rot_cand);
  free(ds->per_vertex);
  free(ds->cur);
  free(ds->cand);
  el_anderson_free(&ds->aa);
  el_lbfgs_free(&ds->qn);
  free(ds->grad);
  free(ds->grad_prev);
  free(ds->corr);
  free(ds->prev);
  free(ds->merit_trace);
  free(ds->warm);
  free(ds->last_rhs);
  memset(ds, 0, sizeof(*ds));
}

static ElStatus alloc_common(
    ElDetailState *ds, const ElTopology *topo, const ElPartition *part, int soft, ElError *err)
{
  /* unknowns per coordinate: the free vertices (hard) or every vertex of a triangle (soft) */
  const size_t n = (size_t)(soft ? part->num_active : part->num_free);
  const size_t n3 = 3 * (n > 0 ? n : 1);
  const size_t nvs = (size_t)topo->num_verts;
  /* DEND's corner fit reads the triangles and each vertex's corners, and its bind uses prev
   * as scratch; ARAP needs none of them */
  const int dend = ds->mode == EL_DETAIL_DEND;
  const size_t ntri3 = dend ? 3 * (size_t)topo->num_tris : 0;
  const size_t ncorner = dend ? (size_t)topo->vert_corner_start[topo->num_verts] : 0;
  if (dend) {
    ds->tris = malloc(sizeof(int) * (ntri3 > 0 ? ntri3 : 1));
    ds->corner_start = malloc(sizeof(int) * (nvs + 1));
    ds->corners = malloc(sizeof(int) * (ncorner > 0 ? ncorner : 1));
    ds->prev = malloc(sizeof(double) * 3 * nvs);
  }
  ds->rot = malloc(sizeof(double) * 9 * nvs);
  ds->corr = malloc(sizeof(double) * 3 * nvs);
  ds->warm = malloc(sizeof(double) * 3 * nvs);
  ds->last_rhs = malloc(sizeof(double) * n3);
  ds->rot_plain = malloc(sizeof(double) * 9 * nvs);
  ds->rot_cand = malloc(sizeof(double) * 9 * nvs);
  ds->per_vertex = malloc(sizeof(double) * 2 * (nvs > 0 ? nvs : 1));
  ds->cur = malloc(sizeof(double) * n3);
  ds->merit_trace = calloc((size_t)ds->max_outer, sizeof(double));
  ds->cand = malloc(sizeof(double) * n3);
  ds->bytes = sizeof(int) * (dend ? ntri3 + nvs + 1 + ncorner : 0) +
              sizeof(double) * (((dend ? 3 : 0) + 44) * nvs + 3 * n3);
  if ((dend && (!ds->tris || !ds->corner_start || !ds->corners || !ds->prev)) || !ds->rot ||
      !ds->corr || !ds->warm || !ds->last_rhs || !ds->rot_plain || !ds->rot_cand ||
      !ds->per_vertex || !ds->cur || !ds->cand || !ds->merit_trace) {
    return el_error_set(err,
                        EL_ERR_NO_MEMORY,
                        "out of memory allocating the detail-mode data (%zu bytes)",
                        ds->bytes);
  }
  if (dend) {
    memcpy(ds->tris, topo->tris, sizeof(int) * ntri3);
    memcpy(ds->corner_start, topo->vert_corner_start, sizeof(int) * (nvs + 1));
    memcpy(ds->corners, topo->vert_corners, sizeof(int) * ncorner);
  }
  for (size_t v = 0; v < nvs; v++) {
    memcpy(ds->rot + 9 * v, I3, sizeof(I3));
  }
  return EL_OK;
}

/* Whether the deform iterates by quasi-Newton: where the local step minimizes the merit for
 * the positions (ARAP, and SR-ARAP without smoothing), so that its gradient is M x - rhs. */
int el_detail_uses_quasi_newton(const ElDetailState *ds)
{
  return ds->mode != EL_DETAIL_DEND && ds->arap.smoothing == 0.0;
}

/* The quasi-Newton history and two gradients, or the Anderson history. */
static ElStatus alloc_acceleration(ElDetailState *ds,
                                   const ElPartition *part,
                                   int soft,
                                   ElError *err)
{
  const size_t n = (size_t)(soft ? part->num_active : part->num_free);
  const size_t n3 = 3 * (n > 0 ? n : 1);
  ElStatus st = EL_OK;
  if (el_detail_uses_quasi_newton(ds)) {
    st = el_lbfgs_init(&ds->qn, EL_DETAIL_QN_DEPTH, n3, err);
    if (st != EL_OK) {
      return st;
    }
    ds->bytes += ds->qn.bytes + 2 * sizeof(double) * n3;
    ds->grad = malloc(sizeof(double) * n3);
    ds->grad_prev = malloc(sizeof(double) * n3);
    if (!ds->grad || !ds->grad_prev) {
      return el_error_set(err,
                          EL_ERR_NO_MEMORY,
                          "out of memory allocating the detail-mode data (%zu bytes)",
                          ds->bytes);
    }
  }
  else {
    st = el_anderson_init(&ds->aa, EL_DETAIL_ANDERSON_DEPTH, n3, err);
    if (st != EL_OK) {
      return st;
    }
    ds->bytes += ds->aa.bytes;
  }
  return EL_OK;
}

static double active_bbox_diagonal(const ElPartition *part, const double *rest)
{
  double lo[3] = {DBL_MAX, DBL_MAX, DBL_MAX}, hi[3] = {-DBL_MAX, -DBL_MAX, -DBL_MAX};
  for (int a = 0; a < part->num_active; a++) {
    const double *x = rest + 3 * (size_t)part->active_verts[a];
    for (int k = 0; k < 3; k++) {
      lo[k] = fmin(lo[k], x[k]);
      hi[k] = fmax(hi[k], x[k]);
    }
  }
  if (part->num_active == 0) {
    return 0.0;
  }
  return sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
              (hi[2] - lo[2]) * (hi[2] - lo[2]));
}

/* The energy operator of params and, if r_L, its Laplacian (caller frees both), with
 * progress (el_build_energy). */
static ElStatus detail_energy(const ElTopology *topo,
                              const double *rest,
                              const ElParams *params,
                              ElProgress *progress,
                              cholmod_sparse **r_A,
                              cholmod_sparse **r_L,
                              cholmod_common *cc,
                              ElError *err)
{
  *r_A = el_build_energy(topo, rest, params, progress, r_L, cc, err);
  if (*r_A == NULL) {
    return err && err->status != EL_OK ?
               err->status :
               el_error_set(err, EL_ERR_FACTORIZATION, "building the energy operator failed");
  }
  return EL_OK;
}

ElStatus el_detail_setup(ElDetailState *ds,
                         const ElTopology *topo,
                         const double *rest,
                         const ElParams *params,
                         const ElPartition *part,
                         ElProgress *progress,
                         cholmod_sparse **r_A,
                         cholmod_sparse **r_K,
                         cholmod_common *cc,
                         ElError *err)
{
  memset(ds, 0, sizeof(*ds));
  *r_A = *r_K = NULL;
  ds->mode = params->detail;
  ds->num_verts = topo->num_verts;
  ds->max_outer = params->detail_iterations;
  ElStatus st = EL_OK;
  cholmod_sparse *A = NULL, *L = NULL, *K = NULL;
  if (ds->mode == EL_DETAIL_NONE) {
    st = detail_energy(topo, rest, params, progress, &A, NULL, cc, err);
    if (st != EL_OK) {
      return st;
    }
    *r_A = *r_K = A;
    return EL_OK;
  }
  st = alloc_common(ds, topo, part, params->constraint == EL_CONSTRAINT_SOFT, err);
  if (st != EL_OK) {
    goto fail;
  }
  if (ds->mode == EL_DETAIL_DEND) {
    st = detail_energy(topo, rest, params, progress, &A, &L, cc, err);
    if (st != EL_OK) {
      goto fail;
    }
    st = el_dend_setup(ds, topo, rest, A, L, part, params->detail_strength, &K, cc, err);
    cholmod_l_free_sparse(&L, cc);
    if (st != EL_OK) {
      goto fail;
    }
  }
  else {
    st = el_arap_setup(ds, topo, rest, params->rotation_smoothing, cc, err);
    if (st == EL_OK) {
      st = el_arap_order_setup(
          &ds->arap, part, params->constraint == EL_CONSTRAINT_SOFT, rest, cc, err);
    }
    if (st != EL_OK) {
      goto fail;
    }
    ds->bytes += ds->arap.order_bytes;
    A = cholmod_l_copy_sparse(ds->arap.W, cc);
    if (A == NULL) {
      st = el_cholmod_error(cc, err, "copying the ARAP operator");
      goto fail;
    }
    K = A;
  }
  st = alloc_acceleration(ds, part, params->constraint == EL_CONSTRAINT_SOFT, err);
  if (st == EL_OK && params->preserve_volume) {
    st = el_volume_setup(&ds->volume, topo, rest, err);
    ds->bytes += ds->volume.bytes;
  }
  if (st != EL_OK) {
    goto fail;
  }
  ds->stop_distance = params->detail_tolerance * active_bbox_diagonal(part, rest);
  ds->have_warm = 0;
  *r_A = A;
  *r_K = K;
  return EL_OK;

fail:
  if (K != NULL && K != A) {
    cholmod_l_free_sparse(&K, cc);
  }
  if (A != NULL) {
    cholmod_l_free_sparse(&A, cc);
  }
  if (L != NULL) {
    cholmod_l_free_sparse(&L, cc);
  }
  el_detail_free(ds, cc);
  return st;
}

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
static double local_step(ElBind *b, const double *x, double *out_rot, double *r_slack)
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
static void build_rhs(ElBind *b)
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

static double max_step(const ElBind *b, const double *x, const double *y)
{
  const size_t n = (size_t)b->sys.n;
  double step = 0.0;
  for (size_t i = 0; i < n; i++) {
    const double dx = x[i] - y[i], dy = x[n + i] - y[n + i], dz = x[2 * n + i] - y[2 * n + i];
    step = longer(step, sqrt(dx * dx + dy * dy + dz * dz));
  }
  return step;
}

static void swap_ptr(double **a, double **b)
{
  double *t = *a;
  *a = *b;
  *b = t;
}

/* The cold start: ds->rot from the linear energy's solution for the same targets
 * (b->linear_start: the same mesh, partition and unknowns, so its solution is already in this
 * system's unknown order; bind.c checks that the sizes agree). */
static ElStatus linear_start(ElBind *b, ElIterativeResult *res, ElError *err)
{
  ElBind *L = b->linear_start;
  ElDetailState *ds = &b->detail;
  el_system_constraint_rhs(&L->sys, &L->part, b->dc, L->rhs_con);
  const ElStatus st = el_bind_solve(L, L->rhs_con, L->sol, res, err);
  if (st != EL_OK) {
    return st;
  }
  local_step(b, L->sol, ds->rot_plain, NULL);
  swap_ptr(&ds->rot, &ds->rot_plain);
  return EL_OK;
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
static void merit_gradient(ElBind *b, const double *x, double *g)
{
  el_arap_correction(&b->detail, &b->threads, b->rest, 1.0);
  GradientRange cx = {b, x, g};
  el_parallel_range(&b->threads, (long)b->sys.n, gradient_range, &cx);
}

/* b->sol = M^-1 b->rhs for a direction, the iterative solvers starting from zero (a direct
 * solve overwrites b->sol). */
static ElStatus solve_direction(ElBind *b, ElIterativeResult *res, ElError *err)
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
static double trial_step(ElBind *b, double *r_slack, double *r_step)
{
  ElDetailState *ds = &b->detail;
  TrialRange cx = {b, ds->arap.order != NULL ? ds->arap.X_l : b->out, 0};
  el_parallel_range(&b->threads, (long)b->sys.n, trial_range, &cx);
  double longest;
  memcpy(&longest, &cx.longest, sizeof(longest));
  *r_step = sqrt(longest);
  return local_fit(b, ds->cand, cx.X, ds->rot_cand, r_slack);
}

/* Preserve Volume (volume.c): ds->cur += t z, z = K^-1 grad V(X) on the unknowns (X the
 * positions of ds->cur), t the root of V(X + t z) = V(rest) that el_volume_root reaches from
 * 0; without one ds->cur stays. A result that already encloses the rest volume (to rounding:
 * the rest shape, a rigid motion) is kept without a solve. Sets ds->volume_before,
 * ds->volume_restored and the volume's t_last (z stays in its grad, by vertex). */
static ElStatus restore_volume(ElBind *b, ElIterativeResult *res, ElError *err)
{
  ElDetailState *ds = &b->detail;
  ElVolume *vol = &ds->volume;
  const size_t n = (size_t)b->sys.n;
  const int *uv = b->sys.unknown_verts;
  double t = 0.0;
  vol->t_last = 0.0;
  el_scatter_solution(b, ds->cur, b->out);
  /* the volume and its gradient in one pass; the cubic along z in the second */
  double d[4] = {el_volume_gradient(vol, b->out, vol->grad, ds->num_verts), 0.0, 0.0, 0.0};
  ds->volume_before = d[0] / vol->rest_volume;
  ds->volume_restored = el_volume_root(d, vol->rest_volume, &t);
  if (ds->volume_restored) {
    return EL_OK;
  }
  for (size_t k = 0; k < 3; k++) {
    for (size_t i = 0; i < n; i++) {
      b->rhs[k * n + i] = vol->grad[3 * (size_t)uv[i] + k];
    }
  }
  const ElStatus st = solve_direction(b, res, err);
  if (st != EL_OK) {
    return st;
  }
  /* z by vertex: 0 at the constrained vertices (hard) */
  memset(vol->grad, 0, sizeof(double) * 3 * (size_t)ds->num_verts);
  for (size_t k = 0; k < 3; k++) {
    for (size_t i = 0; i < n; i++) {
      vol->grad[3 * (size_t)uv[i] + k] = b->sol[k * n + i];
    }
  }
  el_volume_polynomial(vol->tris, NULL, NULL, vol->num_tris, vol->center, b->out, vol->grad, d);
  ds->volume_restored = el_volume_root(d, vol->rest_volume, &t);
  if (ds->volume_restored) {
    for (size_t i = 0; i < 3 * n; i++) {
      ds->cur[i] += t * b->sol[i];
    }
    vol->t_last = t;
  }
  return EL_OK;
}

/* Takes the last deform's volume correction back out of ds->cur, so that a warm start goes on
 * from the iteration's own result (its rotations were fitted there, and the stop test of the
 * first solve measures from there). */
static void undo_volume_correction(ElBind *b)
{
  ElVolume *vol = &b->detail.volume;
  const size_t n = (size_t)b->sys.n;
  const int *uv = b->sys.unknown_verts;
  if (vol->tris == NULL || vol->t_last == 0.0) {
    return;
  }
  for (size_t k = 0; k < 3; k++) {
    for (size_t i = 0; i < n; i++) {
      b->detail.cur[k * n + i] -= vol->t_last * vol->grad[3 * (size_t)uv[i] + k];
    }
  }
  vol->t_last = 0.0;
}

static ElStatus nonfinite_error(ElError *err)
{
  return el_error_set(err,
                      EL_ERR_NONFINITE,
                      "the detail-preserving iteration produced non-finite positions; "
                      "lower the detail strength or use detail none");
}

/* ARAP's iteration after the first solve: L-BFGS on the merit f(x) = min_R E(x, R) / 4
 * (+ soft penalty), whose gradient is M x - rhs(R(x)): the plain alternation is the step
 * x - M^-1 grad, so with H_0 = gamma M^-1 (the factor of the bind; gamma 1 while the history
 * is empty) the first quasi-Newton step is the plain one. Each iteration: one solve for the
 * direction, one rotation fit at the trial point, which is kept if it satisfies Armijo's
 * condition; otherwise the history is dropped and the plain step taken (it never raises the
 * merit). The iteration stops on a short plain step. */
static ElStatus quasi_newton(
    ElBind *b, ElIterativeResult *res, int *r_count, double merit, double slack, ElError *err)
{
  ElDetailState *ds = &b->detail;
  const size_t n3 = 3 * (size_t)b->sys.n;
  int count = *r_count;
  double gamma = 1.0; /* H_0 = gamma M^-1 */
  el_lbfgs_reset(&ds->qn);
  merit_gradient(b, ds->cur, ds->grad);
  while (count < ds->max_outer) {
    int plain = ds->qn.count == 0; /* this step is the plain alternation's */
    memcpy(b->rhs, ds->grad, sizeof(double) * n3);
    el_lbfgs_first_loop(&ds->qn, b->rhs);
    ElStatus st = solve_direction(b, res, err);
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
      merit_t = trial_step(b, &slack_t, &step);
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
      st = solve_direction(b, res, err);
      if (st != EL_OK) {
        return st;
      }
      count++;
      merit_t = trial_step(b, &slack_t, &step);
    }
    if (!isfinite(step)) {
      return nonfinite_error(err);
    }
    /* the step length the merit's parabola along this step asks for: phi(t) = merit + slope t
     * + c t^2 through phi(1) = merit_t; the next step is scaled by it (within a factor of 2 a
     * step, and gamma within [1, EL_DETAIL_QN_SCALE_MAX]) */
    if (ds->qn.count > 0) {
      const double c = merit_t - merit - slope;
      const double t_best = c > 0.0 ? -slope / (2.0 * c) : 2.0;
      gamma = fmin(fmax(gamma * fmin(fmax(t_best, 0.5), 2.0), 1.0), EL_DETAIL_QN_SCALE_MAX);
    }
    swap_ptr(&ds->cur, &ds->cand);
    swap_ptr(&ds->rot, &ds->rot_cand);
    merit = merit_t;
    slack = slack_t;
    if (ds->merit_trace != NULL && count - 1 < ds->max_outer) {
      ds->merit_trace[count - 1] = merit;
    }
    if (count >= ds->max_outer || (step <= ds->stop_distance && plain)) {
      break;
    }
    swap_ptr(&ds->grad, &ds->grad_prev);
    merit_gradient(b, ds->cur, ds->grad);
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

/* DEND's and SR-ARAP's iteration after the first solve: the alternation, each iteration
 * also forming the Anderson-accelerated candidate from the last iterates and keeping
 * whichever of the plain step and the candidate has the lower merit (Peng et al.'s
 * safeguard); a rejected candidate restarts the acceleration. (DEND's corner rotations and
 * SR-ARAP's Jacobi sweep do not minimize the merit for the positions, so its gradient is not
 * M x - rhs and the quasi-Newton iteration does not apply.) */
static ElStatus accelerated_alternation(
    ElBind *b, ElIterativeResult *res, int *r_count, double merit, ElError *err)
{
  ElDetailState *ds = &b->detail;
  const size_t n = (size_t)b->sys.n;
  int count = *r_count;
  el_anderson_reset(&ds->aa);
  while (count < ds->max_outer) {
    build_rhs(b);
    const ElStatus st = el_bind_solve(b, b->rhs, b->sol, res, err);
    if (st != EL_OK) {
      return st;
    }
    count++;
    const double *g = b->sol;
    const double step = max_step(b, g, ds->cur);
    if (!isfinite(step)) {
      return nonfinite_error(err);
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
      merit_cand = local_step(b, ds->cand, ds->rot_cand, NULL);
    }
    if (merit_cand <= merit) {
      swap_ptr(&ds->cur, &ds->cand);
      swap_ptr(&ds->rot, &ds->rot_cand);
      merit = merit_cand;
    }
    else {
      memcpy(ds->cur, g, sizeof(double) * 3 * n);
      merit = local_step(b, g, ds->rot_plain, NULL);
      swap_ptr(&ds->rot, &ds->rot_plain);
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

ElStatus el_detail_deform(ElBind *b, ElIterativeResult *res, int *r_outer, ElError *err)
{
  ElDetailState *ds = &b->detail;
  const size_t n = (size_t)b->sys.n, nvs = (size_t)ds->num_verts;
  double *X = b->out;
  *r_outer = 0;

  /* every target at rest: X' = X, R = I is the exact fixed point */
  int zero_rhs = 1;
  for (size_t i = 0; i < 3 * n && zero_rhs; i++) {
    zero_rhs = b->rhs_con[i] == 0.0;
  }
  if (zero_rhs) {
    memset(b->sol, 0, sizeof(double) * 3 * n);
    memset(ds->cur, 0, sizeof(double) * 3 * n);
    for (size_t v = 0; v < nvs; v++) {
      memcpy(ds->rot + 9 * v, I3, sizeof(I3));
    }
    /* the rest shape encloses the rest volume (kept without a solve); a part whose every
     * vertex is constrained can still have moved */
    if (ds->volume.tris != NULL) {
      const ElStatus st = restore_volume(b, res, err);
      if (st != EL_OK) {
        return st;
      }
    }
    el_scatter_solution(b, ds->cur, X);
    memcpy(ds->warm, X, sizeof(double) * 3 * nvs);
    memcpy(ds->last_rhs, b->rhs_con, sizeof(double) * 3 * n);
    memcpy(b->sol, ds->cur, sizeof(double) * 3 * n);
    ds->have_warm = 1;
    return EL_OK;
  }

  /* the same targets as the previous deform (a viewport redraw, a re-evaluated frame): its
   * result, bit for bit, without a solve */
  if (ds->have_warm && memcmp(b->rhs_con, ds->last_rhs, sizeof(double) * 3 * n) == 0) {
    memcpy(X, ds->warm, sizeof(double) * 3 * nvs);
    return EL_OK;
  }

  /* the start: the previous deform's rotations (a warm start), or the rotations of the
   * linear energy's solution, or the identity */
  ElStatus st = EL_OK;
  const int warm = ds->have_warm;
  if (warm) {
    undo_volume_correction(b);
  }
  if (ds->arap.order != NULL) {
    /* the constrained vertices' targets (b->out holds them) by slot */
    el_arap_gather_all(&ds->arap, &b->threads, b->out, ds->num_verts);
  }
  if (!warm) {
    for (size_t v = 0; v < nvs; v++) {
      memcpy(ds->rot + 9 * v, I3, sizeof(I3));
    }
    if (b->linear_start != NULL) {
      st = linear_start(b, res, err);
      if (st != EL_OK) {
        return st;
      }
    }
  }
  build_rhs(b);
  st = el_bind_solve(b, b->rhs, b->sol, res, err);
  if (st != EL_OK) {
    return st;
  }
  int count = 1;
  /* with a warm start ds->cur still holds the previous result: stop at once if this solve
   * lands within the tolerance of it */
  const int done = warm && max_step(b, b->sol, ds->cur) <= ds->stop_distance;
  memcpy(ds->cur, b->sol, sizeof(double) * 3 * n);
  double merit = INFINITY, slack = 0.0;
  if (count < ds->max_outer && !done) {
    merit = local_step(b, ds->cur, ds->rot_plain, &slack);
    swap_ptr(&ds->rot, &ds->rot_plain);
    if (ds->merit_trace != NULL) {
      ds->merit_trace[0] = merit;
    }
  }
  if (count < ds->max_outer && !done) {
    st = el_detail_uses_quasi_newton(ds) ? quasi_newton(b, res, &count, merit, slack, err) :
                                           accelerated_alternation(b, res, &count, merit, err);
    if (st != EL_OK) {
      return st;
    }
  }
  if (ds->volume.tris != NULL) {
    st = restore_volume(b, res, err);
    if (st != EL_OK) {
      return st;
    }
  }
  el_scatter_solution(b, ds->cur, X);
  *r_outer = count;
  memcpy(ds->warm, X, sizeof(double) * 3 * nvs);
  memcpy(ds->last_rhs, b->rhs_con, sizeof(double) * 3 * n);
  /* the iterative solvers start the next deform's first solve from b->sol */
  memcpy(b->sol, ds->cur, sizeof(double) * 3 * n);
  ds->have_warm = 1;
  return EL_OK;
}
