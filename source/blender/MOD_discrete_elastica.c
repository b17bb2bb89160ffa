/* SPDX-License-Identifier: GPL-2.0-or-later */

/** \file
 * \ingroup modifiers
 *
 * Discrete Elastica: surface-based variational deformation (membrane, thin plate, combined and
 * total curvature energies, detail-preserving modes) driven by a Fixed vertex group and a list
 * of handles, each a vertex group moved by an optional object.
 *
 * Bind stores the rest shape in the modifier (saved in the file) and, for the linear energies
 * with the direct solver, the engine's fast-path basis (4 float columns per handle, saved in the
 * file as Mesh Deform saves its weights). The engine (`intern/elastica`) builds the Laplacian
 * and the energy and factorizes the system once; the engine handle lives in
 * #ModifierData.runtime (kept across copy-on-write updates by the depsgraph). After loading a
 * file it is rebuilt from the stored rest shape: with a saved basis without factorizing (the
 * factor is built when an evaluation first needs the general path), otherwise by binding again.
 * A change of a setting, of the vertex groups or of the triangulation rebuilds it. Every
 * evaluation only re-solves for the current handle positions: the input positions of the
 * handle vertices (so modifiers before this one drive them) moved by their handle object's
 * transform relative to its transform at bind; fixed vertices keep their input positions.
 * When nothing before this modifier moved a constrained vertex, the engine combines the basis
 * instead of solving (the fast path).
 *
 * Every failure shows its message in the panel and leaves the input positions unchanged.
 */

/* The fields of files from before the handle list are checked when such a file is read. */
#define DNA_DEPRECATED_ALLOW

#include <limits.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "BLI_utildefines.h"

#include "BLI_alloca.h"
#include "BLI_math.h"
#include "BLI_string.h"
#include "BLI_task.h"

#include "MEM_guardedalloc.h"

#include "PIL_time.h"

#include "BLT_translation.h"

#include "DNA_defaults.h"
#include "DNA_mesh_types.h"
#include "DNA_meshdata_types.h"
#include "DNA_object_types.h"
#include "DNA_screen_types.h"

#include "BKE_context.h"
#include "BKE_deform.h"
#include "BKE_editmesh.h"
#include "BKE_lib_id.h"
#include "BKE_lib_query.h"
#include "BKE_mesh.h"
#include "BKE_mesh_runtime.h"
#include "BKE_mesh_wrapper.h"
#include "BKE_modifier.h"
#include "BKE_object.h"
#include "BKE_screen.h"

#include "UI_interface.h"
#include "UI_resources.h"

#include "BLO_read_write.h"

#include "RNA_access.h"
#include "RNA_prototypes.h"

#include "DEG_depsgraph.h"
#include "DEG_depsgraph_build.h"
#include "DEG_depsgraph_query.h"

#include "MOD_discrete_elastica.h"
#include "MOD_discrete_elastica_bind_data.h"
#include "MOD_ui_common.h"
#include "MOD_util.h"

#ifdef WITH_MOD_DISCRETE_ELASTICA
#  include "elastica.h"

/* The DNA enums hold the engine's values: a setting is passed to the engine as it is. */
BLI_STATIC_ASSERT((int)MOD_DELASTICA_LAPLACIAN_CONSTANT == (int)EL_LAPLACIAN_CONSTANT &&
                      (int)MOD_DELASTICA_LAPLACIAN_UMBRELLA == (int)EL_LAPLACIAN_UMBRELLA &&
                      (int)MOD_DELASTICA_LAPLACIAN_FUJIWARA == (int)EL_LAPLACIAN_FUJIWARA &&
                      (int)MOD_DELASTICA_LAPLACIAN_COTAN_VORONOI ==
                          (int)EL_LAPLACIAN_COTAN_VORONOI &&
                      (int)MOD_DELASTICA_LAPLACIAN_MEAN_VALUE == (int)EL_LAPLACIAN_MEAN_VALUE &&
                      (int)MOD_DELASTICA_LAPLACIAN_COTAN == (int)EL_LAPLACIAN_COTAN,
                  "DNA Laplacian values differ from ElLaplacian")
BLI_STATIC_ASSERT((int)MOD_DELASTICA_ENERGY_MEMBRANE == (int)EL_ENERGY_MEMBRANE &&
                      (int)MOD_DELASTICA_ENERGY_BENDING == (int)EL_ENERGY_BENDING &&
                      (int)MOD_DELASTICA_ENERGY_COMBINED == (int)EL_ENERGY_COMBINED &&
                      (int)MOD_DELASTICA_ENERGY_TOTAL_CURVATURE == (int)EL_ENERGY_TOTAL_CURVATURE,
                  "DNA energy values differ from ElEnergy")
BLI_STATIC_ASSERT((int)MOD_DELASTICA_CONSTRAINT_HARD == (int)EL_CONSTRAINT_HARD &&
                      (int)MOD_DELASTICA_CONSTRAINT_SOFT == (int)EL_CONSTRAINT_SOFT,
                  "DNA constraint values differ from ElConstraintMode")
BLI_STATIC_ASSERT((int)MOD_DELASTICA_SOLVER_DIRECT == (int)EL_SOLVER_DIRECT &&
                      (int)MOD_DELASTICA_SOLVER_ITERATIVE == (int)EL_SOLVER_ITERATIVE,
                  "DNA solver values differ from ElSolver")
BLI_STATIC_ASSERT((int)MOD_DELASTICA_DETAIL_NONE == (int)EL_DETAIL_NONE &&
                      (int)MOD_DELASTICA_DETAIL_DEND == (int)EL_DETAIL_DEND &&
                      (int)MOD_DELASTICA_DETAIL_ARAP == (int)EL_DETAIL_ARAP &&
                      (int)MOD_DELASTICA_DETAIL_SR_ARAP == (int)EL_DETAIL_SR_ARAP,
                  "DNA detail values differ from ElDetail")
#endif

/* -------------------------------------------------------------------- */
/** \name Handle transform
 * \{ */

void MOD_discrete_elastica_handle_matrix_get(const Object *owner,
                                             const Object *handle_object,
                                             float r_mat[4][4])
{
  float owner_inv[4][4];
  invert_m4_m4(owner_inv, (float(*)[4])owner->object_to_world);
  mul_m4_m4m4(r_mat, owner_inv, (float(*)[4])handle_object->object_to_world);
}

void MOD_discrete_elastica_handle_rest_set(DiscreteElasticaHandle *handle, const Object *owner)
{
  if (handle->object != NULL && handle->object != owner) {
    MOD_discrete_elastica_handle_matrix_get(owner, handle->object, handle->bind_mat);
    handle->flag |= MOD_DELASTICA_HANDLE_MAT_VALID;
  }
  else {
    unit_m4(handle->bind_mat);
    handle->flag &= ~MOD_DELASTICA_HANDLE_MAT_VALID;
  }
}

void MOD_discrete_elastica_handles_rest_set(DiscreteElasticaModifierData *demd,
                                            const Object *owner)
{
  for (int i = 0; i < demd->handles_num; i++) {
    MOD_discrete_elastica_handle_rest_set(&demd->handles[i], owner);
  }
}

DiscreteElasticaHandle *MOD_discrete_elastica_handle_add(DiscreteElasticaModifierData *demd)
{
  DiscreteElasticaHandle *handles = MEM_calloc_arrayN(
      (size_t)demd->handles_num + 1, sizeof(*handles), "DiscreteElasticaHandle");
  if (demd->handles != NULL) {
    memcpy(handles, demd->handles, sizeof(*handles) * (size_t)demd->handles_num);
    MEM_freeN(demd->handles);
  }
  DiscreteElasticaHandle *handle = &handles[demd->handles_num];
  unit_m4(handle->bind_mat);
  demd->handles = handles;
  demd->active_handle_index = demd->handles_num;
  demd->handles_num++;
  return handle;
}

bool MOD_discrete_elastica_handle_remove(DiscreteElasticaModifierData *demd, const int index)
{
  if (index < 0 || index >= demd->handles_num) {
    return false;
  }
  memmove(&demd->handles[index],
          &demd->handles[index + 1],
          sizeof(*demd->handles) * (size_t)(demd->handles_num - index - 1));
  demd->handles_num--;
  if (demd->handles_num == 0) {
    MEM_SAFE_FREE(demd->handles);
  }
  demd->active_handle_index = max_ii(0, min_ii(demd->active_handle_index, demd->handles_num - 1));
  return true;
}

bool MOD_discrete_elastica_handle_move(DiscreteElasticaModifierData *demd,
                                       const int index,
                                       const int offset)
{
  const int to = index + offset;
  if (index < 0 || index >= demd->handles_num || to < 0 || to >= demd->handles_num) {
    return false;
  }
  SWAP(DiscreteElasticaHandle, demd->handles[index], demd->handles[to]);
  demd->active_handle_index = to;
  return true;
}

static void bind_job_slot_clear(ModifierData *md);

void MOD_discrete_elastica_bind_free(DiscreteElasticaModifierData *demd)
{
  /* A finished or failed bind job's result goes with the bind. */
  bind_job_slot_clear(&demd->modifier);
  MEM_SAFE_FREE(demd->bind_coords);
  MEM_SAFE_FREE(demd->bind_basis);
  demd->bind_verts_num = 0;
  demd->bind_tris_num = 0;
  demd->bind_basis_num = 0;
  demd->flag &= ~MOD_DELASTICA_BIND;
  demd->eval_path = MOD_DELASTICA_EVAL_NONE;
  demd->eval_factorized = 0;
}

/** \} */

#ifdef WITH_MOD_DISCRETE_ELASTICA

/* -------------------------------------------------------------------- */
/** \name Runtime: the bound engine handle and per-frame buffers
 * \{ */

/**
 * What #ModifierData.runtime holds: in the evaluated modifier its engine handle; in the
 * original modifier nothing, or the slot of a bind running as a job (#BindJobSlot).
 */
enum { RUNTIME_EVAL = 1, RUNTIME_BIND_JOB_SLOT = 2 };

typedef struct DiscreteElasticaRuntime {
  /** #RUNTIME_EVAL. */
  int kind;
  /** Engine handle (topology, operators, factorization). NULL when the last bind failed. */
  ElBind *bind;
  /** What the handle was built from: a change of any of these rebuilds it. */
  ElParams params;
  int verts_num;
  int handles_num;
  uint64_t signature;
  /** Status of the last engine bind for this key (shown again without re-binding). */
  ElError bind_error;
  /** What the last full check of the key saw (see #key_is_current): the session UUID of the
   * object's own mesh it read the groups and triangles from (0: none, or the input was a mesh
   * made by a modifier before this one) and its counts. */
  unsigned int key_mesh_uuid;
  int key_mesh_totedge;
  int key_mesh_totloop;
  int key_mesh_totpoly;
  /** Wall time of the last successful evaluation (#MOD_discrete_elastica_last_evaluation_seconds).
   */
  double eval_seconds;
  /** Per-frame buffers, allocated once for `verts_num` and `handles_num`. */
  unsigned char *roles;
  double *weights;
  /** The handle of each handle vertex (0 for the other vertices). */
  int *handle_index;
  /** 12 doubles per handle (at least one): the handles' affine maps. */
  double *affine;
} DiscreteElasticaRuntime;

/** The original modifier's slot of a bind running as a job (see "Bind as a job" below). */
typedef struct BindJobSlot {
  /** #RUNTIME_BIND_JOB_SLOT. */
  int kind;
  /** #eBindJobState. */
  int state;
  /** #BIND_JOB_COLLECT: where the operator's evaluation stores the bind's input. */
  struct DiscreteElasticaBindJob *collect;
  /** #BIND_JOB_DONE: the engine handle for the next evaluation (NULL: failed, see `error`)
   * and what it was built from. */
  ElBind *bind;
  ElParams params;
  uint64_t signature;
  int verts_num;
  ElError error;
} BindJobSlot;

typedef enum eBindJobState {
  BIND_JOB_COLLECT = 1,
  BIND_JOB_RUNNING = 2,
  BIND_JOB_DONE = 3,
} eBindJobState;

static void bind_job_slot_free(BindJobSlot *slot)
{
  if (slot->bind) {
    el_bind_free(slot->bind);
  }
  MEM_freeN(slot);
}

/** The bind job slot of the original modifier of `md`, or NULL. */
static BindJobSlot *bind_job_slot_get(const ModifierData *md_orig)
{
  BindJobSlot *slot = md_orig ? (BindJobSlot *)md_orig->runtime : NULL;
  return (slot != NULL && slot->kind == RUNTIME_BIND_JOB_SLOT) ? slot : NULL;
}

static void runtime_free(DiscreteElasticaRuntime *rt)
{
  if (rt == NULL) {
    return;
  }
  if (rt->kind == RUNTIME_BIND_JOB_SLOT) {
    bind_job_slot_free((BindJobSlot *)rt);
    return;
  }
  if (rt->bind) {
    el_bind_free(rt->bind);
  }
  MEM_SAFE_FREE(rt->roles);
  MEM_SAFE_FREE(rt->weights);
  MEM_SAFE_FREE(rt->handle_index);
  MEM_SAFE_FREE(rt->affine);
  MEM_freeN(rt);
}

static void freeRuntimeData(void *runtime_data_v)
{
  runtime_free((DiscreteElasticaRuntime *)runtime_data_v);
}

static DiscreteElasticaRuntime *runtime_ensure(DiscreteElasticaModifierData *demd, int verts_num)
{
  DiscreteElasticaRuntime *rt = (DiscreteElasticaRuntime *)demd->modifier.runtime;
  if (rt != NULL &&
      (rt->kind != RUNTIME_EVAL || rt->verts_num != verts_num || rt->roles == NULL)) {
    runtime_free(rt);
    rt = NULL;
  }
  if (rt == NULL) {
    rt = MEM_callocN(sizeof(*rt), __func__);
    rt->kind = RUNTIME_EVAL;
    rt->verts_num = verts_num;
    rt->roles = MEM_calloc_arrayN((size_t)verts_num, sizeof(*rt->roles), __func__);
    rt->weights = MEM_calloc_arrayN((size_t)verts_num, sizeof(*rt->weights), __func__);
    rt->handle_index = MEM_calloc_arrayN((size_t)verts_num, sizeof(*rt->handle_index), __func__);
    rt->handles_num = -1;
    demd->modifier.runtime = rt;
  }
  if (rt->handles_num != demd->handles_num) {
    /* A new handle list: the key (roles, handle indices) changes too, so the handle is
     * rebuilt; only the per-handle buffer has to follow. */
    MEM_SAFE_FREE(rt->affine);
    rt->affine = MEM_calloc_arrayN(
        (size_t)max_ii(demd->handles_num, 1) * 12, sizeof(*rt->affine), __func__);
    rt->handles_num = demd->handles_num;
  }
  return rt;
}

/* A Bind that failed before the engine was called: drop any handle, keep the reason (shown
 * again on later evaluations, like the engine's own bind errors) and show it. */
static void runtime_bind_failed(DiscreteElasticaRuntime *rt,
                                Object *ob,
                                ModifierData *md,
                                const ElError *reason)
{
  if (rt->bind) {
    el_bind_free(rt->bind);
    rt->bind = NULL;
  }
  rt->bind_error = *reason;
  rt->signature = 0;
  rt->key_mesh_uuid = 0;
  BKE_modifier_set_error(ob, md, "Bind failed: %s", reason->message);
}

/** \} */

/* -------------------------------------------------------------------- */
/** \name Helpers
 * \{ */

static void params_from_modifier(const DiscreteElasticaModifierData *demd, ElParams *r_params)
{
  el_params_default(r_params);
  r_params->laplacian = (ElLaplacian)demd->laplacian;
  r_params->energy = (ElEnergy)demd->energy;
  r_params->stretch = demd->stretch;
  r_params->bend = demd->bend;
  r_params->constraint = (ElConstraintMode)demd->constraint;
  r_params->soft_strength = demd->soft_strength;
  r_params->solver = (ElSolver)demd->solver;
  r_params->tolerance = demd->tolerance;
  r_params->max_iterations = demd->max_iterations;
  r_params->detail = (ElDetail)demd->detail;
  r_params->detail_iterations = demd->detail_iterations;
  r_params->detail_strength = demd->detail_strength;
  r_params->detail_tolerance = demd->detail_tolerance;
  r_params->rotation_smoothing = demd->rotation_smoothing;
  /* Only the detail modes restore the volume (the panel greys the option out otherwise). */
  r_params->preserve_volume = demd->detail != MOD_DELASTICA_DETAIL_NONE &&
                              (demd->flag & MOD_DELASTICA_PRESERVE_VOLUME) != 0;
}

static bool params_equal(const ElParams *a, const ElParams *b)
{
  return a->laplacian == b->laplacian && a->energy == b->energy && a->stretch == b->stretch &&
         a->bend == b->bend && a->constraint == b->constraint &&
         a->soft_strength == b->soft_strength && a->solver == b->solver &&
         a->tolerance == b->tolerance && a->max_iterations == b->max_iterations &&
         a->allow_fallback == b->allow_fallback && a->detail == b->detail &&
         a->detail_iterations == b->detail_iterations &&
         a->detail_strength == b->detail_strength && a->detail_tolerance == b->detail_tolerance &&
         a->rotation_smoothing == b->rotation_smoothing &&
         a->preserve_volume == b->preserve_volume;
}

static uint64_t hash_words(uint64_t h, const void *data, size_t len)
{
  /* FNV-1a over 32-bit words (len is a multiple of 4 for every caller). */
  const uint32_t *p = (const uint32_t *)data;
  for (size_t i = 0; i < len / 4; i++) {
    h ^= p[i];
    h *= 1099511628211ULL;
  }
  const unsigned char *tail = (const unsigned char *)data + (len / 4) * 4;
  for (size_t i = 0; i < len % 4; i++) {
    h ^= tail[i];
    h *= 1099511628211ULL;
  }
  return h;
}

/**
 * The glue's loops over all vertices (or triangles) run on Blender's task scheduler, as other
 * modifiers' do, over chunks of #DELASTICA_GRAIN items: enough work per task that the
 * scheduler's cost is small next to it, few enough items that a 50k-vertex mesh spreads over
 * the cores. The chunks are the same for any thread count, so results (and hashes) are too.
 */
#  define DELASTICA_GRAIN 4096

static int chunks_num(const int items_num, const int grain)
{
  return (int)(((int64_t)items_num + grain - 1) / grain);
}

static void chunk_range(
    const int chunk, const int items_num, const int grain, int *r_start, int *r_end)
{
  const int64_t start = (int64_t)chunk * grain;
  *r_start = (int)(start < items_num ? start : items_num);
  *r_end = (int)(start + grain < items_num ? start + grain : items_num);
}

/** Runs `func` on chunks 0 to `chunks - 1`, on all cores when there is more than one. */
static void parallel_chunks(const int chunks,
                            void *userdata,
                            TaskParallelRangeFunc func,
                            TaskParallelSettings *settings)
{
  settings->use_threading = chunks > 1;
  settings->min_iter_per_thread = 1;
  BLI_task_parallel_range(0, chunks, userdata, func, settings);
}

static void parallel_chunks_simple(const int chunks, void *userdata, TaskParallelRangeFunc func)
{
  TaskParallelSettings settings;
  BLI_parallel_range_settings_defaults(&settings);
  parallel_chunks(chunks, userdata, func, &settings);
}

static void set_message(ElError *r_err, const char *format, ...)
{
  va_list args;
  va_start(args, format);
  vsnprintf(r_err->message, sizeof(r_err->message), format, args);
  va_end(args);
  r_err->status = EL_ERR_INVALID_ARGUMENT;
}

/** The weight of vertex `i` in a vertex group (`index` -1: the group is unset, weight 0). */
static float group_weight(const MDeformVert *dvert, const int index, const bool invert, int i)
{
  if (index == -1) {
    return 0.0f;
  }
  float w = dvert ? BKE_defvert_find_weight(&dvert[i], index) : 0.0f;
  return invert ? 1.0f - w : w;
}

/** What the role loop reads: the groups, looked up once. */
typedef struct RolesTaskData {
  const DiscreteElasticaModifierData *demd;
  DiscreteElasticaRuntime *rt;
  const MDeformVert *dvert_fixed;
  int index_fixed;
  bool invert_fixed;
  const MDeformVert *dvert_handle;
  const int *index_handle;
  int verts_num;
} RolesTaskData;

/** What a chunk of the role loop counts: the fixed vertices, and which of the first 64 handles
 * hold a vertex (the others are counted after the loop). */
typedef struct RolesCount {
  int fixed_num;
  uint64_t handles_seen;
} RolesCount;

static void roles_task(void *__restrict userdata,
                       const int chunk,
                       const TaskParallelTLS *__restrict tls)
{
  const RolesTaskData *data = (const RolesTaskData *)userdata;
  RolesCount *count = (RolesCount *)tls->userdata_chunk;
  const DiscreteElasticaModifierData *demd = data->demd;
  DiscreteElasticaRuntime *rt = data->rt;
  int start, end;
  chunk_range(chunk, data->verts_num, DELASTICA_GRAIN, &start, &end);
  for (int i = start; i < end; i++) {
    rt->roles[i] = EL_ROLE_FREE;
    rt->weights[i] = 0.0;
    rt->handle_index[i] = 0;
    for (int h = 0; h < demd->handles_num; h++) {
      const float w = group_weight(data->dvert_handle,
                                   data->index_handle[h],
                                   (demd->handles[h].flag & MOD_DELASTICA_HANDLE_INVERT) != 0,
                                   i);
      if (w > 0.0f) {
        rt->roles[i] = EL_ROLE_HANDLE;
        rt->weights[i] = min_ff(w, 1.0f);
        rt->handle_index[i] = h;
        if (h < 64) {
          count->handles_seen |= (uint64_t)1 << h;
        }
        break;
      }
    }
    if (rt->roles[i] == EL_ROLE_FREE) {
      const float w = group_weight(data->dvert_fixed, data->index_fixed, data->invert_fixed, i);
      if (w > 0.0f) {
        rt->roles[i] = EL_ROLE_FIXED;
        rt->weights[i] = min_ff(w, 1.0f);
        count->fixed_num++;
      }
    }
  }
}

static void roles_reduce(const void *__restrict UNUSED(userdata),
                         void *__restrict chunk_join,
                         void *__restrict chunk)
{
  RolesCount *join = (RolesCount *)chunk_join;
  const RolesCount *count = (const RolesCount *)chunk;
  join->fixed_num += count->fixed_num;
  join->handles_seen |= count->handles_seen;
}

/**
 * Reads the vertex groups into `rt->roles`, `rt->weights` and `rt->handle_index` (on all
 * cores). A vertex in a handle group is a handle vertex (the handle is what the user moves), of
 * the first handle in the list whose group holds it.
 * \return false (with `r_err` set) when a group is unset, missing or empty or no vertex is
 * constrained.
 */
static bool read_roles(DiscreteElasticaModifierData *demd,
                       Object *ob,
                       Mesh *mesh,
                       DiscreteElasticaRuntime *rt,
                       const int verts_num,
                       ElError *r_err)
{
  const bool has_fixed = demd->fixed_grp_name[0] != '\0';

  if (!has_fixed && demd->handles_num == 0) {
    set_message(r_err, "Set a Fixed vertex group or add a handle");
    return false;
  }

  RolesTaskData data = {.demd = demd, .rt = rt, .index_fixed = -1, .verts_num = verts_num};
  if (has_fixed) {
    MOD_get_vgroup(ob, mesh, demd->fixed_grp_name, &data.dvert_fixed, &data.index_fixed);
    if (data.index_fixed == -1) {
      set_message(r_err, "Fixed vertex group '%s' not found", demd->fixed_grp_name);
      return false;
    }
  }
  /* One group lookup per handle; the per-vertex loop below then only reads weights. */
  int *index_handle = BLI_array_alloca(index_handle, (size_t)max_ii(demd->handles_num, 1));
  for (int h = 0; h < demd->handles_num; h++) {
    const DiscreteElasticaHandle *handle = &demd->handles[h];
    if (handle->vgroup_name[0] == '\0') {
      set_message(r_err, "Handle %d has no vertex group: set one or remove the handle", h + 1);
      return false;
    }
    MOD_get_vgroup(ob, mesh, handle->vgroup_name, &data.dvert_handle, &index_handle[h]);
    if (index_handle[h] == -1) {
      set_message(r_err, "Handle vertex group '%s' not found", handle->vgroup_name);
      return false;
    }
  }
  data.index_handle = index_handle;
  data.invert_fixed = (demd->flag & MOD_DELASTICA_INVERT_FIXED) != 0;

  RolesCount count = {0, 0};
  TaskParallelSettings settings;
  BLI_parallel_range_settings_defaults(&settings);
  settings.userdata_chunk = &count;
  settings.userdata_chunk_size = sizeof(count);
  settings.func_reduce = roles_reduce;
  parallel_chunks(chunks_num(verts_num, DELASTICA_GRAIN), &data, roles_task, &settings);

  if (has_fixed && count.fixed_num == 0) {
    set_message(r_err, "Fixed vertex group '%s' is empty", demd->fixed_grp_name);
    return false;
  }
  for (int h = 0; h < demd->handles_num; h++) {
    bool seen = h < 64 && (count.handles_seen & ((uint64_t)1 << h)) != 0;
    for (int i = 0; h >= 64 && !seen && i < verts_num; i++) {
      seen = rt->roles[i] == EL_ROLE_HANDLE && rt->handle_index[i] == h;
    }
    if (!seen) {
      set_message(r_err,
                  demd->handles_num == 1 ? "Handle vertex group '%s' is empty" :
                                           "Handle vertex group '%s' is empty (or all its "
                                           "vertices are in handles above it)",
                  demd->handles[h].vgroup_name);
      return false;
    }
  }
  return true;
}

/** Most chunks a signature hashes separately (their hashes are then hashed in order). */
#  define SIGNATURE_CHUNKS_MAX 256

typedef struct SignatureTaskData {
  const DiscreteElasticaRuntime *rt;
  const float (*rest_cos)[3];
  const MLoopTri *looptris;
  const MLoop *loops;
  bool soft;
  int verts_num, verts_grain;
  int tris_num, tris_grain;
  uint64_t verts_hash[SIGNATURE_CHUNKS_MAX];
  uint64_t tris_hash[SIGNATURE_CHUNKS_MAX];
} SignatureTaskData;

static void signature_verts_task(void *__restrict userdata,
                                 const int chunk,
                                 const TaskParallelTLS *__restrict UNUSED(tls))
{
  SignatureTaskData *data = (SignatureTaskData *)userdata;
  const DiscreteElasticaRuntime *rt = data->rt;
  int start, end;
  chunk_range(chunk, data->verts_num, data->verts_grain, &start, &end);
  const size_t n = (size_t)(end - start);
  uint64_t h = 14695981039346656037ULL;
  h = hash_words(h, data->rest_cos[start], sizeof(float[3]) * n);
  h = hash_words(h, rt->roles + start, n);
  h = hash_words(h, rt->handle_index + start, sizeof(int) * n);
  if (data->soft) {
    /* Only the soft penalty depends on the weights; hard constraints use them in the targets. */
    h = hash_words(h, rt->weights + start, sizeof(double) * n);
  }
  data->verts_hash[chunk] = h;
}

static void signature_tris_task(void *__restrict userdata,
                                const int chunk,
                                const TaskParallelTLS *__restrict UNUSED(tls))
{
  SignatureTaskData *data = (SignatureTaskData *)userdata;
  int start, end;
  chunk_range(chunk, data->tris_num, data->tris_grain, &start, &end);
  uint64_t h = 14695981039346656037ULL;
  for (int i = start; i < end; i++) {
    const MLoopTri *lt = &data->looptris[i];
    const unsigned int tri[3] = {
        data->loops[lt->tri[0]].v, data->loops[lt->tri[1]].v, data->loops[lt->tri[2]].v};
    h = hash_words(h, tri, sizeof(tri));
  }
  data->tris_hash[chunk] = h;
}

/**
 * Signature of what the factorization depends on besides the parameters: rest shape, roles,
 * soft weights and triangulation. O(n), on all cores (chunks hashed separately, the same
 * chunks for any thread count); it runs when the engine handle is built and when
 * #key_is_current cannot show cheaply that nothing it covers has changed.
 */
static uint64_t compute_signature(const DiscreteElasticaRuntime *rt,
                                  const ElParams *params,
                                  const float (*rest_cos)[3],
                                  const MLoopTri *looptris,
                                  const MLoop *loops,
                                  const int tris_num,
                                  const int verts_num)
{
  /* On the stack (4 KB): no allocation on the evaluations that run this every time. */
  SignatureTaskData data_stack;
  SignatureTaskData *data = &data_stack;
  data->rt = rt;
  data->rest_cos = rest_cos;
  data->looptris = looptris;
  data->loops = loops;
  data->soft = params->constraint == EL_CONSTRAINT_SOFT;
  data->verts_num = verts_num;
  data->verts_grain = max_ii(DELASTICA_GRAIN, chunks_num(verts_num, SIGNATURE_CHUNKS_MAX));
  data->tris_num = tris_num;
  data->tris_grain = max_ii(DELASTICA_GRAIN, chunks_num(tris_num, SIGNATURE_CHUNKS_MAX));
  const int verts_chunks = chunks_num(verts_num, data->verts_grain);
  const int tris_chunks = chunks_num(tris_num, data->tris_grain);
  parallel_chunks_simple(verts_chunks, data, signature_verts_task);
  parallel_chunks_simple(tris_chunks, data, signature_tris_task);

  uint64_t h = 14695981039346656037ULL;
  h = hash_words(h, &rt->handles_num, sizeof(rt->handles_num));
  h = hash_words(h, data->verts_hash, sizeof(uint64_t) * (size_t)verts_chunks);
  h = hash_words(h, data->tris_hash, sizeof(uint64_t) * (size_t)tris_chunks);
  return h;
}

/** The engine's mesh arrays: the rest shape in double, the triangles' vertex indices. */
typedef struct EngineArraysTaskData {
  const float (*rest_cos)[3];
  const MLoopTri *looptris;
  const MLoop *loops;
  int verts_num, tris_num;
  double *co;
  int *tris;
} EngineArraysTaskData;

static void engine_co_task(void *__restrict userdata,
                           const int chunk,
                           const TaskParallelTLS *__restrict UNUSED(tls))
{
  const EngineArraysTaskData *data = (const EngineArraysTaskData *)userdata;
  int start, end;
  chunk_range(chunk, data->verts_num, DELASTICA_GRAIN, &start, &end);
  for (int i = start; i < end; i++) {
    for (int k = 0; k < 3; k++) {
      data->co[3 * i + k] = data->rest_cos[i][k];
    }
  }
}

static void engine_tris_task(void *__restrict userdata,
                             const int chunk,
                             const TaskParallelTLS *__restrict UNUSED(tls))
{
  const EngineArraysTaskData *data = (const EngineArraysTaskData *)userdata;
  int start, end;
  chunk_range(chunk, data->tris_num, DELASTICA_GRAIN, &start, &end);
  for (int i = start; i < end; i++) {
    for (int k = 0; k < 3; k++) {
      data->tris[3 * i + k] = (int)data->loops[data->looptris[i].tri[k]].v;
    }
  }
}

/** Fills `r_co` (3 doubles per vertex) and `r_tris` (3 ints per triangle), on all cores. */
static void engine_arrays_fill(const float (*rest_cos)[3],
                               const MLoopTri *looptris,
                               const MLoop *loops,
                               const int tris_num,
                               const int verts_num,
                               double *r_co,
                               int *r_tris)
{
  EngineArraysTaskData data = {rest_cos, looptris, loops, verts_num, tris_num, r_co, r_tris};
  parallel_chunks_simple(chunks_num(verts_num, DELASTICA_GRAIN), &data, engine_co_task);
  parallel_chunks_simple(chunks_num(tris_num, DELASTICA_GRAIN), &data, engine_tris_task);
}

/**
 * Builds the engine handle for the rest shape `rest_cos` and the current roles. With a saved
 * basis (`basis`, `basis_num` floats) that belongs to this mesh and these settings, imports it
 * instead: the fast path works at once and the factorization waits until the general path is
 * first needed. A basis the engine refuses (another mesh, other groups or settings) is ignored.
 * \return true when the basis was imported.
 * Allocates temporary arrays (this is the bind path, not the per-frame path).
 */
static bool runtime_bind(DiscreteElasticaRuntime *rt,
                         const ElParams *params,
                         const float (*rest_cos)[3],
                         const MLoopTri *looptris,
                         const MLoop *loops,
                         const int tris_num,
                         const int verts_num,
                         const float *basis,
                         const int basis_num)
{
  if (rt->bind) {
    el_bind_free(rt->bind);
    rt->bind = NULL;
  }
  double *co = MEM_malloc_arrayN((size_t)verts_num * 3, sizeof(double), __func__);
  int *tris = MEM_malloc_arrayN((size_t)max_ii(tris_num, 1) * 3, sizeof(int), __func__);
  engine_arrays_fill(rest_cos, looptris, loops, tris_num, verts_num, co, tris);

  ElMeshInput input = {
      .num_verts = verts_num,
      .rest_co = co,
      .num_tris = tris_num,
      .tris = tris,
      .roles = rt->roles,
      .weights = rt->weights,
      .handle_index = rt->handles_num > 0 ? rt->handle_index : NULL,
      .num_handles = rt->handles_num,
  };
  memset(&rt->bind_error, 0, sizeof(rt->bind_error));
  bool imported = false;
  if (basis != NULL && basis_num > 0 && params->detail == EL_DETAIL_NONE &&
      params->solver == EL_SOLVER_DIRECT) {
    ElError import_err;
    imported = el_bind_import(&input, params, basis, (size_t)basis_num, &rt->bind, &import_err) ==
               EL_OK;
  }
  if (!imported) {
    el_bind(&input, params, &rt->bind, &rt->bind_error);
  }
  rt->params = *params;

  MEM_freeN(co);
  MEM_freeN(tris);
  return imported;
}

/** \} */

/* -------------------------------------------------------------------- */
/** \name Evaluation
 * \{ */

/** A handle's transform in the owner's object space: its object's current relative matrix
 * times the inverse of the one at bind (identity without an object). */
static void handle_transform_get(const DiscreteElasticaHandle *handle,
                                 const Object *ob,
                                 float r_mat[4][4])
{
  unit_m4(r_mat);
  if (handle->object == NULL) {
    return;
  }
  float cur[4][4], bind_inv[4][4];
  MOD_discrete_elastica_handle_matrix_get(ob, handle->object, cur);
  if (handle->flag & MOD_DELASTICA_HANDLE_MAT_VALID) {
    if (!invert_m4_m4(bind_inv, (float(*)[4])handle->bind_mat)) {
      unit_m4(bind_inv);
    }
    mul_m4_m4m4(r_mat, cur, bind_inv);
  }
  else {
    copy_m4_m4(r_mat, cur);
  }
}

/**
 * Stores the engine handle's fast-path basis (or none, when the settings have no fast path)
 * in `demd` and, when given, in the original modifier `demd_orig`, so that saving the file
 * saves it.
 */
static void basis_store(DiscreteElasticaModifierData *demd,
                        DiscreteElasticaModifierData *demd_orig,
                        const ElBind *bind)
{
  MEM_SAFE_FREE(demd->bind_basis);
  demd->bind_basis_num = 0;
  const size_t size = el_basis_size(bind);
  if (size > 0 && size <= INT_MAX) {
    float *basis = MEM_malloc_arrayN(size, sizeof(float), "DiscreteElastica bind_basis");
    ElError err;
    if (el_basis_export(bind, basis, size, &err) == EL_OK) {
      demd->bind_basis = basis;
      demd->bind_basis_num = (int)size;
    }
    else {
      MEM_freeN(basis);
    }
  }
  if (demd_orig != NULL && demd_orig != demd) {
    MEM_SAFE_FREE(demd_orig->bind_basis);
    demd_orig->bind_basis = demd->bind_basis ? MEM_dupallocN(demd->bind_basis) : NULL;
    demd_orig->bind_basis_num = demd->bind_basis_num;
  }
}

/**
 * What the last evaluation did, for the panel and the RNA: in the evaluated modifier and,
 * from the active depsgraph, in the original one (runtime fields, not saved).
 */
static void eval_report(DiscreteElasticaModifierData *demd,
                        const ModifierEvalContext *ctx,
                        const char path,
                        const char factorized)
{
  demd->eval_path = path;
  demd->eval_factorized = factorized;
  if (DEG_is_active(ctx->depsgraph)) {
    DiscreteElasticaModifierData *demd_orig = (DiscreteElasticaModifierData *)
        BKE_modifier_get_original(ctx->object, &demd->modifier);
    if (demd_orig != NULL && demd_orig != demd) {
      demd_orig->eval_path = path;
      demd_orig->eval_factorized = factorized;
    }
  }
}

static char bind_is_factorized(const ElBind *bind)
{
  ElBindInfo info;
  return bind != NULL && el_bind_info(bind, &info) == EL_OK && info.factorized &&
         !info.factor_deferred;
}

/**
 * The Bind step (the operator forced this evaluation): the current input is the rest shape.
 * Builds the engine handle and stores the rest shape and the basis in the evaluated and the
 * original modifier. Nothing moves at bind.
 */
static void bind_store(DiscreteElasticaModifierData *demd,
                       const ModifierEvalContext *ctx,
                       DiscreteElasticaRuntime *rt,
                       const ElParams *params,
                       const float (*vertexCos)[3],
                       const MLoopTri *looptris,
                       const MLoop *loops,
                       const int tris_num,
                       const int verts_num,
                       const uint64_t signature)
{
  ModifierData *md = &demd->modifier;
  Object *ob = ctx->object;
  runtime_bind(rt, params, vertexCos, looptris, loops, tris_num, verts_num, NULL, 0);
  rt->signature = signature;
  if (rt->bind == NULL) {
    BKE_modifier_set_error(ob, md, "Bind failed: %s", rt->bind_error.message);
    return;
  }
  DiscreteElasticaModifierData *demd_orig = (DiscreteElasticaModifierData *)
      BKE_modifier_get_original(ob, md);
  const size_t size = sizeof(float[3]) * (size_t)verts_num;
  demd->bind_coords = MEM_mallocN(size, "DiscreteElastica bind_coords");
  memcpy(demd->bind_coords, vertexCos, size);
  demd->bind_verts_num = verts_num;
  demd->bind_tris_num = tris_num;
  if (demd_orig != NULL && demd_orig != demd) {
    MEM_SAFE_FREE(demd_orig->bind_coords);
    demd_orig->bind_coords = MEM_dupallocN(demd->bind_coords);
    demd_orig->bind_verts_num = verts_num;
    demd_orig->bind_tris_num = tris_num;
  }
  basis_store(demd, demd_orig, rt->bind);
  eval_report(demd, ctx, MOD_DELASTICA_EVAL_NONE, bind_is_factorized(rt->bind));
}

/**
 * The handle's map for the engine: the 3 x 4 affine part of `mat` (Blender's matrices are
 * column-major), row-major as el_deform_handles reads it.
 */
static void handle_affine_from_matrix(const float mat[4][4], double r_affine[12])
{
  for (int row = 0; row < 3; row++) {
    for (int col = 0; col < 4; col++) {
      r_affine[4 * row + col] = mat[col][row];
    }
  }
}

/* -------------------------------------------------------------------- */
/** \name Bind as a job
 *
 * A bind of a large mesh runs as a window-manager job, as Ocean's Bake does (see
 * `OBJECT_OT_discrete_elastica_bind`): the operator puts a #BindJobSlot in the original
 * modifier's runtime and forces one evaluation, which only collects the bind's input into the
 * job; the job binds in a thread, reporting progress through the engine's callback (which also
 * cancels); its end, in the main thread, stores the rest shape and the basis in the original
 * modifier and leaves the engine handle in the slot, where the next evaluation takes it.
 * Evaluations while the job runs pass the mesh through and say so.
 * \{ */

struct DiscreteElasticaBindJob {
  /** The engine's input, owned by the job. */
  ElMeshInput input;
  double *co;
  int *tris;
  unsigned char *roles;
  double *weights;
  int *handle_index;
  float (*rest_cos)[3];
  int verts_num;
  int tris_num;
  ElParams params;
  uint64_t signature;
  bool collected;
  /** The result: the engine handle, or the error. */
  ElBind *bind;
  ElError error;
  double seconds;
  /** The stage of the last progress call: where a cancelled bind stopped. */
  ElBindStage stage;
  /** The operator's progress function and its argument. */
  int (*progress)(void *user, float fraction);
  void *progress_user;
};

static void *job_dup(const void *src, const size_t size)
{
  void *dst = MEM_malloc_arrayN(size, 1, "DiscreteElastica bind job");
  memcpy(dst, src, size);
  return dst;
}

static void bind_job_slot_clear(ModifierData *md)
{
  BindJobSlot *slot = bind_job_slot_get(md);
  if (slot != NULL && slot->state == BIND_JOB_DONE) {
    bind_job_slot_free(slot);
    md->runtime = NULL;
  }
}

static void bind_job_collect(DiscreteElasticaBindJob *job,
                             const DiscreteElasticaRuntime *rt,
                             const ElParams *params,
                             const float (*rest_cos)[3],
                             const MLoopTri *looptris,
                             const MLoop *loops,
                             const int tris_num,
                             const int verts_num,
                             const uint64_t signature)
{
  const size_t nv = (size_t)verts_num;
  job->co = MEM_malloc_arrayN(nv * 3, sizeof(double), __func__);
  job->tris = MEM_malloc_arrayN((size_t)max_ii(tris_num, 1) * 3, sizeof(int), __func__);
  engine_arrays_fill(rest_cos, looptris, loops, tris_num, verts_num, job->co, job->tris);
  job->roles = job_dup(rt->roles, nv);
  job->weights = job_dup(rt->weights, sizeof(double) * nv);
  job->handle_index = job_dup(rt->handle_index, sizeof(int) * nv);
  job->rest_cos = job_dup(rest_cos, sizeof(float[3]) * nv);
  job->input = (ElMeshInput){
      .num_verts = verts_num,
      .rest_co = job->co,
      .num_tris = tris_num,
      .tris = job->tris,
      .roles = job->roles,
      .weights = job->weights,
      .handle_index = rt->handles_num > 0 ? job->handle_index : NULL,
      .num_handles = rt->handles_num,
  };
  job->verts_num = verts_num;
  job->tris_num = tris_num;
  job->params = *params;
  job->signature = signature;
  job->collected = true;
}

DiscreteElasticaBindJob *MOD_discrete_elastica_bind_job_new(DiscreteElasticaModifierData *demd)
{
  ModifierData *md = &demd->modifier;
  freeRuntimeData(md->runtime);
  DiscreteElasticaBindJob *job = MEM_callocN(sizeof(*job), __func__);
  BindJobSlot *slot = MEM_callocN(sizeof(*slot), __func__);
  slot->kind = RUNTIME_BIND_JOB_SLOT;
  slot->state = BIND_JOB_COLLECT;
  slot->collect = job;
  md->runtime = slot;
  return job;
}

bool MOD_discrete_elastica_bind_job_collected(DiscreteElasticaModifierData *demd,
                                              DiscreteElasticaBindJob *job)
{
  BindJobSlot *slot = bind_job_slot_get(&demd->modifier);
  /* Until the job ends the modifier is unbound: evaluations pass the mesh through. */
  demd->flag &= ~MOD_DELASTICA_BIND;
  if (!job->collected) {
    if (slot != NULL) {
      bind_job_slot_free(slot);
      demd->modifier.runtime = NULL;
    }
    return false;
  }
  if (slot != NULL) {
    slot->state = BIND_JOB_RUNNING;
    slot->collect = NULL;
  }
  return true;
}

int MOD_discrete_elastica_bind_job_verts_num(const DiscreteElasticaBindJob *job)
{
  return job->verts_num;
}

static int bind_job_progress(void *user, ElBindStage stage, double fraction)
{
  DiscreteElasticaBindJob *job = (DiscreteElasticaBindJob *)user;
  job->stage = stage;
  return job->progress(job->progress_user, (float)fraction);
}

void MOD_discrete_elastica_bind_job_run(DiscreteElasticaBindJob *job,
                                        int (*progress)(void *user, float fraction),
                                        void *progress_user)
{
  job->progress = progress;
  job->progress_user = progress_user;
  ElParams params = job->params;
  params.progress = bind_job_progress;
  params.progress_user = job;
  const double start = el_now_seconds();
  el_bind(&job->input, &params, &job->bind, &job->error);
  job->seconds = el_now_seconds() - start;
}

bool MOD_discrete_elastica_bind_job_end(DiscreteElasticaBindJob *job,
                                        DiscreteElasticaModifierData *demd,
                                        char *r_message,
                                        const size_t message_len)
{
  const bool bound = job->bind != NULL;
  if (bound) {
    BLI_snprintf(r_message,
                 message_len,
                 "Discrete Elastica: bound %d vertices in %.3f s",
                 job->verts_num,
                 job->seconds);
  }
  else if (job->error.status == EL_ERR_CANCELLED) {
    static const char *stage_names[EL_BIND_STAGE_COUNT] = {
        "topology", "operators", "ordering", "factorization", "basis"};
    BLI_snprintf(r_message,
                 message_len,
                 "Bind cancelled (in its %s stage): the modifier is not bound",
                 (unsigned int)job->stage < EL_BIND_STAGE_COUNT ? stage_names[job->stage] : "?");
  }
  else {
    BLI_snprintf(r_message, message_len, "Bind failed: %s", job->error.message);
  }
  if (demd == NULL) {
    return bound;
  }
  ModifierData *md = &demd->modifier;
  MOD_discrete_elastica_bind_free(demd);
  freeRuntimeData(md->runtime);
  BindJobSlot *slot = MEM_callocN(sizeof(*slot), __func__);
  slot->kind = RUNTIME_BIND_JOB_SLOT;
  slot->state = BIND_JOB_DONE;
  md->runtime = slot;
  if (!bound) {
    slot->error = job->error;
    BLI_strncpy(slot->error.message, r_message, sizeof(slot->error.message));
    return false;
  }
  demd->bind_coords = (float *)job->rest_cos;
  job->rest_cos = NULL;
  demd->bind_verts_num = job->verts_num;
  demd->bind_tris_num = job->tris_num;
  demd->flag |= MOD_DELASTICA_BIND;
  basis_store(demd, NULL, job->bind);
  slot->bind = job->bind;
  job->bind = NULL;
  slot->params = job->params;
  slot->signature = job->signature;
  slot->verts_num = job->verts_num;
  return true;
}

void MOD_discrete_elastica_bind_job_free(DiscreteElasticaBindJob *job)
{
  if (job->bind) {
    el_bind_free(job->bind);
  }
  MEM_SAFE_FREE(job->co);
  MEM_SAFE_FREE(job->tris);
  MEM_SAFE_FREE(job->roles);
  MEM_SAFE_FREE(job->weights);
  MEM_SAFE_FREE(job->handle_index);
  MEM_SAFE_FREE(job->rest_cos);
  MEM_freeN(job);
}

/** \} */

/** Not bound: passes the mesh through, showing why when the last Bind failed or the file's
 * bind data was dropped. */
static void unbound_report(DiscreteElasticaModifierData *demd, Object *ob, const int verts_num)
{
  ModifierData *md = &demd->modifier;
  const BindJobSlot *slot = bind_job_slot_get(BKE_modifier_get_original(ob, md));
  if (slot != NULL && slot->state == BIND_JOB_RUNNING) {
    BKE_modifier_set_warning(
        ob, md, "Binding: the progress is in the status bar, Esc or its button cancels");
    return;
  }
  if (slot != NULL && slot->state == BIND_JOB_DONE && slot->bind == NULL) {
    BKE_modifier_set_error(ob, md, "%s", slot->error.message);
    return;
  }
  DiscreteElasticaRuntime *rt = (DiscreteElasticaRuntime *)md->runtime;
  if (rt != NULL && rt->kind != RUNTIME_EVAL) {
    return;
  }
  if (rt != NULL && rt->bind == NULL && rt->bind_error.status != EL_OK &&
      rt->verts_num == verts_num) {
    BKE_modifier_set_error(ob, md, "Bind failed: %s", rt->bind_error.message);
    return;
  }
  /* No engine handle or buffers while unbound; only the input's vertex count, for the Bind
   * operator (#MOD_discrete_elastica_input_verts_num). */
  if (rt != NULL && (rt->bind != NULL || rt->roles != NULL)) {
    freeRuntimeData(rt);
    rt = NULL;
  }
  if (rt == NULL) {
    rt = MEM_callocN(sizeof(*rt), __func__);
    rt->kind = RUNTIME_EVAL;
    rt->handles_num = -1;
    md->runtime = rt;
  }
  rt->verts_num = verts_num;
  if (demd->flag & MOD_DELASTICA_BIND_DAMAGED) {
    BKE_modifier_set_error(ob, md, "Bind data in this file is damaged: bind again");
  }
}

double MOD_discrete_elastica_last_evaluation_seconds(const ModifierData *md_eval)
{
  const DiscreteElasticaRuntime *rt = md_eval ? (const DiscreteElasticaRuntime *)md_eval->runtime :
                                                NULL;
  return (rt != NULL && rt->kind == RUNTIME_EVAL) ? rt->eval_seconds : 0.0;
}

int MOD_discrete_elastica_input_verts_num(const ModifierData *md_eval)
{
  const DiscreteElasticaRuntime *rt = md_eval ? (const DiscreteElasticaRuntime *)md_eval->runtime :
                                                NULL;
  return (rt != NULL && rt->kind == RUNTIME_EVAL) ? rt->verts_num : -1;
}

/** The session UUID of the original of an evaluated mesh (copies made by the depsgraph have
 * none of their own); unique in the session, never reused. */
static unsigned int mesh_session_uuid(const Mesh *mesh)
{
  return mesh->id.orig_id != NULL ? mesh->id.orig_id->session_uuid : mesh->id.session_uuid;
}

/**
 * Whether the engine handle's key (settings, rest shape, roles, weights, handle indices,
 * triangles) is known to be unchanged since the last evaluation checked it in full, without
 * reading the vertex groups or hashing the rest mesh. This is what keeps an evaluation after
 * bind (a handle object moved, a frame changed) free of O(n) work in the glue. It holds only
 * when each input of the key is known not to have changed, from Blender's own bookkeeping:
 * - the rest shape, settings, handle list and group names live in this modifier's data, which
 *   only our code writes and the depsgraph replaces only by copying it (copyData, which resets
 *   `eval_path`): `evaluated_before`, this very copy's previous evaluation succeeded (it set its
 *   path), so it was checked and nothing has replaced it since;
 * - the vertex groups and triangles are those of the object's own mesh (no modifier before this
 *   one made another mesh: `input_is_object_mesh`), the same mesh as at that check (its session
 *   UUID, never reused, and counts), and the depsgraph has not tagged it in this update (the
 *   evaluated mesh changes only when the depsgraph copies the edited one, which it tags: edit
 *   mode, weight paint, Python edits with `update()`, an undo; a new depsgraph tags every ID).
 *   This is the test Corrective Smooth makes for its rest shape.
 * The trade: an input changed behind the depsgraph's back (data written into the evaluated
 * mesh directly) is no longer seen; everything else is, and anything that cannot be shown
 * unchanged this way (a constructive or weight modifier before this one, edit mode, a copy,
 * the first evaluation after loading) gets the full check, as before.
 */
static bool key_is_current(const DiscreteElasticaModifierData *demd,
                           const DiscreteElasticaRuntime *rt,
                           const ModifierEvalContext *ctx,
                           const Mesh *mesh,
                           const bool input_is_object_mesh,
                           const bool evaluated_before,
                           const ElParams *params,
                           const int verts_num)
{
  if (!evaluated_before || !input_is_object_mesh || rt == NULL || rt->kind != RUNTIME_EVAL ||
      rt->bind == NULL || rt->roles == NULL || rt->key_mesh_uuid == 0) {
    return false;
  }
  if ((mesh->id.tag & LIB_TAG_COPIED_ON_WRITE) == 0 || (mesh->id.recalc & ID_RECALC_ALL) != 0 ||
      mesh_session_uuid(mesh) != rt->key_mesh_uuid || mesh->totvert != verts_num ||
      mesh->totedge != rt->key_mesh_totedge || mesh->totloop != rt->key_mesh_totloop ||
      mesh->totpoly != rt->key_mesh_totpoly) {
    return false;
  }
  if (rt->verts_num != verts_num || demd->bind_verts_num != verts_num ||
      rt->handles_num != demd->handles_num || !params_equal(&rt->params, params)) {
    return false;
  }
  /* A bind job's result waits in the original modifier: the full path takes it. */
  const BindJobSlot *slot = bind_job_slot_get(
      BKE_modifier_get_original(ctx->object, (ModifierData *)&demd->modifier));
  return slot == NULL;
}

static void key_record(DiscreteElasticaRuntime *rt,
                       const Mesh *mesh,
                       const bool input_is_object_mesh)
{
  rt->key_mesh_uuid = input_is_object_mesh ? mesh_session_uuid(mesh) : 0;
  rt->key_mesh_totedge = mesh->totedge;
  rt->key_mesh_totloop = mesh->totloop;
  rt->key_mesh_totpoly = mesh->totpoly;
}

/**
 * The full check of the engine handle's key, and the Bind step: reads the triangles and the
 * vertex groups, hashes the rest mesh (#compute_signature), binds or collects a bind job's
 * input when binding, takes a finished bind job's handle, and rebuilds the engine handle when
 * the key changed. Records what it saw for #key_is_current.
 * \param input_is_object_mesh: `mesh` is the object's own (evaluated) mesh, as no modifier
 * before this one made another (see #key_is_current).
 * \return the runtime with a bound engine handle to deform with, or NULL when this evaluation
 * ends here (an error is shown, or it was the Bind step).
 */
static DiscreteElasticaRuntime *discrete_elastica_key_check(DiscreteElasticaModifierData *demd,
                                                            const ModifierEvalContext *ctx,
                                                            Mesh *mesh,
                                                            const bool input_is_object_mesh,
                                                            const ElParams *params_in,
                                                            const int verts_num,
                                                            float (*vertexCos)[3])
{
  ModifierData *md = &demd->modifier;
  Object *ob = ctx->object;
  const ElParams params = *params_in;
  const MLoopTri *looptris = BKE_mesh_runtime_looptri_ensure(mesh);
  const int tris_num = BKE_mesh_runtime_looptri_len(mesh);
  const MLoop *loops = BKE_mesh_loops(mesh);
  const bool is_binding = (demd->bind_coords == NULL);

  if (!is_binding) {
    if (demd->bind_verts_num != verts_num) {
      BKE_modifier_set_error(
          ob, md, "Vertices changed from %d to %d, bind again", demd->bind_verts_num, verts_num);
      return NULL;
    }
    if (demd->bind_tris_num != tris_num) {
      BKE_modifier_set_error(
          ob, md, "Faces changed (%d to %d triangles), bind again", demd->bind_tris_num, tris_num);
      return NULL;
    }
  }
  else if (!DEG_is_active(ctx->depsgraph)) {
    /* Binding writes into the original modifier: only from the active depsgraph. */
    BKE_modifier_set_error(ob, md, "Attempt to bind from inactive dependency graph");
    return NULL;
  }
  if (verts_num == 0 || tris_num == 0) {
    if (is_binding && verts_num > 0) {
      ElError no_faces = {EL_ERR_EMPTY_MESH, ""};
      BLI_strncpy(no_faces.message, "The mesh has no faces to deform", sizeof(no_faces.message));
      runtime_bind_failed(runtime_ensure(demd, verts_num), ob, md, &no_faces);
      return NULL;
    }
    BKE_modifier_set_error(ob, md, "The mesh has no faces to deform");
    return NULL;
  }

  DiscreteElasticaRuntime *rt = runtime_ensure(demd, verts_num);
  ElError roles_err = {EL_OK, ""};
  if (!read_roles(demd, ob, mesh, rt, verts_num, &roles_err)) {
    if (is_binding) {
      runtime_bind_failed(rt, ob, md, &roles_err);
    }
    else {
      BKE_modifier_set_error(ob, md, "%s", roles_err.message);
    }
    return NULL;
  }

  const float(*rest_cos)[3] = is_binding ? (const float(*)[3])vertexCos :
                                           (const float(*)[3])demd->bind_coords;
  const uint64_t signature = compute_signature(
      rt, &params, rest_cos, looptris, loops, tris_num, verts_num);

  BindJobSlot *slot = bind_job_slot_get(BKE_modifier_get_original(ob, md));
  if (is_binding && slot != NULL && slot->state == BIND_JOB_COLLECT) {
    /* The operator binds as a job: only its input is collected here. */
    bind_job_collect(
        slot->collect, rt, &params, rest_cos, looptris, loops, tris_num, verts_num, signature);
    return NULL;
  }
  if (is_binding) {
    bind_store(demd, ctx, rt, &params, rest_cos, looptris, loops, tris_num, verts_num, signature);
    return NULL;
  }
  if (slot != NULL && slot->state == BIND_JOB_DONE && slot->bind != NULL &&
      slot->signature == signature && slot->verts_num == verts_num &&
      params_equal(&slot->params, &params)) {
    /* A bind job's result: the engine handle it built is this evaluation's. */
    if (rt->bind) {
      el_bind_free(rt->bind);
    }
    rt->bind = slot->bind;
    slot->bind = NULL;
    rt->params = params;
    rt->signature = signature;
    memset(&rt->bind_error, 0, sizeof(rt->bind_error));
  }

  /* (Re)build the engine handle when its key changed, or on first use after loading a file. A
   * failed bind is not retried until the key changes: its error is shown again. */
  const bool key_changed = rt->signature != signature || !params_equal(&rt->params, &params);
  if (key_changed || (rt->bind == NULL && rt->bind_error.status == EL_OK)) {
    const bool imported = runtime_bind(rt,
                                       &params,
                                       rest_cos,
                                       looptris,
                                       loops,
                                       tris_num,
                                       verts_num,
                                       demd->bind_basis,
                                       demd->bind_basis_num);
    rt->signature = signature;
    if (!imported && rt->bind != NULL && DEG_is_active(ctx->depsgraph)) {
      /* Bound anew (the settings or groups changed since the bind, or the file's basis was
       * of other ones): the basis the file saves follows. */
      basis_store(
          demd, (DiscreteElasticaModifierData *)BKE_modifier_get_original(ob, md), rt->bind);
    }
  }
  if (rt->bind == NULL) {
    BKE_modifier_set_error(ob, md, "%s", rt->bind_error.message);
    return NULL;
  }
  key_record(rt, mesh, input_is_object_mesh);
  return rt;
}

static void discrete_elastica_do(DiscreteElasticaModifierData *demd,
                                 const ModifierEvalContext *ctx,
                                 Mesh *mesh,
                                 const bool input_is_object_mesh,
                                 float (*vertexCos)[3],
                                 const int verts_num)
{
  ModifierData *md = &demd->modifier;
  Object *ob = ctx->object;
  const double start = PIL_check_seconds_timer();
  /* Whether this copy of the modifier has been evaluated successfully (copyData resets it). */
  const bool evaluated_before = demd->eval_path != MOD_DELASTICA_EVAL_NONE;

  /* Until an evaluation succeeds: no path (every early return below is an error). */
  const DiscreteElasticaRuntime *rt_prev = (const DiscreteElasticaRuntime *)md->runtime;
  eval_report(demd,
              ctx,
              MOD_DELASTICA_EVAL_NONE,
              (rt_prev && rt_prev->kind == RUNTIME_EVAL) ? bind_is_factorized(rt_prev->bind) : 0);

  if (!(demd->flag & MOD_DELASTICA_BIND) && demd->bind_coords == NULL) {
    unbound_report(demd, ob, verts_num);
    return;
  }
  if (mesh == NULL) {
    BKE_modifier_set_error(ob, md, "Discrete Elastica needs a mesh");
    return;
  }

  const bool is_binding = (demd->bind_coords == NULL);
  ElParams params;
  params_from_modifier(demd, &params);
  DiscreteElasticaRuntime *rt = (DiscreteElasticaRuntime *)md->runtime;
  if (is_binding ||
      !key_is_current(
          demd, rt, ctx, mesh, input_is_object_mesh, evaluated_before, &params, verts_num)) {
    rt = discrete_elastica_key_check(
        demd, ctx, mesh, input_is_object_mesh, &params, verts_num, vertexCos);
    if (rt == NULL) {
      return;
    }
  }

  /* Fixed vertices keep their input, handle vertices follow their handle's object (blended by
   * their weight under hard constraints). When the constrained inputs are at their bind-time
   * positions (nothing before this modifier moved them) the engine combines its precomputed
   * basis instead of solving. */
  for (int h = 0; h < demd->handles_num; h++) {
    float mat[4][4];
    handle_transform_get(&demd->handles[h], ob, mat);
    handle_affine_from_matrix(mat, &rt->affine[12 * h]);
  }
  if (demd->handles_num == 0) {
    float mat[4][4];
    unit_m4(mat);
    handle_affine_from_matrix(mat, rt->affine);
  }

  /* The detail modes warm-start from the previous evaluation, which makes the viewport fast
   * but the result depend on the frames evaluated before. A render starts every frame cold, so
   * a frame renders the same in any order, alone or in a chunk of a render farm. */
  if (DEG_get_mode(ctx->depsgraph) == DAG_EVAL_RENDER) {
    el_bind_reset_warm_start(rt->bind);
  }

  ElError err;
  ElDeformInfo info;
  if (el_deform_handles(rt->bind, &vertexCos[0][0], rt->affine, &vertexCos[0][0], &info, &err) !=
      EL_OK) {
    BKE_modifier_set_error(ob, md, "%s", err.message);
    return;
  }
  eval_report(demd,
              ctx,
              info.path == EL_PATH_FAST ? MOD_DELASTICA_EVAL_FAST : MOD_DELASTICA_EVAL_GENERAL,
              bind_is_factorized(rt->bind));
  rt->eval_seconds = PIL_check_seconds_timer() - start;
  if (!info.converged) {
    BKE_modifier_set_warning(ob,
                             md,
                             "Iterative solver stopped at %d iterations (residual %.2g)",
                             info.iterations,
                             info.residual);
  }
  else if (rt->params.preserve_volume && !info.volume_restored) {
    BKE_modifier_set_warning(ob,
                             md,
                             "Preserve Volume: this pose's volume (%.3g of the rest) could not be "
                             "restored",
                             info.volume_before);
  }
}

#else /* WITH_MOD_DISCRETE_ELASTICA */

static void discrete_elastica_do(DiscreteElasticaModifierData *demd,
                                 const ModifierEvalContext *ctx,
                                 Mesh *mesh,
                                 const bool input_is_object_mesh,
                                 float (*vertexCos)[3],
                                 const int verts_num)
{
  UNUSED_VARS(mesh, input_is_object_mesh, vertexCos, verts_num);
  BKE_modifier_set_error(ctx->object, &demd->modifier, "Built without Discrete Elastica");
}

static void freeRuntimeData(void *UNUSED(runtime_data_v))
{
}

int MOD_discrete_elastica_input_verts_num(const ModifierData *UNUSED(md_eval))
{
  return -1;
}

double MOD_discrete_elastica_last_evaluation_seconds(const ModifierData *UNUSED(md_eval))
{
  return 0.0;
}

static void bind_job_slot_clear(ModifierData *UNUSED(md))
{
}

DiscreteElasticaBindJob *MOD_discrete_elastica_bind_job_new(
    DiscreteElasticaModifierData *UNUSED(demd))
{
  return NULL;
}

bool MOD_discrete_elastica_bind_job_collected(DiscreteElasticaModifierData *UNUSED(demd),
                                              DiscreteElasticaBindJob *UNUSED(job))
{
  return false;
}

int MOD_discrete_elastica_bind_job_verts_num(const DiscreteElasticaBindJob *UNUSED(job))
{
  return 0;
}

void MOD_discrete_elastica_bind_job_run(DiscreteElasticaBindJob *UNUSED(job),
                                        int (*progress)(void *user, float fraction),
                                        void *UNUSED(progress_user))
{
  UNUSED_VARS(progress);
}

bool MOD_discrete_elastica_bind_job_end(DiscreteElasticaBindJob *UNUSED(job),
                                        DiscreteElasticaModifierData *UNUSED(demd),
                                        char *r_message,
                                        const size_t message_len)
{
  BLI_strncpy(r_message, "Built without Discrete Elastica", message_len);
  return false;
}

void MOD_discrete_elastica_bind_job_free(DiscreteElasticaBindJob *UNUSED(job))
{
}

#endif /* WITH_MOD_DISCRETE_ELASTICA */

static void deformVerts(ModifierData *md,
                        const ModifierEvalContext *ctx,
                        Mesh *mesh,
                        float (*vertexCos)[3],
                        int verts_num)
{
  /* No mesh from the stack: only deform modifiers come before this one, and the input is the
   * object's own mesh. It is read as it is, rather than through a copy (which would compute
   * its triangulation again on every evaluation), and the key check may rely on its update
   * tags (see #key_is_current). */
  Mesh *mesh_object = (mesh == NULL && ctx->object->type == OB_MESH) ?
                          BKE_object_get_pre_modified_mesh(ctx->object) :
                          NULL;
  const bool input_is_object_mesh = mesh_object != NULL && mesh_object->edit_mesh == NULL &&
                                    mesh_object->totvert == verts_num;
  Mesh *mesh_src = input_is_object_mesh ?
                       mesh_object :
                       MOD_deform_mesh_eval_get(ctx->object, NULL, mesh, NULL, verts_num, false);

  discrete_elastica_do((DiscreteElasticaModifierData *)md,
                       ctx,
                       mesh_src,
                       input_is_object_mesh,
                       vertexCos,
                       verts_num);

  if (!ELEM(mesh_src, NULL, mesh, mesh_object)) {
    BKE_id_free(NULL, mesh_src);
  }
}

static void deformVertsEM(ModifierData *md,
                          const ModifierEvalContext *ctx,
                          struct BMEditMesh *editData,
                          Mesh *mesh,
                          float (*vertexCos)[3],
                          int verts_num)
{
  Mesh *mesh_src = MOD_deform_mesh_eval_get(ctx->object, editData, mesh, NULL, verts_num, false);

  /* The engine needs triangles and vertex groups as mesh data. */
  if (mesh_src != NULL) {
    BKE_mesh_wrapper_ensure_mdata(mesh_src);
  }

  discrete_elastica_do(
      (DiscreteElasticaModifierData *)md, ctx, mesh_src, false, vertexCos, verts_num);

  if (!ELEM(mesh_src, NULL, mesh)) {
    BKE_id_free(NULL, mesh_src);
  }
}

/** \} */

/* -------------------------------------------------------------------- */
/** \name Modifier type callbacks
 * \{ */

static void initData(ModifierData *md)
{
  DiscreteElasticaModifierData *demd = (DiscreteElasticaModifierData *)md;

  BLI_assert(MEMCMP_STRUCT_AFTER_IS_ZERO(demd, modifier));

  MEMCPY_STRUCT_AFTER(demd, DNA_struct_default_get(DiscreteElasticaModifierData), modifier);
}

static void copyData(const ModifierData *md, ModifierData *target, const int flag)
{
  const DiscreteElasticaModifierData *demd = (const DiscreteElasticaModifierData *)md;
  DiscreteElasticaModifierData *tdemd = (DiscreteElasticaModifierData *)target;

  BKE_modifier_copydata_generic(md, target, flag);

  tdemd->handles = MEM_dupallocN(demd->handles);
  tdemd->bind_coords = MEM_dupallocN(demd->bind_coords);
  tdemd->bind_basis = MEM_dupallocN(demd->bind_basis);
  /* A copy has not been evaluated: its first evaluation checks the key in full (see
   * #key_is_current). */
  tdemd->eval_path = MOD_DELASTICA_EVAL_NONE;
  tdemd->eval_factorized = 0;
}

static void freeData(ModifierData *md)
{
  DiscreteElasticaModifierData *demd = (DiscreteElasticaModifierData *)md;
  MOD_discrete_elastica_bind_free(demd);
  MEM_SAFE_FREE(demd->handles);
  demd->handles_num = 0;
  freeRuntimeData(md->runtime);
  md->runtime = NULL;
}

static bool isDisabled(const struct Scene *UNUSED(scene),
                       ModifierData *UNUSED(md),
                       bool UNUSED(useRenderParams))
{
  /* Never disabled: missing groups are reported in the panel instead. */
  return false;
}

static void requiredDataMask(ModifierData *md, CustomData_MeshMasks *r_cddata_masks)
{
  DiscreteElasticaModifierData *demd = (DiscreteElasticaModifierData *)md;

  if (demd->fixed_grp_name[0] != '\0' || demd->handles_num > 0) {
    r_cddata_masks->vmask |= CD_MASK_MDEFORMVERT;
  }
}

static void foreachIDLink(ModifierData *md, Object *ob, IDWalkFunc walk, void *userData)
{
  DiscreteElasticaModifierData *demd = (DiscreteElasticaModifierData *)md;

  for (int i = 0; i < demd->handles_num; i++) {
    walk(userData, ob, (ID **)&demd->handles[i].object, IDWALK_CB_NOP);
  }
  /* NULL after versioning moved it to the first handle; walked so that it is never left as a
   * file address. */
  walk(userData, ob, (ID **)&demd->object, IDWALK_CB_NOP);
}

static void updateDepsgraph(ModifierData *md, const ModifierUpdateDepsgraphContext *ctx)
{
  DiscreteElasticaModifierData *demd = (DiscreteElasticaModifierData *)md;
  bool has_object = false;
  for (int i = 0; i < demd->handles_num; i++) {
    Object *handle_object = demd->handles[i].object;
    if (handle_object != NULL) {
      DEG_add_object_relation(
          ctx->node, handle_object, DEG_OB_COMP_TRANSFORM, "Discrete Elastica Modifier");
      has_object = true;
    }
  }
  if (has_object) {
    /* The handle transforms are relative to the owner's transform. */
    DEG_add_depends_on_transform_relation(ctx->node, "Discrete Elastica Modifier");
  }
}

/** \} */

/* -------------------------------------------------------------------- */
/** \name User interface
 * \{ */

#ifdef WITH_MOD_DISCRETE_ELASTICA
/* What the bind built, read from the evaluated modifier's engine handle (the panel only shows
 * it when an evaluation has happened), and what the last evaluation did. */
static void draw_bind_info(const bContext *C,
                           uiLayout *layout,
                           PointerRNA *ob_ptr,
                           PointerRNA *ptr)
{
  Depsgraph *depsgraph = CTX_data_depsgraph_pointer(C);
  Object *ob = (Object *)ob_ptr->data;
  ModifierData *md = (ModifierData *)ptr->data;
  if (depsgraph == NULL || ob == NULL || md == NULL) {
    return;
  }
  ModifierData *md_eval = BKE_modifier_get_evaluated(depsgraph, ob, md);
  const DiscreteElasticaRuntime *rt = md_eval ? (const DiscreteElasticaRuntime *)md_eval->runtime :
                                                NULL;
  ElBindInfo info;
  if (rt == NULL || rt->bind == NULL || el_bind_info(rt->bind, &info) != EL_OK) {
    return;
  }
  uiLayout *col = uiLayoutColumn(layout, true);
  char text[256];
  if (info.factor_deferred) {
    /* Made from the basis saved in the file: the system is not built yet. */
    BLI_snprintf(text,
                 sizeof(text),
                 IFACE_("%d vertices, %d handle(s), read from the file in %.2f s"),
                 info.num_verts,
                 info.num_handles,
                 info.bind_seconds);
  }
  else {
    BLI_snprintf(text,
                 sizeof(text),
                 IFACE_("%d vertices, %d free, %d handle(s), bound in %.2f s"),
                 info.num_verts,
                 info.num_free,
                 info.num_handles,
                 info.bind_seconds);
  }
  uiItemL(col, text, ICON_INFO);
  const bool factorized = RNA_boolean_get(ptr, "is_factorized");
  if (factorized) {
    const char *solver = info.used_cholmod ? IFACE_("Cholesky") : IFACE_("LU");
    BLI_snprintf(text,
                 sizeof(text),
                 IFACE_("Factorized: %s%s%s, %.1f MB"),
                 solver,
                 info.fell_back ? IFACE_(" (fallback)") : "",
                 info.single_precision ? IFACE_(", single-precision solves") : "",
                 (double)info.memory_bytes / (1024.0 * 1024.0));
  }
  else {
    BLI_strncpy(text,
                info.factor_deferred ? IFACE_("Not factorized: built when first needed") :
                                       (info.fell_back ? IFACE_("Iterative (fallback)") :
                                                         IFACE_("Iterative, no factorization")),
                sizeof(text));
  }
  uiItemL(col, text, ICON_NONE);
  if (info.has_basis) {
    BLI_snprintf(text,
                 sizeof(text),
                 IFACE_("Fast path basis: %.1f MB, saved in the file"),
                 (double)info.basis_bytes / (1024.0 * 1024.0));
    uiItemL(col, text, ICON_NONE);
  }
  switch (RNA_enum_get(ptr, "last_evaluation_path")) {
    case MOD_DELASTICA_EVAL_FAST:
      uiItemL(col, IFACE_("Last evaluation: fast path (basis combination, no solve)"), ICON_NONE);
      break;
    case MOD_DELASTICA_EVAL_GENERAL:
      uiItemL(col, IFACE_("Last evaluation: general path (solve)"), ICON_NONE);
      break;
  }
}
#endif

/* The handle list, as Blender's own lists: a UI list with add and remove buttons, the active
 * handle's settings below it. */
static void draw_handles(const bContext *C, uiLayout *layout, PointerRNA *ob_ptr, PointerRNA *ptr)
{
  uiLayout *row = uiLayoutRow(layout, false);
  uiLayoutSetPropSep(row, false);
  uiTemplateList(row,
                 (bContext *)C,
                 "UI_UL_list",
                 "discrete_elastica_handles",
                 ptr,
                 "handles",
                 ptr,
                 "active_handle_index",
                 NULL,
                 3,
                 8,
                 UILST_LAYOUT_DEFAULT,
                 1,
                 UI_TEMPLATE_LIST_FLAG_NONE);
  uiLayout *col = uiLayoutColumn(row, false);
  uiLayout *sub = uiLayoutColumn(col, true);
  uiItemO(sub, "", ICON_ADD, "OBJECT_OT_discrete_elastica_handle_add");
  uiItemO(sub, "", ICON_REMOVE, "OBJECT_OT_discrete_elastica_handle_remove");
  uiItemS(col);
  sub = uiLayoutColumn(col, true);
  uiItemEnumO_string(
      sub, "", ICON_TRIA_UP, "OBJECT_OT_discrete_elastica_handle_move", "direction", "UP");
  uiItemEnumO_string(
      sub, "", ICON_TRIA_DOWN, "OBJECT_OT_discrete_elastica_handle_move", "direction", "DOWN");

  DiscreteElasticaModifierData *demd = (DiscreteElasticaModifierData *)ptr->data;
  const int active = demd->active_handle_index;
  if (active >= 0 && active < demd->handles_num) {
    PointerRNA handle_ptr;
    RNA_pointer_create(
        ptr->owner_id, &RNA_DiscreteElasticaHandle, &demd->handles[active], &handle_ptr);
    modifier_vgroup_ui(
        layout, &handle_ptr, ob_ptr, "vertex_group", "invert_vertex_group", IFACE_("Group"));
    uiItemR(layout, &handle_ptr, "object", 0, NULL, ICON_NONE);
  }
}

static void panel_draw(const bContext *C, Panel *panel)
{
  uiLayout *col, *row;
  uiLayout *layout = panel->layout;

  PointerRNA ob_ptr;
  PointerRNA *ptr = modifier_panel_get_property_pointers(panel, &ob_ptr);

  const bool is_bound = RNA_boolean_get(ptr, "is_bound");
  const bool has_group = RNA_string_length(ptr, "fixed_vertex_group") != 0 ||
                         RNA_collection_length(ptr, "handles") != 0;

  uiLayoutSetPropSep(layout, true);

#ifndef WITH_MOD_DISCRETE_ELASTICA
  uiItemL(layout, TIP_("Built without Discrete Elastica"), ICON_ERROR);
#endif

  modifier_vgroup_ui(
      layout, ptr, &ob_ptr, "fixed_vertex_group", "invert_fixed_vertex_group", IFACE_("Fixed"));

  uiItemL(layout, IFACE_("Handles"), ICON_NONE);
  draw_handles(C, layout, &ob_ptr, ptr);

  uiItemS(layout);

  /* As Rigid As Possible and Smoothed Rotations have their own energy. */
  const int detail = RNA_enum_get(ptr, "detail_type");
  const bool uses_energy = !ELEM(detail, MOD_DELASTICA_DETAIL_ARAP, MOD_DELASTICA_DETAIL_SR_ARAP);
  col = uiLayoutColumn(layout, false);
  uiLayoutSetActive(col, uses_energy);
  uiItemR(col, ptr, "laplacian_type", 0, NULL, ICON_NONE);
  uiItemR(col, ptr, "energy_type", 0, NULL, ICON_NONE);
  row = uiLayoutColumn(col, true);
  uiLayoutSetActive(
      row, uses_energy && RNA_enum_get(ptr, "energy_type") == MOD_DELASTICA_ENERGY_COMBINED);
  uiItemR(row, ptr, "stretch", 0, NULL, ICON_NONE);
  uiItemR(row, ptr, "bend", 0, NULL, ICON_NONE);

  uiItemS(layout);

  row = uiLayoutRow(layout, true);
  uiLayoutSetEnabled(row, is_bound || has_group);
  uiItemO(row,
          is_bound ? IFACE_("Unbind") : IFACE_("Bind"),
          ICON_NONE,
          "OBJECT_OT_discrete_elastica_bind");
#ifdef WITH_MOD_DISCRETE_ELASTICA
  if (is_bound) {
    draw_bind_info(C, layout, &ob_ptr, ptr);
  }
#endif

  modifier_panel_end(layout, ptr);
}

static void constraints_panel_draw(const bContext *UNUSED(C), Panel *panel)
{
  uiLayout *layout = panel->layout;
  PointerRNA *ptr = modifier_panel_get_property_pointers(panel, NULL);

  uiLayoutSetPropSep(layout, true);

  uiItemR(layout, ptr, "constraint_type", UI_ITEM_R_EXPAND, NULL, ICON_NONE);
  uiLayout *col = uiLayoutColumn(layout, false);
  uiLayoutSetActive(col, RNA_enum_get(ptr, "constraint_type") == MOD_DELASTICA_CONSTRAINT_SOFT);
  uiItemR(col, ptr, "soft_strength", 0, NULL, ICON_NONE);
}

static void solver_panel_draw(const bContext *UNUSED(C), Panel *panel)
{
  uiLayout *layout = panel->layout;
  PointerRNA *ptr = modifier_panel_get_property_pointers(panel, NULL);

  uiLayoutSetPropSep(layout, true);

  uiItemR(layout, ptr, "solver_type", UI_ITEM_R_EXPAND, NULL, ICON_NONE);
  uiLayout *col = uiLayoutColumn(layout, true);
  uiLayoutSetActive(col, RNA_enum_get(ptr, "solver_type") == MOD_DELASTICA_SOLVER_ITERATIVE);
  uiItemR(col, ptr, "tolerance", 0, NULL, ICON_NONE);
  uiItemR(col, ptr, "max_iterations", 0, NULL, ICON_NONE);
}

static void detail_panel_draw(const bContext *UNUSED(C), Panel *panel)
{
  uiLayout *layout = panel->layout;
  PointerRNA *ptr = modifier_panel_get_property_pointers(panel, NULL);

  uiLayoutSetPropSep(layout, true);

  uiItemR(layout, ptr, "detail_type", 0, NULL, ICON_NONE);
  const int detail = RNA_enum_get(ptr, "detail_type");
  uiLayout *col = uiLayoutColumn(layout, true);
  uiLayoutSetActive(col, detail != MOD_DELASTICA_DETAIL_NONE);
  uiItemR(col, ptr, "detail_iterations", 0, IFACE_("Iterations"), ICON_NONE);
  uiItemR(col, ptr, "detail_tolerance", 0, IFACE_("Tolerance"), ICON_NONE);
  /* Only Preserve Details weighs the turned edges against the energy. */
  uiLayout *sub = uiLayoutColumn(col, true);
  uiLayoutSetActive(sub, detail == MOD_DELASTICA_DETAIL_DEND);
  uiItemR(sub, ptr, "detail_strength", 0, IFACE_("Strength"), ICON_NONE);
  /* Only Smoothed Rotations pulls neighboring rotations together. */
  if (detail == MOD_DELASTICA_DETAIL_SR_ARAP) {
    uiItemR(col, ptr, "rotation_smoothing", 0, NULL, ICON_NONE);
  }
  uiItemR(col, ptr, "use_preserve_volume", 0, NULL, ICON_NONE);
}

static void panelRegister(ARegionType *region_type)
{
  PanelType *panel_type = modifier_panel_register(
      region_type, eModifierType_DiscreteElastica, panel_draw);
  modifier_subpanel_register(
      region_type, "constraints", "Constraints", NULL, constraints_panel_draw, panel_type);
  modifier_subpanel_register(
      region_type, "solver_type", "Solver", NULL, solver_panel_draw, panel_type);
  modifier_subpanel_register(
      region_type, "details", "Details", NULL, detail_panel_draw, panel_type);
}

/** \} */

/* -------------------------------------------------------------------- */
/** \name File I/O
 * \{ */

static void blendWrite(BlendWriter *writer, const ID *id_owner, const ModifierData *md)
{
  DiscreteElasticaModifierData demd = *(const DiscreteElasticaModifierData *)md;
  const bool is_undo = BLO_write_is_undo(writer);

  if (ID_IS_OVERRIDE_LIBRARY(id_owner) && !is_undo) {
    BLI_assert(!ID_IS_LINKED(id_owner));
    const bool is_local = (md->flag & eModifierFlag_OverrideLibrary_Local) != 0;
    if (!is_local) {
      /* Modifier coming from linked data cannot be bound from an override, so we can remove all
       * binding data, can save a significant amount of memory. */
      demd.bind_verts_num = 0;
      demd.bind_tris_num = 0;
      demd.bind_coords = NULL;
      demd.bind_basis_num = 0;
      demd.bind_basis = NULL;
      demd.flag &= ~MOD_DELASTICA_BIND;
    }
  }
  /* What the last evaluation did is not saved. */
  demd.eval_path = MOD_DELASTICA_EVAL_NONE;
  demd.eval_factorized = 0;

  BLO_write_struct_at_address(writer, DiscreteElasticaModifierData, md, &demd);

  if (demd.handles != NULL) {
    BLO_write_struct_array(writer, DiscreteElasticaHandle, demd.handles_num, demd.handles);
  }
  if (demd.bind_coords != NULL) {
    BLO_write_float3_array(writer, demd.bind_verts_num, demd.bind_coords);
  }
  if (demd.bind_basis != NULL) {
    BLO_write_float_array(writer, demd.bind_basis_num, demd.bind_basis);
  }
}

/** The settings a file holds, each with its RNA range (or its enum's items), for the checks. */
#define DELASTICA_ENUM_ITEMS_MAX 16
typedef struct SettingRanges {
  DiscreteElasticaEnumSetting enums[5];
  int enum_items[5][DELASTICA_ENUM_ITEMS_MAX];
  DiscreteElasticaFloatSetting floats[7];
  DiscreteElasticaIntSetting ints[2];
} SettingRanges;

static void setting_ranges_get(DiscreteElasticaModifierData *demd, SettingRanges *r_ranges)
{
  const DiscreteElasticaModifierData *def = DNA_struct_default_get(DiscreteElasticaModifierData);
  PointerRNA ptr;
  RNA_pointer_create(NULL, &RNA_DiscreteElasticaModifier, demd, &ptr);

  const struct {
    const char *name;
    char *value;
    char value_default;
  } enums[] = {
      {"laplacian_type", &demd->laplacian, def->laplacian},
      {"energy_type", &demd->energy, def->energy},
      {"constraint_type", &demd->constraint, def->constraint},
      {"solver_type", &demd->solver, def->solver},
      {"detail_type", &demd->detail, def->detail},
  };
  BLI_STATIC_ASSERT(ARRAY_SIZE(enums) == ARRAY_SIZE(r_ranges->enums), "enum settings");
  for (int i = 0; i < ARRAY_SIZE(enums); i++) {
    PropertyRNA *prop = RNA_struct_find_property(&ptr, enums[i].name);
    const EnumPropertyItem *items;
    bool free_items;
    RNA_property_enum_items(NULL, &ptr, prop, &items, NULL, &free_items);
    int items_num = 0;
    for (const EnumPropertyItem *item = items; item->identifier != NULL; item++) {
      /* Separators and headings (empty identifiers) are no values. */
      if (item->identifier[0] != '\0') {
        BLI_assert(items_num < DELASTICA_ENUM_ITEMS_MAX);
        if (items_num < DELASTICA_ENUM_ITEMS_MAX) {
          r_ranges->enum_items[i][items_num++] = item->value;
        }
      }
    }
    if (free_items) {
      MEM_freeN((void *)items);
    }
    r_ranges->enums[i] = (DiscreteElasticaEnumSetting){
        enums[i].value, r_ranges->enum_items[i], items_num, enums[i].value_default};
  }

  const struct {
    const char *name;
    float *value;
  } floats[] = {
      {"stretch", &demd->stretch},
      {"bend", &demd->bend},
      {"soft_strength", &demd->soft_strength},
      {"tolerance", &demd->tolerance},
      {"detail_strength", &demd->detail_strength},
      {"detail_tolerance", &demd->detail_tolerance},
      {"rotation_smoothing", &demd->rotation_smoothing},
  };
  BLI_STATIC_ASSERT(ARRAY_SIZE(floats) == ARRAY_SIZE(r_ranges->floats), "float settings");
  for (int i = 0; i < ARRAY_SIZE(floats); i++) {
    DiscreteElasticaFloatSetting *s = &r_ranges->floats[i];
    s->value = floats[i].value;
    RNA_property_float_range(
        &ptr, RNA_struct_find_property(&ptr, floats[i].name), &s->min, &s->max);
  }

  const struct {
    const char *name;
    int *value;
  } ints[] = {
      {"max_iterations", &demd->max_iterations},
      {"detail_iterations", &demd->detail_iterations},
  };
  BLI_STATIC_ASSERT(ARRAY_SIZE(ints) == ARRAY_SIZE(r_ranges->ints), "int settings");
  for (int i = 0; i < ARRAY_SIZE(ints); i++) {
    DiscreteElasticaIntSetting *s = &r_ranges->ints[i];
    s->value = ints[i].value;
    RNA_property_int_range(&ptr, RNA_struct_find_property(&ptr, ints[i].name), &s->min, &s->max);
  }
}

/**
 * Reads the bind data and checks it before any use (#MOD_discrete_elastica_bind_data_validate,
 * a function without Blender headers that `tests/fuzz/` fuzzes): every block has exactly the
 * length its count asks for (its real length, #MEM_allocN_len, compared before the byte swap of
 * a file of the other endianness), the counts agree with each other (the basis with the vertex
 * and handle counts), the stored matrices and values are finite, the handles' names end within
 * their field and every setting is within its RNA range. Damaged bind data is dropped: the
 * modifier is then unbound, passes the mesh through and its panel asks to bind again; the
 * file's read report says why. The engine checks the basis's header (which mesh, groups and
 * settings it belongs to) when it is imported.
 */
static void blendRead(BlendDataReader *reader, ModifierData *md)
{
  DiscreteElasticaModifierData *demd = (DiscreteElasticaModifierData *)md;

  /* Only the addresses: nothing is read or swapped before the lengths are checked. */
  BLO_read_data_address(reader, &demd->handles);
  BLO_read_data_address(reader, &demd->bind_coords);
  BLO_read_data_address(reader, &demd->bind_basis);

  SettingRanges ranges;
  setting_ranges_get(demd, &ranges);
  DiscreteElasticaBindData data = {
      .handles = demd->handles,
      .handles_len = demd->handles ? MEM_allocN_len(demd->handles) : 0,
      .handle_layout =
          {
              .size = sizeof(DiscreteElasticaHandle),
              .name_offset = offsetof(DiscreteElasticaHandle, vgroup_name),
              .name_len = sizeof(demd->handles->vgroup_name),
              .matrix_offset = offsetof(DiscreteElasticaHandle, bind_mat),
              .flag_offset = offsetof(DiscreteElasticaHandle, flag),
              .flag_mask = MOD_DELASTICA_HANDLE_INVERT | MOD_DELASTICA_HANDLE_MAT_VALID,
              .flag_matrix_valid = MOD_DELASTICA_HANDLE_MAT_VALID,
          },
      .handles_num = &demd->handles_num,
      .active_handle_index = &demd->active_handle_index,
      /* Files from before the handle list: versioning moves this matrix to the first handle. */
      .legacy_matrix = &demd->bind_handle_mat[0][0],
      .flag = &demd->flag,
      .flag_legacy_matrix_valid = MOD_DELASTICA_HANDLE_MAT_VALID_DEPRECATED,
      .coords = demd->bind_coords,
      .coords_len = demd->bind_coords ? MEM_allocN_len(demd->bind_coords) : 0,
      .verts_num = demd->bind_verts_num,
      .tris_num = demd->bind_tris_num,
      .basis = demd->bind_basis,
      .basis_len = demd->bind_basis ? MEM_allocN_len(demd->bind_basis) : 0,
      .basis_num = demd->bind_basis_num,
      .endian_switch = BLO_read_requires_endian_switch(reader),
      .floats = ranges.floats,
      .floats_num = ARRAY_SIZE(ranges.floats),
      .ints = ranges.ints,
      .ints_num = ARRAY_SIZE(ranges.ints),
      .enums = ranges.enums,
      .enums_num = ARRAY_SIZE(ranges.enums),
  };
  const eDiscreteElasticaBindDamage damage = MOD_discrete_elastica_bind_data_validate(&data);
  if (demd->handles_num == 0) {
    MEM_SAFE_FREE(demd->handles);
  }

  demd->eval_path = MOD_DELASTICA_EVAL_NONE;
  demd->eval_factorized = 0;
  if (damage != DELASTICA_BIND_DATA_OK) {
    BLO_reportf_wrap(BLO_read_data_reports(reader),
                     RPT_WARNING,
                     TIP_("Discrete Elastica modifier '%s': %s; its bind is dropped (bind again)"),
                     md->name,
                     MOD_discrete_elastica_bind_damage_str(damage));
    MOD_discrete_elastica_bind_free(demd);
    demd->flag |= MOD_DELASTICA_BIND_DAMAGED;
  }
}

/** \} */

ModifierTypeInfo modifierType_DiscreteElastica = {
    /* name */ N_("DiscreteElastica"),
    /* structName */ "DiscreteElasticaModifierData",
    /* structSize */ sizeof(DiscreteElasticaModifierData),
    /* srna */ &RNA_DiscreteElasticaModifier,
    /* type */ eModifierTypeType_OnlyDeform,
    /* flags */ eModifierTypeFlag_AcceptsMesh | eModifierTypeFlag_SupportsEditmode |
        eModifierTypeFlag_EnableInEditmode,
    /* icon */ ICON_MOD_MESHDEFORM,
    /* copyData */ copyData,

    /* deformVerts */ deformVerts,
    /* deformMatrices */ NULL,
    /* deformVertsEM */ deformVertsEM,
    /* deformMatricesEM */ NULL,
    /* modifyMesh */ NULL,
    /* modifyGeometrySet */ NULL,

    /* initData */ initData,
    /* requiredDataMask */ requiredDataMask,
    /* freeData */ freeData,
    /* isDisabled */ isDisabled,
    /* updateDepsgraph */ updateDepsgraph,
    /* dependsOnTime */ NULL,
    /* dependsOnNormals */ NULL,
    /* foreachIDLink */ foreachIDLink,
    /* foreachTexLink */ NULL,
    /* freeRuntimeData */ freeRuntimeData,
    /* panelRegister */ panelRegister,
    /* blendWrite */ blendWrite,
    /* blendRead */ blendRead,
};
