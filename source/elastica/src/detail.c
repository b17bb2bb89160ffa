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
 * The iteration after the first solve: ARAP (and SR-ARAP without smoothing), whose local step
 * minimizes the merit for the positions, by quasi-Newton steps (quasi_newton.c); DEND and
 * SR-ARAP by the Anderson-accelerated alternation (alternation.c). Their common pieces, the
 * local step, the merit's gradient and the trial iterate, are in detail_step.c; Preserve
 * Volume's correction of the result is in volume_correction.c.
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
#include "detail.h"

#include <float.h>
#include <math.h>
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
  el_detail_local_step(b, L->sol, ds->rot_plain, NULL);
  el_detail_swap(&ds->rot, &ds->rot_plain);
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
      const ElStatus st = el_detail_restore_volume(b, res, err);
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
    el_detail_undo_volume_correction(b);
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
  el_detail_build_rhs(b);
  st = el_bind_solve(b, b->rhs, b->sol, res, err);
  if (st != EL_OK) {
    return st;
  }
  int count = 1;
  /* with a warm start ds->cur still holds the previous result: stop at once if this solve
   * lands within the tolerance of it */
  const int done = warm && el_detail_max_step(b, b->sol, ds->cur) <= ds->stop_distance;
  memcpy(ds->cur, b->sol, sizeof(double) * 3 * n);
  double merit = INFINITY, slack = 0.0;
  if (count < ds->max_outer && !done) {
    merit = el_detail_local_step(b, ds->cur, ds->rot_plain, &slack);
    el_detail_swap(&ds->rot, &ds->rot_plain);
    if (ds->merit_trace != NULL) {
      ds->merit_trace[0] = merit;
    }
  }
  if (count < ds->max_outer && !done) {
    st = el_detail_uses_quasi_newton(ds) ?
             el_detail_quasi_newton(b, res, &count, merit, slack, err) :
             el_detail_alternation(b, res, &count, merit, err);
    if (st != EL_OK) {
      return st;
    }
  }
  if (ds->volume.tris != NULL) {
    st = el_detail_restore_volume(b, res, err);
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
