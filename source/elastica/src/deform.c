/*
 * deform.c - el_deform, el_deform_float, el_bind_reset_warm_start.
 *
 * A deform reads the targets of the FIXED and HANDLE vertices only, checks them finite
 * (EL_ERR_NONFINITE names the first bad vertex), forms the constrained displacements
 * d_c = C - X_c, the right-hand side of the bound system, solves (or runs the detail modes' loop,
 * detail.c)
 * and assembles the output in the handle's own buffer:
 *   hard: constrained vertex = its target, copied (bitwise equal); free = rest + d;
 *   soft: every vertex of a triangle = rest + d (constraints are penalties);
 *   loose (no triangle): FIXED/HANDLE -> target, FREE -> rest, or, if attached to a
 *   vertex it sits on (topology.c: an unmerged double), that vertex's result plus their
 *   (zero-length) rest offset.
 * The caller's r_positions is written only after everything succeeded, so an error leaves
 * it untouched and targets may alias r_positions. Nothing here allocates: every buffer
 * was made by el_bind (direct solves reuse their workspaces, see direct.c). The one
 * exception is the first deform of an imported handle (el_bind_import), which binds its
 * general path first (el_bind_realize).
 *
 * Loops over all vertices run in parallel with a fixed static split; the only reduction
 * (is any target non-finite) is an OR, whose result does not depend on the schedule. The
 * solve runs with the fixed BLAS/OpenMP thread count of threads.c. So the positions are
 * bitwise the same for any number of threads.
 */
#include "solver.h"

#include <float.h>
#include <math.h>
#include <string.h>

typedef struct ScatterCtx {
  const ElBind *b;
  const double *sol;
  double *out;
} ScatterCtx;

static void scatter_range(void *ctx, long lo, long hi)
{
  const ScatterCtx *cx = ctx;
  const size_t n = (size_t)cx->b->sys.n;
  const int *uv = cx->b->sys.unknown_verts;
  const double *rest = cx->b->rest;
  for (long i = lo; i < hi; i++) {
    const size_t v = (size_t)uv[i];
    for (size_t k = 0; k < 3; k++) {
      cx->out[3 * v + k] = rest[3 * v + k] + cx->sol[k * n + (size_t)i];
    }
  }
}

void el_scatter_solution(const ElBind *b, const double *sol, double *out)
{
  ScatterCtx cx = {b, sol, out};
  el_parallel_range(&b->threads, (long)b->sys.n, scatter_range, &cx);
}

ElStatus el_bind_solve(
    ElBind *b, const double *rhs, double *sol, ElIterativeResult *res, ElError *err)
{
  if (b->sys.n == 0) {
    return EL_OK;
  }
  if (b->use_direct && b->direct.super.L != NULL) {
    /* supernodal.c: its own two threads, no BLAS */
    el_supernodal_solve3(&b->direct.super, &b->threads, rhs, sol);
    return EL_OK;
  }
  if (b->use_direct) {
    /* CHOLMOD / UMFPACK with the fixed thread count (threads.c), restored after */
    const ElThreadsSaved saved = el_threads_pin(&b->threads, EL_CHOLMOD_THREADS);
    const ElStatus st = el_direct_solve(&b->direct, rhs, sol, &b->cc, err);
    el_threads_restore(&b->threads, saved);
    return st;
  }
  el_iterative_solve(&b->iter, rhs, sol, res);
  return EL_OK;
}

static const char *role_name(const ElBind *b, size_t v)
{
  return b->part.reads_target[v] == EL_ROLE_FIXED ? "fixed" : "handle";
}

static inline int finite3(const double *t)
{
  return isfinite(t[0]) && isfinite(t[1]) && isfinite(t[2]);
}

/* The per-vertex steps of a general deform before the solve, over a range of vertices
 * (or of constrained slots), and the checks after it. */
typedef struct StepCtx {
  ElBind *b;
  const double *targets;
  int flag;
} StepCtx;

static void check_targets_range(void *ctx, long lo, long hi)
{
  StepCtx *cx = ctx;
  const unsigned char *reads = cx->b->part.reads_target;
  int bad = 0;
  for (long v = lo; v < hi; v++) {
    bad |= reads[v] && !finite3(cx->targets + 3 * v);
  }
  if (bad) {
    el_flag_set(&cx->flag);
  }
}

/* constrained displacements d_c = C - X_c, column-major num_con x 3 */
static void displacements_range(void *ctx, long lo, long hi)
{
  StepCtx *cx = ctx;
  const ElBind *b = cx->b;
  const size_t nc = (size_t)b->part.num_con;
  for (long c = lo; c < hi; c++) {
    const size_t v = (size_t)b->part.con_verts[c];
    for (size_t k = 0; k < 3; k++) {
      b->dc[k * nc + (size_t)c] = cx->targets[3 * v + k] - b->rest[3 * v + k];
    }
  }
}

/* output: rest everywhere, targets where they are exact */
static void output_init_range(void *ctx, long lo, long hi)
{
  StepCtx *cx = ctx;
  const ElBind *b = cx->b;
  const ElPartition *part = &b->part;
  const int soft = b->sys.soft;
  for (long v = lo; v < hi; v++) {
    const int exact = part->reads_target[v] && (!soft || part->vert_slot[v] < 0);
    const double *src = exact ? cx->targets + 3 * v : b->rest + 3 * v;
    double *o = b->out + 3 * v;
    o[0] = src[0];
    o[1] = src[1];
    o[2] = src[2];
  }
}

static void check_output_range(void *ctx, long lo, long hi)
{
  StepCtx *cx = ctx;
  int bad = 0;
  for (long v = lo; v < hi; v++) {
    bad |= !finite3(cx->b->out + 3 * v);
  }
  if (bad) {
    el_flag_set(&cx->flag);
  }
}

ElStatus el_deform_general(ElBind *b, const double *targets, ElDeformInfo *r_info, ElError *err)
{
  const ElPartition *part = &b->part;
  const long nvs = b->num_verts;
  StepCtx cx = {b, targets, 0};
  el_parallel_range(&b->threads, nvs, check_targets_range, &cx);
  if (cx.flag) {
    long v = 0;
    while (v < nvs && !(part->reads_target[v] && !finite3(targets + 3 * v))) {
      v++;
    }
    const double *t = targets + 3 * v;
    return el_error_set(err,
                        EL_ERR_NONFINITE,
                        "the target of %s vertex %ld is not finite (%g, %g, %g); fix the "
                        "positions given for the fixed and handle vertices",
                        role_name(b, (size_t)v),
                        v,
                        t[0],
                        t[1],
                        t[2]);
  }
  el_parallel_range(&b->threads, part->num_con, displacements_range, &cx);
  el_parallel_range(&b->threads, nvs, output_init_range, &cx);
  el_system_constraint_rhs(&b->sys, part, b->dc, b->rhs_con);

  ElIterativeResult res = {0, 0.0, 1};
  int outer = 0;
  ElStatus st;
  if (b->use_detail) {
    st = el_detail_deform(b, &res, &outer, err);
  }
  else {
    st = el_bind_solve(b, b->rhs_con, b->sol, &res, err);
    if (st == EL_OK) {
      el_scatter_solution(b, b->sol, b->out);
    }
  }
  if (st != EL_OK) {
    return st;
  }
  if (b->attach != NULL) {
    for (long v = 0; v < nvs; v++) {
      const int a = b->attach[v];
      if (a >= 0 && !part->reads_target[v]) {
        for (size_t k = 0; k < 3; k++) {
          b->out[3 * v + k] = b->out[3 * (size_t)a + k] +
                              (b->rest[3 * v + k] - b->rest[3 * (size_t)a + k]);
        }
      }
    }
  }
  cx.flag = 0;
  el_parallel_range(&b->threads, nvs, check_output_range, &cx);
  if (cx.flag) {
    long v = 0;
    while (v < nvs && finite3(b->out + 3 * v)) {
      v++;
    }
    return el_error_set(err,
                        EL_ERR_NONFINITE,
                        "the solve produced a non-finite position at vertex %ld; the "
                        "system is ill-conditioned (try the direct solver or other "
                        "constraints)",
                        v);
  }
  r_info->iterations = res.iterations;
  r_info->residual = b->use_direct ? 0.0 : res.residual;
  r_info->converged = b->use_direct ? 1 : res.converged;
  r_info->detail_iterations = outer;
  r_info->volume_before = b->use_detail ? b->detail.volume_before : 0.0;
  r_info->volume_restored = b->use_detail ? b->detail.volume_restored : 0;
  r_info->path = EL_PATH_GENERAL;
  return EL_OK;
}

typedef struct ConvertCtx {
  const double *d;
  float *f;
  const float *fin;
  double *dout;
} ConvertCtx;

static void to_float_range(void *ctx, long lo, long hi)
{
  const ConvertCtx *cx = ctx;
  for (long i = lo; i < hi; i++) {
    cx->f[i] = (float)cx->d[i];
  }
}

static void to_double_range(void *ctx, long lo, long hi)
{
  const ConvertCtx *cx = ctx;
  for (long i = lo; i < hi; i++) {
    cx->dout[i] = (double)cx->fin[i];
  }
}

/* The first vertex whose result does not fit in a float (|x| > FLT_MAX), or -1. */
static long float_overflow_vertex(const ElBind *b)
{
  const long n = 3 * (long)b->num_verts;
  for (long i = 0; i < n; i++) {
    if (!(fabs(b->out[i]) <= FLT_MAX)) {
      return i / 3;
    }
  }
  return -1;
}

void el_out_to_float(const ElBind *b, float *r_positions)
{
  ConvertCtx cx = {b->out, r_positions, NULL, NULL};
  el_parallel_range(&b->threads, 3 * (long)b->num_verts, to_float_range, &cx);
}

static ElStatus deform_check_args(const ElBind *b,
                                  const void *targets,
                                  const void *r_positions,
                                  ElError *err)
{
  if (b == NULL) {
    return el_error_set(err,
                        EL_ERR_INVALID_ARGUMENT,
                        "no bind handle was given (bind is NULL); call el_bind first");
  }
  if (targets == NULL) {
    return el_error_set(
        err, EL_ERR_INVALID_ARGUMENT, "no target positions were given (targets is NULL)");
  }
  if (r_positions == NULL) {
    return el_error_set(
        err, EL_ERR_INVALID_ARGUMENT, "no output array was given (r_positions is NULL)");
  }
  return EL_OK;
}

ElStatus el_deform_finish(
    ElStatus st, ElDeformInfo *local, int built, double t0, ElDeformInfo *info, ElError *err)
{
  if (st != EL_OK) {
    if (info) {
      memset(info, 0, sizeof(*info));
      info->built_factor = built;
    }
    return st;
  }
  local->built_factor = built;
  local->seconds = el_now_seconds() - t0;
  if (info) {
    *info = *local;
  }
  el_error_clear(err);
  return EL_OK;
}

/* The handle that solves: the bind itself, or the general path of an imported one (built
 * now if needed). */
static ElStatus general_of(ElBind *bind, ElBind **r_g, int *r_built, ElError *err)
{
  const ElStatus st = el_bind_realize(bind, r_built, err);
  *r_g = bind->deferred ? bind->general : bind;
  return st;
}

ElStatus el_deform(
    ElBind *bind, const double *targets, double *r_positions, ElDeformInfo *info, ElError *err)
{
  const double t0 = el_now_seconds();
  ElDeformInfo local;
  memset(&local, 0, sizeof(local));
  ElBind *g = NULL;
  int built = 0;
  ElStatus st = deform_check_args(bind, targets, r_positions, err);
  if (st == EL_OK) {
    st = general_of(bind, &g, &built, err);
  }
  if (st == EL_OK) {
    st = el_deform_general(g, targets, &local, err);
  }
  if (st == EL_OK) {
    memcpy(r_positions, g->out, sizeof(double) * 3 * (size_t)g->num_verts);
  }
  return el_deform_finish(st, &local, built, t0, info, err);
}

ElStatus el_deform_float(
    ElBind *bind, const float *targets, float *r_positions, ElDeformInfo *info, ElError *err)
{
  const double t0 = el_now_seconds();
  ElDeformInfo local;
  memset(&local, 0, sizeof(local));
  ElBind *g = NULL;
  int built = 0;
  ElStatus st = deform_check_args(bind, targets, r_positions, err);
  if (st == EL_OK) {
    st = general_of(bind, &g, &built, err);
  }
  if (st == EL_OK) {
    ConvertCtx cx = {NULL, NULL, targets, g->targets_d};
    el_parallel_range(&g->threads, 3 * (long)g->num_verts, to_double_range, &cx);
    st = el_deform_general(g, g->targets_d, &local, err);
  }
  const long big = st == EL_OK ? float_overflow_vertex(g) : -1;
  if (big >= 0) {
    const double *o = g->out + 3 * big;
    st = el_error_set(err,
                      EL_ERR_NONFINITE,
                      "the result of vertex %ld (%g, %g, %g) does not fit in a float; use "
                      "el_deform (double) or scale the mesh down",
                      big,
                      o[0],
                      o[1],
                      o[2]);
  }
  if (st == EL_OK) {
    el_out_to_float(g, r_positions);
  }
  return el_deform_finish(st, &local, built, t0, info, err);
}

void el_bind_reset_warm_start(ElBind *bind)
{
  if (bind == NULL) {
    return;
  }
  if (bind->deferred) {
    if (bind->general != NULL) {
      el_bind_reset_warm_start(bind->general);
    }
    return;
  }
  bind->detail.have_warm = 0;
  /* the iterative solver's start vector too: the next deform behaves like the first */
  memset(bind->sol, 0, sizeof(double) * 3 * (size_t)bind->sys.n);
}
