/*
 * bind.c - el_bind, el_bind_free, el_bind_info.
 *
 * el_bind, in order: validate params and mesh (validate.c), topology, partition into
 * constrained / free / loose vertices (fails on a component without constraint), energy
 * operator of the mode (detail.c: the energy A and K = A for the linear mode; DEND, ARAP
 * and SR-ARAP build their own), the system (hard.c: K_ff, K_fc; soft.c: K + s P), symmetry test,
 * then direct:    factor once (direct.c); on EL_ERR_NO_MEMORY or EL_ERR_FACTORIZATION and
 *              params->allow_fallback, set up the iterative solver instead and say why in
 *              ElBindInfo.fallback_reason (a singular system is not retried: an iterative
 *              solve of it would not converge either);
 *   iterative: GMRES (hard) / LSQR (soft) workspaces (iterative.c);
 * and every deform buffer; then, for a linear energy with a direct factor, the affine
 * fast-path basis (basis.c). A and K are freed once the system holds its own copies; the
 * rest coordinates are copied, so a deform never reads the caller's mesh again.
 *
 * Progress: ElParams.progress is called at the start and end of every stage (topology,
 * operators, ordering, factorization, basis) and between the orderings and the basis
 * solves; a non-zero return cancels (EL_ERR_CANCELLED, everything freed). CHOLMOD runs
 * with a fixed BLAS/OpenMP thread count (threads.c), restored afterwards.
 *
 * el_bind_import makes a handle from a saved basis without building anything: it keeps an
 * owned copy of the mesh input, from which el_bind_realize binds the general path (a
 * second, basis-less handle in b->general) the first time a deform needs it.
 * On any failure everything is freed, *r_bind = NULL and err holds status and message.
 *
 * Every handle owns its cholmod_common (started by el_cholmod_start), so handles are
 * independent and may be used from different threads.
 */
#include "solver.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void mesh_copy_free(ElMeshInput *m)
{
  free((void *)m->rest_co);
  free((void *)m->tris);
  free((void *)m->roles);
  free((void *)m->weights);
  free((void *)m->handle_index);
  memset(m, 0, sizeof(*m));
}

void el_bind_free(ElBind *b)
{
  if (b == NULL) {
    return;
  }
  el_direct_free(&b->direct, &b->cc);
  el_iterative_free(&b->iter);
  el_detail_free(&b->detail, &b->cc);
  el_system_free(&b->sys, &b->cc);
  el_partition_free(&b->part);
  el_basis_free(&b->basis);
  el_bind_free(b->general);
  el_bind_free(b->linear_start);
  mesh_copy_free(&b->deferred_mesh);
  free(b->rest);
  free(b->attach);
  free(b->dc);
  free(b->rhs_con);
  free(b->rhs);
  free(b->sol);
  free(b->out);
  free(b->targets_d);
  if (b->cc_started) {
    cholmod_l_finish(&b->cc);
  }
  free(b);
}

static ElStatus bind_alloc_workspaces(ElBind *b, const double *rest_co, ElError *err)
{
  const size_t nvs = (size_t)b->num_verts;
  const size_t n = (size_t)b->sys.n;
  const size_t nc = (size_t)b->part.num_con;
  b->rest = malloc(sizeof(double) * 3 * nvs);
  b->dc = malloc(sizeof(double) * 3 * (nc > 0 ? nc : 1));
  b->rhs_con = malloc(sizeof(double) * 3 * (n > 0 ? n : 1));
  b->rhs = malloc(sizeof(double) * 3 * (n > 0 ? n : 1));
  b->sol = calloc(3 * (n > 0 ? n : 1), sizeof(double));
  b->out = malloc(sizeof(double) * 3 * nvs);
  b->targets_d = malloc(sizeof(double) * 3 * nvs);
  b->own_bytes = sizeof(double) * 3 * (3 * nvs + nc + 3 * n) + sizeof(ElBind);
  if (!b->rest || !b->dc || !b->rhs_con || !b->rhs || !b->sol || !b->out || !b->targets_d) {
    return el_error_set(err,
                        EL_ERR_NO_MEMORY,
                        "out of memory allocating the deform buffers (%zu bytes)",
                        b->own_bytes);
  }
  memcpy(b->rest, rest_co, sizeof(double) * 3 * nvs);
  return EL_OK;
}

/* Direct factorization, or the iterative set-up (requested, or as fallback). */
static ElStatus bind_solver(ElBind *b, int symmetric, ElProgress *progress, ElError *err)
{
  const ElParams *p = &b->params;
  b->use_direct = 0;
  if (p->solver == EL_SOLVER_DIRECT) {
    ElError ferr;
    el_error_clear(&ferr);
    ElStatus st = el_direct_factor_watched(
        &b->direct, b->sys.M, symmetric, progress, &b->cc, &ferr);
    if (st == EL_OK) {
      b->use_direct = 1;
      return EL_OK;
    }
    const int retry = p->allow_fallback && (st == EL_ERR_NO_MEMORY || st == EL_ERR_FACTORIZATION);
    if (!retry) {
      if (err) {
        *err = ferr;
      }
      return st;
    }
    b->info.fell_back = 1;
    snprintf(b->info.fallback_reason,
             sizeof(b->info.fallback_reason),
             "%s: %.120s",
             el_status_name(st),
             ferr.message);
  }
  if (el_progress(progress, EL_STAGE_FACTORIZATION, 0.0)) {
    return el_progress_cancelled(err, EL_STAGE_FACTORIZATION);
  }
  return el_iterative_setup(&b->iter, b->sys.M, b->sys.soft, p->tolerance, p->max_iterations, err);
}

static void bind_fill_info(ElBind *b, const ElTopology *topo, int symmetric)
{
  ElBindInfo *in = &b->info;
  in->num_verts = b->num_verts;
  in->num_tris = b->num_tris;
  in->num_fixed = b->part.num_fixed;
  in->num_handle = b->part.num_handle;
  in->num_free = b->part.num_free;
  in->num_loose = b->part.num_loose;
  in->num_attached = topo->num_attached;
  in->num_components = topo->num_components;
  in->symmetric = symmetric;
  in->factorized = b->use_direct;
  in->used_cholmod = b->use_direct && b->direct.kind == EL_DIRECT_CHOLMOD;
  in->system_size = b->sys.n;
  in->system_nnz = b->sys.M ? (long long)cholmod_l_nnz(b->sys.M, &b->cc) : 0;
  in->factor_nnz = b->use_direct ? b->direct.factor_nnz : 0;
  in->num_handles = b->num_handles;
  in->has_basis = b->has_basis;
  in->basis_bytes = b->has_basis ? b->basis.bytes : 0;
  in->num_orderings = b->direct.num_orderings;
  for (int i = 0; i < 4; i++) {
    in->orderings_tried[i] = b->direct.orderings_tried[i];
    in->ordering_lnz[i] = b->direct.ordering_lnz[i];
    in->ordering_seconds[i] = b->direct.ordering_seconds[i];
  }
  in->ordering_chosen = b->direct.ordering_chosen;
  in->single_precision = b->use_direct && b->direct.super.single != NULL;
  const ElPartition *pt = &b->part;
  const size_t part_bytes = sizeof(int) * ((size_t)pt->num_con + (size_t)pt->num_free +
                                           (size_t)pt->num_active + 2 * (size_t)pt->num_verts) +
                            (size_t)pt->num_verts;
  in->memory_bytes = b->own_bytes + part_bytes + b->cc.memory_inuse + b->direct.factor_bytes +
                     b->direct.super.bytes + b->iter.bytes + b->detail.bytes + b->basis.bytes +
                     (b->sys.penalty ? sizeof(double) * (size_t)b->sys.n : 0);
  in->linear_start = b->linear_start != NULL;
  if (b->linear_start != NULL) {
    in->memory_bytes += b->linear_start->info.memory_bytes;
  }
}

/* The linear start of a detail mode is bound inside the parent's basis stage: its progress
 * goes to the parent's callback as fractions of that stage, and a cancel cancels both. */
static int linear_start_progress(void *user, ElBindStage stage, double fraction)
{
  (void)stage;
  return el_progress((ElProgress *)user, EL_STAGE_BASIS, fraction);
}

/* b->linear_start for a detail mode with detail_start LINEAR, on the same solver: DEND's own
 * linear energy (its regularizer); for ARAP and SR-ARAP, which use neither Energy nor Laplacian,
 * the thin plate (bending) with the cotangent Laplacian, the defaults. A failure other than a
 * cancel (the linear system may be singular where the detail one is not) only leaves it NULL. */
static ElStatus bind_linear_start(
    ElBind *b, const ElMeshInput *mesh, const ElParams *params, ElProgress *progress, ElError *err)
{
  ElParams lp = *params;
  if (params->detail != EL_DETAIL_DEND) {
    ElParams defaults;
    el_params_default(&defaults);
    lp.energy = defaults.energy;
    lp.laplacian = defaults.laplacian;
    lp.stretch = defaults.stretch;
    lp.bend = defaults.bend;
  }
  lp.detail = EL_DETAIL_NONE;
  lp.allow_fallback = 0;
  lp.progress = progress->fn != NULL ? linear_start_progress : NULL;
  lp.progress_user = progress;
  ElError e;
  el_error_clear(&e);
  const ElStatus st = el_bind(mesh, &lp, &b->linear_start, &e);
  if (st == EL_ERR_CANCELLED) {
    return el_progress_cancelled(err, EL_STAGE_BASIS); /* the parent's stage */
  }
  if (b->linear_start != NULL &&
      (b->linear_start->sys.n != b->sys.n || b->linear_start->part.num_con != b->part.num_con)) {
    el_bind_free(b->linear_start); /* cannot happen: the same mesh, roles and constraints */
    b->linear_start = NULL;
  }
  if (b->linear_start != NULL) {
    b->linear_start->threads.loop_threads = b->threads.loop_threads;
  }
  return EL_OK;
}

/* The common start of el_bind and el_bind_import: *r_bind = NULL, then params, mesh and
 * handles checked; *r_num_handles as el_handles_validate. */
static ElStatus bind_start(const ElMeshInput *mesh,
                           const ElParams *params,
                           ElBind **r_bind,
                           int *r_num_handles,
                           ElError *err)
{
  if (r_bind == NULL) {
    return el_error_set(
        err, EL_ERR_INVALID_ARGUMENT, "no place for the handle was given (r_bind is NULL)");
  }
  *r_bind = NULL;
  ElStatus st = el_validate_params(params, err);
  if (st == EL_OK) {
    st = el_validate_mesh(mesh, 1, err);
  }
  if (st == EL_OK) {
    st = el_handles_validate(mesh, r_num_handles, err);
  }
  return st;
}

static ElBind *bind_new(const ElParams *params, int num_handles, ElError *err)
{
  ElBind *b = calloc(1, sizeof(ElBind));
  if (b == NULL) {
    el_error_set(
        err, EL_ERR_NO_MEMORY, "out of memory allocating the handle (%zu bytes)", sizeof(ElBind));
    return NULL;
  }
  b->params = *params;
  b->params.progress = NULL; /* used during el_bind only */
  b->params.progress_user = NULL;
  b->num_handles = num_handles;
  el_threads_init(&b->threads);
  b->threads.contention = &b->contention;
  return b;
}

/* Everything el_bind builds, into the new handle b (freed by the caller on failure). */
static ElStatus bind_build(
    ElBind *b, const ElMeshInput *mesh, const ElParams *params, int with_basis, ElError *err)
{
  const double t0 = el_now_seconds();
  ElProgress progress = {params->progress, params->progress_user, 0.0};
  ElError e;
  el_error_clear(&e);
  el_cholmod_start(&b->cc);
  b->cc_started = 1;
  b->num_verts = mesh->num_verts;
  b->num_tris = mesh->num_tris;

  ElTopology topo;
  memset(&topo, 0, sizeof(topo));
  int have_topo = 0, symmetric = 0;
  cholmod_sparse *A = NULL, *K = NULL;
  const int soft = params->constraint == EL_CONSTRAINT_SOFT;
  ElStatus st = EL_OK;
  ElBindStage stage = EL_STAGE_TOPOLOGY;
#define BIND_STEP(stage_, within_) \
  do { \
    stage = (stage_); \
    if (el_progress(&progress, stage, (within_))) { \
      st = el_progress_cancelled(&e, stage); \
      goto fail; \
    } \
  } while (0)

  BIND_STEP(EL_STAGE_TOPOLOGY, 0.0);
  st = el_topology_build(mesh, &topo, &e);
  if (st != EL_OK) {
    goto fail;
  }
  have_topo = 1;
  st = el_partition_build(&topo, mesh->roles, mesh->weights, soft, &b->part, &e);
  if (st != EL_OK) {
    goto fail;
  }
  BIND_STEP(EL_STAGE_TOPOLOGY, 1.0);
  BIND_STEP(EL_STAGE_OPERATORS, 0.0);
  st = el_detail_setup(
      &b->detail, &topo, mesh->rest_co, params, &b->part, &progress, &A, &K, &b->cc, &e);
  if (st != EL_OK) {
    goto fail;
  }
  b->use_detail = params->detail != EL_DETAIL_NONE;
  BIND_STEP(EL_STAGE_OPERATORS, 0.5);
  st = soft ? el_system_build_soft(
                  K, A, &b->part, mesh->weights, params->soft_strength, &b->sys, &b->cc, &e) :
              el_system_build_hard(K, &b->part, &b->sys, &b->cc, &e);
  if (st != EL_OK) {
    goto fail;
  }
  if (K != A) {
    cholmod_l_free_sparse(&K, &b->cc);
  }
  K = NULL;
  cholmod_l_free_sparse(&A, &b->cc);
  BIND_STEP(EL_STAGE_OPERATORS, 0.8);

  symmetric = b->sys.n > 0 ? el_sparse_is_symmetric(b->sys.M, &b->cc) : 1;
  const int want_basis = with_basis && !b->use_detail && params->solver == EL_SOLVER_DIRECT;
  st = el_basis_tables(&b->basis, mesh, params, b->num_handles, want_basis, &e);
  if (st != EL_OK) {
    goto fail;
  }
  BIND_STEP(EL_STAGE_OPERATORS, 1.0);
  const double t1 = el_now_seconds();
  ElThreadsSaved saved = el_threads_pin(&b->threads, EL_CHOLMOD_THREADS);
  st = bind_solver(b, symmetric, &progress, &e);
  el_threads_restore(&b->threads, saved);
  if (st != EL_OK) {
    goto fail;
  }
  /* ARAP's solves (and SR-ARAP's at smoothing 0, which is ARAP) precondition its quasi-Newton
   * iteration, whose gradient is exact: they read
   * the factor in single precision, half the bytes (el_supernodal_use_single; where that
   * fails they stay in double) */
  if (b->use_detail && b->use_direct && el_detail_uses_quasi_newton(&b->detail)) {
    el_supernodal_use_single(&b->direct.super);
  }
  b->info.factor_seconds = el_now_seconds() - t1;
  b->info.operator_seconds = t1 - t0;
  BIND_STEP(EL_STAGE_FACTORIZATION, 1.0);
  st = bind_alloc_workspaces(b, mesh->rest_co, &e);
  if (st != EL_OK) {
    goto fail;
  }
  /* libgomp creates its threads at a process's first parallel region: here, so that the
   * first deform's parallel loops and solve allocate nothing */
  el_parallel_start();
  if (topo.num_attached > 0) {
    b->attach = topo.attach; /* taken over from the topology */
    topo.attach = NULL;
    b->own_bytes += sizeof(int) * (size_t)b->num_verts;
  }
  if (want_basis && b->use_direct) {
    const double t2 = el_now_seconds();
    saved = el_threads_pin(&b->threads, EL_CHOLMOD_THREADS);
    st = el_basis_solve(&b->basis, b, &progress, &e);
    el_threads_restore(&b->threads, saved);
    if (st != EL_OK && st != EL_ERR_NONFINITE) {
      goto fail;
    }
    b->has_basis = st == EL_OK; /* a basis beyond float range: no fast path */
    b->info.basis_seconds = el_now_seconds() - t2;
    st = EL_OK;
    el_error_clear(&e);
  }
  if (!b->has_basis && b->basis.rows != NULL) {
    /* fell back to the iterative solver, or the basis does not fit in float: no fast
     * path, the rows are not kept */
    free(b->basis.rows);
    b->basis.bytes -= sizeof(float) * (size_t)b->num_verts * 4 * (size_t)b->num_handles;
    b->basis.rows = NULL;
  }
  if (b->use_detail && params->detail_start == EL_DETAIL_START_LINEAR) {
    const double t2 = el_now_seconds();
    st = bind_linear_start(b, mesh, params, &progress, &e);
    if (st != EL_OK) {
      goto fail;
    }
    b->info.basis_seconds = el_now_seconds() - t2;
  }
  BIND_STEP(EL_STAGE_BASIS, 1.0);
#undef BIND_STEP
  bind_fill_info(b, &topo, symmetric);
  el_topology_free(&topo);
  b->info.bind_seconds = el_now_seconds() - t0;
  return EL_OK;

fail:
  if (K != NULL && K != A) {
    cholmod_l_free_sparse(&K, &b->cc);
  }
  if (A != NULL) {
    cholmod_l_free_sparse(&A, &b->cc);
  }
  if (have_topo) {
    el_topology_free(&topo);
  }
  (void)stage;
  if (err) {
    *err = e;
  }
  return st;
}

ElStatus el_bind(const ElMeshInput *mesh, const ElParams *params, ElBind **r_bind, ElError *err)
{
  int num_handles = 1;
  ElStatus st = bind_start(mesh, params, r_bind, &num_handles, err);
  if (st != EL_OK) {
    return st;
  }
  ElBind *b = bind_new(params, num_handles, err);
  if (b == NULL) {
    return EL_ERR_NO_MEMORY;
  }
  st = bind_build(b, mesh, params, 1, err);
  if (st != EL_OK) {
    el_bind_free(b);
    return st;
  }
  *r_bind = b;
  el_error_clear(err);
  return EL_OK;
}

/* ---- el_bind_import and the deferred general path -------------------------------------- */

static void *copy_or_null(const void *src, size_t bytes, int *r_failed)
{
  if (src == NULL) {
    return NULL;
  }
  void *p = malloc(bytes > 0 ? bytes : 1);
  if (p == NULL) {
    *r_failed = 1;
    return NULL;
  }
  memcpy(p, src, bytes);
  return p;
}

static ElStatus mesh_copy(ElMeshInput *dst, const ElMeshInput *src, ElError *err)
{
  const size_t nv = (size_t)src->num_verts, nt = (size_t)src->num_tris;
  int failed = 0;
  *dst = *src;
  dst->rest_co = copy_or_null(src->rest_co, sizeof(double) * 3 * nv, &failed);
  dst->tris = copy_or_null(src->tris, sizeof(int) * 3 * nt, &failed);
  dst->roles = copy_or_null(src->roles, nv, &failed);
  dst->weights = copy_or_null(src->weights, sizeof(double) * nv, &failed);
  dst->handle_index = copy_or_null(src->handle_index, sizeof(int) * nv, &failed);
  if (failed) {
    mesh_copy_free(dst);
    return el_error_set(err,
                        EL_ERR_NO_MEMORY,
                        "out of memory copying the mesh for its later factorization (%zu "
                        "bytes)",
                        nv * (sizeof(double) * 4 + 1 + sizeof(int)) + nt * 3 * sizeof(int));
  }
  return EL_OK;
}

ElStatus el_bind_import(const ElMeshInput *mesh,
                        const ElParams *params,
                        const float *basis,
                        size_t count,
                        ElBind **r_bind,
                        ElError *err)
{
  const double t0 = el_now_seconds();
  int num_handles = 1;
  ElStatus st = bind_start(mesh, params, r_bind, &num_handles, err);
  if (st != EL_OK) {
    return st;
  }
  if (params->detail != EL_DETAIL_NONE || params->solver != EL_SOLVER_DIRECT) {
    return el_error_set(err,
                        EL_ERR_INVALID_ARGUMENT,
                        "a saved basis serves only detail mode none with the direct solver; "
                        "bind instead");
  }
  ElBind *b = bind_new(params, num_handles, err);
  if (b == NULL) {
    return EL_ERR_NO_MEMORY;
  }
  b->deferred = 1;
  b->num_verts = mesh->num_verts;
  b->num_tris = mesh->num_tris;
  st = el_basis_tables(&b->basis, mesh, params, num_handles, 1, err);
  if (st == EL_OK) {
    st = el_basis_load(&b->basis, basis, count, err);
  }
  if (st == EL_OK) {
    st = mesh_copy(&b->deferred_mesh, mesh, err);
  }
  if (st != EL_OK) {
    el_bind_free(b);
    return st;
  }
  b->has_basis = 1;
  ElBindInfo *in = &b->info;
  in->num_verts = mesh->num_verts;
  in->num_tris = mesh->num_tris;
  in->num_handles = num_handles;
  in->has_basis = 1;
  in->basis_bytes = b->basis.bytes;
  in->factor_deferred = 1;
  in->memory_bytes = sizeof(ElBind) + b->basis.bytes +
                     (size_t)mesh->num_verts * (sizeof(double) * 4 + 1 + sizeof(int)) +
                     (size_t)mesh->num_tris * 3 * sizeof(int);
  in->bind_seconds = el_now_seconds() - t0;
  *r_bind = b;
  el_error_clear(err);
  return EL_OK;
}

ElStatus el_bind_realize(ElBind *b, int *r_built, ElError *err)
{
  *r_built = 0;
  if (!b->deferred || b->general != NULL) {
    return EL_OK;
  }
  ElBind *g = bind_new(&b->params, b->num_handles, err);
  if (g == NULL) {
    return EL_ERR_NO_MEMORY;
  }
  const ElStatus st = bind_build(g, &b->deferred_mesh, &b->params, 0, err);
  if (st != EL_OK) {
    el_bind_free(g);
    return st;
  }
  g->threads.loop_threads = b->threads.loop_threads;
  g->threads.parallel_min = b->threads.parallel_min;
  g->threads.combine_min = b->threads.combine_min;
  b->general = g;
  *r_built = 1;
  mesh_copy_free(&b->deferred_mesh);
  return EL_OK;
}

ElStatus el_bind_info(const ElBind *bind, ElBindInfo *r_info)
{
  if (bind == NULL || r_info == NULL) {
    return EL_ERR_INVALID_ARGUMENT;
  }
  if (bind->deferred && bind->general != NULL) {
    *r_info = bind->general->info;
    r_info->has_basis = 1;
    r_info->basis_bytes = bind->basis.bytes;
    r_info->memory_bytes += bind->basis.bytes + sizeof(ElBind);
    r_info->bind_seconds += bind->info.bind_seconds;
    return EL_OK;
  }
  *r_info = bind->info;
  return EL_OK;
}
