/*
 * basis.c - the affine fast path: the basis of a linear energy's responses to each
 * handle's affine map, its dense per-frame combination, and the modifier's call that picks
 * the fast or the general path (elastica.h, "Handles and the affine fast path").
 *
 * Why it is exact: with detail NONE the bound system is linear, M d = R(d_c), and the
 * constraint right-hand side R is linear in the constrained displacements d_c. A HANDLE
 * vertex v of handle h with map M_h = [R_h | t_h] has (elastica.h)
 *     hard: d_c(v) = w_v (M_h - I) [X_v; 1],    soft: d_c(v) = (M_h - I) [X_v; 1],
 * FIXED vertices d_c = 0, so coordinate k of the displacement of every unknown is
 *     d_k = sum_h sum_j G_hj (M_h - I)[k][j],   G_hj = M^-1 R(e_hj),
 * with e_hj(v) = (hard: w_v; soft: 1) * (X_v,x | X_v,y | X_v,z | 1)[j] on the vertices of
 * handle h. The same matrix serves x, y and z, so 4 solves per handle (done 3 at a time
 * with the n x 3 block solve of the factor) give every G_hj. Vertices that are not
 * unknowns get rows of the same form: a hard constrained or loose HANDLE vertex its own
 * w_v [X_v; 1] (so it lands on its target), FIXED and loose FREE vertices zeros, a loose
 * double attached to a vertex (topology.c) that vertex's row. One uniform loop then
 * computes every vertex: X'_v = X_v + rows[v] . (M - I).
 *
 * The per-frame loops split the vertices statically over the OpenMP threads (the
 * combination only from EL_COMBINE_PARALLEL_MIN vertices: on machines of up to two
 * processors never, on larger ones from EL_PARALLEL_MIN) and every
 * vertex is computed by one thread in a fixed order, so the positions are bitwise the
 * same for any thread count. Nothing here allocates after bind.
 */
#include "solver.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

void el_basis_free(ElBasis *bs)
{
  free(bs->rows);
  free(bs->rest);
  free(bs->weight);
  free(bs->handle_of);
  free(bs->role);
  free(bs->con_verts);
  free(bs->coef);
  memset(bs, 0, sizeof(*bs));
}

ElStatus el_basis_tables(ElBasis *bs,
                         const ElMeshInput *mesh,
                         const ElParams *params,
                         int num_handles,
                         int with_rows,
                         ElError *err)
{
  memset(bs, 0, sizeof(*bs));
  const size_t nv = (size_t)mesh->num_verts;
  const size_t stride = 4 * (size_t)num_handles;
  bs->num_verts = mesh->num_verts;
  bs->num_handles = num_handles;
  bs->soft = params->constraint == EL_CONSTRAINT_SOFT;
  bs->key = el_basis_key(mesh, params);
  int num_con = 0;
  for (size_t v = 0; v < nv; v++) {
    num_con += mesh->roles[v] == EL_ROLE_FIXED || mesh->roles[v] == EL_ROLE_HANDLE;
  }
  bs->num_con = num_con;
  if (with_rows) {
    bs->rows = calloc(nv * stride, sizeof(float));
  }
  bs->rest = malloc(sizeof(float) * 3 * nv);
  bs->role = malloc(nv);
  bs->con_verts = malloc(sizeof(int) * (size_t)(num_con > 0 ? num_con : 1));
  bs->coef = malloc(sizeof(float) * 16 * (size_t)num_handles);
  const int want_weight = !bs->soft && mesh->weights != NULL;
  const int want_handle = mesh->handle_index != NULL;
  if (want_weight) {
    bs->weight = malloc(sizeof(float) * nv);
  }
  if (want_handle) {
    bs->handle_of = malloc(sizeof(int) * nv);
  }
  bs->bytes = sizeof(float) * nv * ((with_rows ? stride : 0) + 3 + (want_weight ? 1 : 0)) + nv +
              sizeof(int) * ((size_t)num_con + (want_handle ? nv : 0)) +
              sizeof(float) * 16 * (size_t)num_handles;
  if ((with_rows && !bs->rows) || !bs->rest || !bs->role || !bs->con_verts || !bs->coef ||
      (want_weight && !bs->weight) || (want_handle && !bs->handle_of)) {
    const size_t bytes = bs->bytes;
    el_basis_free(bs);
    return el_error_set(err,
                        EL_ERR_NO_MEMORY,
                        "out of memory allocating the fast-path basis (%zu bytes for %d "
                        "handles); bind with fewer handles or vertices",
                        bytes,
                        num_handles);
  }
  double lo[3] = {mesh->rest_co[0], mesh->rest_co[1], mesh->rest_co[2]};
  double hi[3] = {lo[0], lo[1], lo[2]};
  for (size_t v = 0; v < nv; v++) {
    for (int k = 0; k < 3; k++) {
      lo[k] = fmin(lo[k], mesh->rest_co[3 * v + k]);
      hi[k] = fmax(hi[k], mesh->rest_co[3 * v + k]);
    }
  }
  for (int k = 0; k < 3; k++) {
    bs->origin[k] = 0.5 * (lo[k] + hi[k]);
  }
  int c = 0;
  for (size_t v = 0; v < nv; v++) {
    const unsigned char r = mesh->roles[v];
    bs->role[v] = r;
    for (int k = 0; k < 3; k++) {
      bs->rest[3 * v + k] = (float)mesh->rest_co[3 * v + k];
    }
    if (r == EL_ROLE_FIXED || r == EL_ROLE_HANDLE) {
      bs->con_verts[c++] = (int)v;
    }
    if (want_weight) {
      bs->weight[v] = (float)mesh->weights[v];
    }
    if (want_handle) {
      bs->handle_of[v] = r == EL_ROLE_HANDLE ? mesh->handle_index[v] : -1;
    }
  }
  return EL_OK;
}

static inline int basis_handle(const ElBasis *bs, size_t v)
{
  return bs->handle_of ? bs->handle_of[v] : 0;
}

/* Weight of HANDLE vertex v in its constrained displacement: hard w_v, soft 1. */
static inline double basis_weight(const ElBasis *bs, size_t v)
{
  return bs->weight ? (double)bs->weight[v] : 1.0;
}

/* d_c of the unit pattern q = 4 h + j (see the top of the file) for constrained slot c. */
static double pattern_value(const ElBasis *bs, const ElBind *b, int q, size_t v)
{
  if (bs->role[v] != EL_ROLE_HANDLE || basis_handle(bs, v) != q / 4) {
    return 0.0;
  }
  const int j = q % 4;
  return basis_weight(bs, v) * (j < 3 ? b->rest[3 * v + (size_t)j] - bs->origin[j] : 1.0);
}

/* The constraint right-hand sides of basis columns q0 .. q0 + count - 1 into rhs (n x
 * count rounded up to a multiple of 3, column-major; the columns past count are zero),
 * three at a time through the deform buffers b->dc and b->rhs_con. */
static void basis_rhs(const ElBasis *bs, ElBind *b, int q0, int count, double *rhs)
{
  const ElPartition *part = &b->part;
  const size_t nc = (size_t)part->num_con;
  const size_t n = (size_t)b->sys.n;
  for (int g = 0; g < count; g += 3) {
    for (int k = 0; k < 3; k++) {
      const int q = q0 + g + k;
      for (size_t c = 0; c < nc; c++) {
        b->dc[(size_t)k * nc + c] = g + k < count ?
                                        pattern_value(bs, b, q, (size_t)part->con_verts[c]) :
                                        0.0;
      }
    }
    el_system_constraint_rhs(&b->sys, part, b->dc, b->rhs_con);
    memcpy(rhs + (size_t)g * n, b->rhs_con, sizeof(double) * n * 3);
  }
}

/* Basis columns per solve: all of them up to EL_BASIS_BLOCK (two handles), since a CHOLMOD
 * solve reads the whole factor once whatever its column count (at 1M vertices the factor is
 * 1.2 GB): one handle's 4 columns in one solve instead of two 3-column ones. */
#define EL_BASIS_BLOCK 8

ElStatus el_basis_solve(ElBasis *bs, ElBind *b, ElProgress *progress, ElError *err)
{
  const size_t n = (size_t)b->sys.n;
  const int stride = 4 * bs->num_handles;
  const int *uv = b->sys.unknown_verts;
  const int block = b->direct.kind == EL_DIRECT_CHOLMOD ?
                        (stride < EL_BASIS_BLOCK ? stride : EL_BASIS_BLOCK) :
                        3;
  const size_t cols = 3 * (size_t)((block + 2) / 3);
  double *rhs = malloc(sizeof(double) * (n > 0 ? n : 1) * cols);
  double *sol = malloc(sizeof(double) * (n > 0 ? n : 1) * cols);
  if (rhs == NULL || sol == NULL) {
    free(rhs);
    free(sol);
    return el_error_set(err,
                        EL_ERR_NO_MEMORY,
                        "out of memory allocating the basis solve (%zu bytes)",
                        2 * sizeof(double) * n * cols);
  }
  ElStatus st = EL_OK;
  for (int q0 = 0; q0 < stride && st == EL_OK; q0 += block) {
    if (el_progress(progress, EL_STAGE_BASIS, (double)q0 / stride)) {
      st = el_progress_cancelled(err, EL_STAGE_BASIS);
      break;
    }
    const int count = stride - q0 < block ? stride - q0 : block;
    basis_rhs(bs, b, q0, count, rhs);
    if (b->direct.kind == EL_DIRECT_CHOLMOD) {
      st = el_direct_solve_block(&b->direct, rhs, sol, count, &b->cc, err);
    }
    else {
      ElIterativeResult res = {0, 0.0, 1};
      st = el_bind_solve(b, rhs, sol, &res, err);
    }
    for (int k = 0; k < count && st == EL_OK; k++) {
      const double *col = sol + (size_t)k * n;
      for (size_t i = 0; i < n; i++) {
        bs->rows[(size_t)uv[i] * (size_t)stride + (size_t)(q0 + k)] = (float)col[i];
      }
    }
  }
  free(rhs);
  free(sol);
  if (st != EL_OK) {
    return st;
  }
  const ElPartition *part = &b->part;
  const size_t nv = (size_t)bs->num_verts;
  /* vertices that take their target (hard constrained, loose constrained) */
  for (size_t v = 0; v < nv; v++) {
    if (bs->role[v] == EL_ROLE_HANDLE && (!bs->soft || part->vert_slot[v] < 0)) {
      float *row = bs->rows + v * (size_t)stride;
      const int h = basis_handle(bs, v);
      /* a loose soft handle takes its target M_h X_v (weight 1); otherwise w_v [X_v; 1] */
      const double w = bs->soft ? 1.0 : basis_weight(bs, v);
      for (int j = 0; j < 4; j++) {
        row[4 * h + j] = (float)(w * (j < 3 ? b->rest[3 * v + (size_t)j] - bs->origin[j] : 1.0));
      }
    }
  }
  if (b->attach != NULL) {
    for (size_t v = 0; v < nv; v++) {
      const int a = b->attach[v];
      if (a >= 0 && !part->reads_target[v]) {
        memcpy(bs->rows + v * (size_t)stride,
               bs->rows + (size_t)a * (size_t)stride,
               sizeof(float) * (size_t)stride);
      }
    }
  }
  for (size_t i = 0; i < nv * (size_t)stride; i++) {
    if (!isfinite(bs->rows[i])) {
      return el_error_set(err,
                          EL_ERR_NONFINITE,
                          "the fast-path basis is not finite at vertex %zu; the system is "
                          "ill-conditioned",
                          i / (size_t)stride);
    }
  }
  return EL_OK;
}

/* ---- per frame ------------------------------------------------------------------------ */

/* EL_ERR_NONFINITE naming the first non-finite entry of the num_handles maps, else EL_OK. */
static ElStatus affine_check_finite(int num_handles, const double *affine, ElError *err)
{
  for (int i = 0; i < 12 * num_handles; i++) {
    if (!isfinite(affine[i])) {
      return el_error_set(err,
                          EL_ERR_NONFINITE,
                          "the map of handle %d is not finite (row %d, column %d is %g); "
                          "check the handle object's transform",
                          i / 12,
                          (i % 12) / 4,
                          i % 4,
                          affine[i]);
    }
  }
  return EL_OK;
}

/* coef from the maps: in coordinates centred on o, M'(y) = M(y + o) - o has the linear part
 * A of M and the translation A o + t - o, so (M' - I) = [A - I | (A - I) o + t]. Computed
 * in double, stored in float columns for the combination. EL_ERR_NONFINITE for a bad map. */
static ElStatus basis_coefficients(ElBasis *bs, const double *affine, ElError *err)
{
  const ElStatus st = affine_check_finite(bs->num_handles, affine, err);
  if (st != EL_OK) {
    return st;
  }
  for (int h = 0; h < bs->num_handles; h++) {
    const double *m = affine + 12 * h;
    float *col = bs->coef + 16 * h;
    for (int k = 0; k < 3; k++) {
      double t = m[4 * k + 3];
      for (int j = 0; j < 3; j++) {
        const double d = m[4 * k + j] - (k == j ? 1.0 : 0.0);
        col[4 * j + k] = (float)d;
        t += d * bs->origin[j];
      }
      col[4 * 3 + k] = (float)t;
    }
    for (int j = 0; j < 4; j++) {
      col[4 * j + 3] = 0.0f;
    }
  }
  return EL_OK;
}

typedef struct CombineCtx {
  const ElBasis *bs;
  float *out;
} CombineCtx;

/* Four floats in one SIMD register (GCC / Clang vector extension): the combination of a
 * vertex is sum_q rows[v][q] * coef[q], a 3 x 4H matrix times a vector, done as 4H
 * broadcast multiply-adds on (x, y, z, 0), summed in the order of q. Every vertex is summed
 * in the same order by one thread, so the result does not depend on the split. */
typedef float ElFloat4 __attribute__((vector_size(16)));

static inline ElFloat4 float4_load(const float *p)
{
  ElFloat4 x;
  memcpy(&x, p, sizeof(x));
  return x;
}

/* The displacement of a vertex (stride = 4H >= 4; lane 3 is 0, as the coefficients' fourth
 * row is). */
static inline ElFloat4 vertex_displacement(const float *r, const float *coef, int stride)
{
  ElFloat4 acc = r[0] * float4_load(coef);
  for (int q = 1; q < stride; q++) {
    acc += r[q] * float4_load(coef + 4 * q);
  }
  return acc;
}

/* rest + d of vertex v into out, as three floats (the last vertex of a range: the fourth
 * float belongs to the next vertex, which another thread may be writing). */
static inline void vertex_store3(float *o, const float *x, ElFloat4 d)
{
  o[0] = x[0] + d[0];
  o[1] = x[1] + d[1];
  o[2] = x[2] + d[2];
}

/* One handle, the common case: its 4 coefficient columns stay in registers, and rest and
 * output move as 16 bytes per vertex (x, y, z and the next vertex's x, which the next
 * iteration overwrites: its lane is x + 0, as the coefficients' fourth row is 0; so not on a
 * range's last vertex). Same lanes, same order as vertex_displacement: the same bits. This
 * loop is what the fast path costs; written per lane with scalar stores it took about twice
 * the time at 100k vertices. */
static void combine_range_one(void *ctx, long lo, long hi)
{
  const CombineCtx *cx = ctx;
  const float *rows = cx->bs->rows, *rest = cx->bs->rest, *coef = cx->bs->coef;
  const ElFloat4 c0 = float4_load(coef), c1 = float4_load(coef + 4);
  const ElFloat4 c2 = float4_load(coef + 8), c3 = float4_load(coef + 12);
  float *out = cx->out;
  long v = lo;
  for (; v + 1 < hi; v++) {
    const float *r = rows + 4 * (size_t)v;
    ElFloat4 acc = r[0] * c0;
    acc += r[1] * c1;
    acc += r[2] * c2;
    acc += r[3] * c3;
    const ElFloat4 x = float4_load(rest + 3 * (size_t)v) + acc;
    memcpy(out + 3 * (size_t)v, &x, sizeof(x));
  }
  if (v < hi) {
    vertex_store3(out + 3 * (size_t)v,
                  rest + 3 * (size_t)v,
                  vertex_displacement(rows + 4 * (size_t)v, coef, 4));
  }
}

/* Several handles: 4H columns per vertex, the same 16-byte moves. */
static void combine_range(void *ctx, long lo, long hi)
{
  const CombineCtx *cx = ctx;
  const int stride = 4 * cx->bs->num_handles;
  const float *rows = cx->bs->rows, *rest = cx->bs->rest, *coef = cx->bs->coef;
  float *out = cx->out;
  long v = lo;
  for (; v + 1 < hi; v++) {
    const ElFloat4 d = vertex_displacement(rows + (size_t)v * (size_t)stride, coef, stride);
    const ElFloat4 x = float4_load(rest + 3 * (size_t)v) + d;
    memcpy(out + 3 * (size_t)v, &x, sizeof(x));
  }
  if (v < hi) {
    vertex_store3(out + 3 * (size_t)v,
                  rest + 3 * (size_t)v,
                  vertex_displacement(rows + (size_t)v * (size_t)stride, coef, stride));
  }
}

static void basis_combine(const ElBind *b, float *out)
{
  CombineCtx cx = {&b->basis, out};
  const ElRangeFn fn = b->basis.num_handles == 1 ? combine_range_one : combine_range;
  if (b->basis.num_verts >= b->threads.combine_min) {
    el_parallel_range(&b->threads, b->basis.num_verts, fn, &cx);
  }
  else {
    fn(&cx, 0, b->basis.num_verts);
  }
}

static ElStatus affine_check_args(const ElBind *b,
                                  const double *affine,
                                  const void *out,
                                  ElError *err)
{
  if (b == NULL) {
    return el_error_set(err,
                        EL_ERR_INVALID_ARGUMENT,
                        "no bind handle was given (bind is NULL); call el_bind first");
  }
  if (affine == NULL || out == NULL) {
    return el_error_set(err,
                        EL_ERR_INVALID_ARGUMENT,
                        "no handle maps or no output array was given (NULL pointer)");
  }
  return EL_OK;
}

ElStatus el_deform_affine(ElBind *bind,
                          const double *handle_affine,
                          float *r_positions,
                          ElDeformInfo *info,
                          ElError *err)
{
  const double t0 = el_now_seconds();
  ElStatus st = affine_check_args(bind, handle_affine, r_positions, err);
  if (st == EL_OK && !bind->has_basis) {
    st = el_error_set(err,
                      EL_ERR_INVALID_ARGUMENT,
                      "this bind has no fast-path basis (it needs detail mode none and the "
                      "direct solver); use el_deform or el_deform_handles");
  }
  if (st == EL_OK) {
    st = basis_coefficients(&bind->basis, handle_affine, err);
  }
  if (info) {
    memset(info, 0, sizeof(*info));
  }
  if (st != EL_OK) {
    return st;
  }
  basis_combine(bind, r_positions);
  if (info) {
    info->converged = 1;
    info->path = EL_PATH_FAST;
    info->seconds = el_now_seconds() - t0;
  }
  el_error_clear(err);
  return EL_OK;
}

typedef struct RestCtx {
  const ElBasis *bs;
  const float *co;
  int moved;
} RestCtx;

static void at_rest_range(void *ctx, long lo, long hi)
{
  RestCtx *cx = ctx;
  int moved = 0;
  for (long c = lo; c < hi; c++) {
    const size_t v = (size_t)cx->bs->con_verts[c];
    const float *x = cx->bs->rest + 3 * v, *y = cx->co + 3 * v;
    moved |= x[0] != y[0] || x[1] != y[1] || x[2] != y[2];
  }
  if (moved) {
    el_flag_set(&cx->moved);
  }
}

int el_bind_inputs_at_rest(const ElBind *bind, const float *co)
{
  if (bind == NULL || co == NULL) {
    return 0;
  }
  RestCtx cx = {&bind->basis, co, 0};
  el_parallel_range(&bind->threads, bind->basis.num_con, at_rest_range, &cx);
  return !cx.moved;
}

typedef struct TargetsCtx {
  const ElBasis *bs;
  const float *co;
  const double *affine;
  double *t;
} TargetsCtx;

/* General-path targets from the input and the maps (elastica.h, el_deform_handles). */
static void targets_range(void *ctx, long lo, long hi)
{
  const TargetsCtx *cx = ctx;
  const ElBasis *bs = cx->bs;
  for (long v = lo; v < hi; v++) {
    const double x = cx->co[3 * v], y = cx->co[3 * v + 1], z = cx->co[3 * v + 2];
    double *o = cx->t + 3 * v;
    o[0] = x;
    o[1] = y;
    o[2] = z;
    if (bs->role[v] != EL_ROLE_HANDLE) {
      continue;
    }
    const double *m = cx->affine + 12 * basis_handle(bs, (size_t)v);
    const double w = bs->soft ? 1.0 : basis_weight(bs, (size_t)v);
    for (int k = 0; k < 3; k++) {
      const double mk = m[4 * k] * x + m[4 * k + 1] * y + m[4 * k + 2] * z + m[4 * k + 3];
      o[k] += w * (mk - o[k]);
    }
  }
}

static void handle_targets(const ElBind *b, const float *co, const double *affine, double *t)
{
  TargetsCtx cx = {&b->basis, co, affine, t};
  el_parallel_range(&b->threads, b->basis.num_verts, targets_range, &cx);
}

ElStatus el_deform_handles(ElBind *bind,
                           const float *co,
                           const double *handle_affine,
                           float *r_positions,
                           ElDeformInfo *info,
                           ElError *err)
{
  const double t0 = el_now_seconds();
  ElStatus st = affine_check_args(bind, handle_affine, r_positions, err);
  if (st == EL_OK && co == NULL) {
    st = el_error_set(err, EL_ERR_INVALID_ARGUMENT, "no input positions were given (co is NULL)");
  }
  if (st != EL_OK) {
    if (info) {
      memset(info, 0, sizeof(*info));
    }
    return st;
  }
  if (bind->has_basis && el_bind_inputs_at_rest(bind, co)) {
    return el_deform_affine(bind, handle_affine, r_positions, info, err);
  }
  ElDeformInfo local;
  memset(&local, 0, sizeof(local));
  int built = 0;
  st = el_bind_realize(bind, &built, err);
  ElBind *g = bind->deferred ? bind->general : bind;
  if (st == EL_OK) {
    st = affine_check_finite(bind->num_handles, handle_affine, err);
  }
  if (st == EL_OK) {
    handle_targets(bind, co, handle_affine, g->targets_d);
    st = el_deform_general(g, g->targets_d, &local, err);
  }
  if (st == EL_OK) {
    el_out_to_float(g, r_positions);
  }
  return el_deform_finish(st, &local, built, t0, info, err);
}

/* ---- export / import -------------------------------------------------------------------- */

#define EL_BASIS_MAGIC 0x31424C45u /* "ELB1" */
#define EL_BASIS_VERSION 1u

size_t el_basis_size(const ElBind *bind)
{
  if (bind == NULL || !bind->has_basis) {
    return 0;
  }
  return (size_t)el_basis_count(bind->basis.num_verts, bind->basis.num_handles);
}

static void basis_header(const ElBasis *bs, unsigned int word[EL_BASIS_HEADER])
{
  word[0] = EL_BASIS_MAGIC;
  word[1] = EL_BASIS_VERSION;
  word[2] = (unsigned int)bs->num_verts;
  word[3] = (unsigned int)bs->num_handles;
  word[4] = (unsigned int)bs->soft;
  word[5] = (unsigned int)(bs->key & 0xffffffffu);
  word[6] = (unsigned int)(bs->key >> 32);
  word[7] = 0;
}

ElStatus el_basis_export(const ElBind *bind, float *r_basis, size_t count, ElError *err)
{
  const size_t size = el_basis_size(bind);
  if (r_basis == NULL || size == 0) {
    return el_error_set(err,
                        EL_ERR_INVALID_ARGUMENT,
                        size == 0 ? "this bind has no fast-path basis to export" :
                                    "no output array was given (r_basis is NULL)");
  }
  if (count != size) {
    return el_error_set(err,
                        EL_ERR_SIZE_MISMATCH,
                        "the basis has %zu floats but the array given has %zu",
                        size,
                        count);
  }
  unsigned int word[EL_BASIS_HEADER];
  basis_header(&bind->basis, word);
  memcpy(r_basis, word, sizeof(word));
  memcpy(r_basis + EL_BASIS_HEADER, bind->basis.rows, sizeof(float) * (size - EL_BASIS_HEADER));
  el_error_clear(err);
  return EL_OK;
}

ElStatus el_basis_load(ElBasis *bs, const float *blob, size_t count, ElError *err)
{
  const size_t size = (size_t)el_basis_count(bs->num_verts, bs->num_handles);
  if (blob == NULL || count < EL_BASIS_HEADER) {
    return el_error_set(err,
                        EL_ERR_SIZE_MISMATCH,
                        "the saved basis is missing or too short (%zu floats, the header alone "
                        "has %d); bind again",
                        blob == NULL ? (size_t)0 : count,
                        EL_BASIS_HEADER);
  }
  unsigned int want[EL_BASIS_HEADER], got[EL_BASIS_HEADER];
  basis_header(bs, want);
  memcpy(got, blob, sizeof(got));
  static const char *what[EL_BASIS_HEADER] = {"magic number",
                                              "format version",
                                              "vertex count",
                                              "handle count",
                                              "constraint mode",
                                              "key of the mesh and settings",
                                              "key of the mesh and settings",
                                              "reserved word"};
  for (int i = 0; i < EL_BASIS_HEADER; i++) {
    if (got[i] != want[i]) {
      return el_error_set(err,
                          EL_ERR_SIZE_MISMATCH,
                          "the saved basis does not belong to this mesh and these settings "
                          "(its %s is %u, expected %u); bind again",
                          what[i],
                          got[i],
                          want[i]);
    }
  }
  if (count != size) {
    return el_error_set(err,
                        EL_ERR_SIZE_MISMATCH,
                        "the saved basis has %zu floats, expected %zu for %d vertices and %d "
                        "handles; bind again",
                        count,
                        size,
                        bs->num_verts,
                        bs->num_handles);
  }
  const float *payload = blob + EL_BASIS_HEADER;
  for (size_t i = 0; i < size - EL_BASIS_HEADER; i++) {
    if (!isfinite(payload[i])) {
      return el_error_set(err,
                          EL_ERR_NONFINITE,
                          "the saved basis holds a non-finite value (entry %zu); bind again",
                          i);
    }
  }
  memcpy(bs->rows, payload, sizeof(float) * (size - EL_BASIS_HEADER));
  return EL_OK;
}
