/*
 * handles.c - several handles: checking ElMeshInput.handle_index and the key of the basis.
 *
 * A mesh input without handle_index (the older, single-handle callers) has one handle:
 * every HANDLE vertex is in handle 0. With it, every HANDLE vertex names its handle in
 * [0, num_handles); entries of FIXED and FREE vertices are not read.
 *
 * el_basis_key hashes (FNV-1a, 64 bit, over the bytes) everything the affine basis depends
 * on, so that an imported basis of another mesh, other groups or other settings is refused.
 */
#include "solver.h"

#include <string.h>

ElStatus el_handles_validate(const ElMeshInput *mesh, int *r_num_handles, ElError *err)
{
  if (mesh->handle_index == NULL) {
    if (mesh->num_handles < 0 || mesh->num_handles > 1) {
      return el_error_set(err,
                          EL_ERR_INVALID_ARGUMENT,
                          "num_handles is %d but no handle index per vertex was given; give "
                          "handle_index or set num_handles to 1",
                          mesh->num_handles);
    }
    *r_num_handles = 1;
    return EL_OK;
  }
  if (mesh->num_handles < 1 || mesh->num_handles > EL_MAX_HANDLES) {
    return el_error_set(err,
                        EL_ERR_INVALID_ARGUMENT,
                        "num_handles is %d; with a handle index per vertex it must be from 1 "
                        "to %d",
                        mesh->num_handles,
                        EL_MAX_HANDLES);
  }
  for (int v = 0; v < mesh->num_verts; v++) {
    if (mesh->roles[v] != EL_ROLE_HANDLE) {
      continue;
    }
    const int h = mesh->handle_index[v];
    if (h < 0 || h >= mesh->num_handles) {
      return el_error_set(err,
                          EL_ERR_INVALID_ARGUMENT,
                          "handle vertex %d names handle %d, but there are %d handles (0 to "
                          "%d)",
                          v,
                          h,
                          mesh->num_handles,
                          mesh->num_handles - 1);
    }
  }
  *r_num_handles = mesh->num_handles;
  return EL_OK;
}

static unsigned long long fnv(unsigned long long h, const void *data, size_t len)
{
  const unsigned char *p = data;
  for (size_t i = 0; i < len; i++) {
    h ^= p[i];
    h *= 1099511628211ULL;
  }
  return h;
}

unsigned long long el_basis_key(const ElMeshInput *mesh, const ElParams *params)
{
  unsigned long long h = 14695981039346656037ULL;
  const size_t nv = (size_t)mesh->num_verts;
  const int head[5] = {mesh->num_verts,
                       mesh->num_tris,
                       (int)params->laplacian,
                       (int)params->energy,
                       (int)params->constraint};
  h = fnv(h, head, sizeof(head));
  const double scal[3] = {params->stretch, params->bend, params->soft_strength};
  h = fnv(h, scal, sizeof(scal));
  h = fnv(h, mesh->rest_co, sizeof(double) * 3 * nv);
  h = fnv(h, mesh->tris, sizeof(int) * 3 * (size_t)mesh->num_tris);
  h = fnv(h, mesh->roles, nv);
  if (mesh->weights != NULL) {
    h = fnv(h, mesh->weights, sizeof(double) * nv);
  }
  for (size_t v = 0; v < nv; v++) {
    if (mesh->roles[v] == EL_ROLE_HANDLE) {
      const int hv = el_handle_of(mesh, (int)v);
      h = fnv(h, &hv, sizeof(hv));
    }
  }
  return h;
}
