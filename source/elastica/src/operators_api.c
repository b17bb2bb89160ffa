/*
 * operators_api.c - the public building blocks el_laplacian, el_energy_operator and
 * el_curvature (elastica.h).
 *
 * Each call validates its input like el_bind (without roles), builds the topology, calls
 * the internal builder and returns the result. On every failure the output is not
 * written except that *r_L / *r_A are set to NULL (when the pointer itself is valid),
 * the curvature arrays are left untouched, err holds the status and a message, and
 * everything allocated is freed. An ElSparse owns its own cholmod_common.
 */
#include "internal.h"

#include <stdlib.h>
#include <string.h>

/* A malloc'ed, started cholmod_common, or NULL with err set. */
static cholmod_common *new_common(ElError *err)
{
  cholmod_common *cc = malloc(sizeof(*cc));
  if (cc == NULL) {
    el_error_set(
        err, EL_ERR_NO_MEMORY, "out of memory (%zu bytes for CHOLMOD's state)", sizeof(*cc));
    return NULL;
  }
  el_cholmod_start(cc);
  return cc;
}

static void free_common(cholmod_common *cc)
{
  if (cc != NULL) {
    cholmod_l_finish(cc);
    free(cc);
  }
}

static ElStatus wrap_result(
    cholmod_sparse *M, cholmod_common *cc, ElSparse **r_out, const char *what, ElError *err)
{
  ElSparse *m = el_sparse_wrap(M, cc); /* consumes M and cc, also on failure */
  if (m == NULL) {
    return el_error_set(err, EL_ERR_NO_MEMORY, "out of memory returning the %s", what);
  }
  *r_out = m;
  el_error_clear(err);
  return EL_OK;
}

/* Validates the mesh, builds its topology and a CHOLMOD state for an operator call. On
 * failure nothing is left allocated and err holds the status. */
static ElStatus operator_begin(const ElMeshInput *mesh,
                               ElTopology *topo,
                               cholmod_common **r_cc,
                               ElError *err)
{
  ElStatus st = el_validate_mesh(mesh, 0, err);
  if (st != EL_OK) {
    return st;
  }
  st = el_topology_build(mesh, topo, err);
  if (st != EL_OK) {
    return st;
  }
  *r_cc = new_common(err);
  if (*r_cc == NULL) {
    el_topology_free(topo);
    return EL_ERR_NO_MEMORY;
  }
  return EL_OK;
}

ElStatus el_laplacian(const ElMeshInput *mesh, ElLaplacian type, ElSparse **r_L, ElError *err)
{
  if (r_L == NULL) {
    return el_error_set(
        err, EL_ERR_INVALID_ARGUMENT, "no place to return the Laplacian (r_L is NULL)");
  }
  *r_L = NULL;
  if ((int)type < 0 || (int)type >= EL_LAPLACIAN_COUNT) {
    return el_error_set(err,
                        EL_ERR_INVALID_ARGUMENT,
                        "unknown Laplacian type %d; use a value from 0 to %d",
                        (int)type,
                        EL_LAPLACIAN_COUNT - 1);
  }
  ElTopology topo;
  cholmod_common *cc = NULL;
  const ElStatus st = operator_begin(mesh, &topo, &cc, err);
  if (st != EL_OK) {
    return st;
  }
  ElError local;
  ElError *e = err != NULL ? err : &local; /* builders report the status through err */
  cholmod_sparse *L = el_build_laplacian(&topo, mesh->rest_co, type, cc, e);
  el_topology_free(&topo);
  if (L == NULL) {
    free_common(cc);
    return e->status;
  }
  return wrap_result(L, cc, r_L, "Laplacian", err);
}

ElStatus el_energy_operator(const ElMeshInput *mesh,
                            const ElParams *params,
                            ElSparse **r_A,
                            ElError *err)
{
  if (r_A == NULL) {
    return el_error_set(
        err, EL_ERR_INVALID_ARGUMENT, "no place to return the energy operator (r_A is NULL)");
  }
  *r_A = NULL;
  ElStatus st = el_validate_params(params, err);
  if (st != EL_OK) {
    return st;
  }
  ElTopology topo;
  cholmod_common *cc = NULL;
  st = operator_begin(mesh, &topo, &cc, err);
  if (st != EL_OK) {
    return st;
  }
  ElError local;
  ElError *e = err != NULL ? err : &local; /* builders report the status through err */
  cholmod_sparse *A = el_build_energy(&topo, mesh->rest_co, params, NULL, NULL, cc, e);
  el_topology_free(&topo);
  if (A == NULL) {
    free_common(cc);
    return e->status;
  }
  return wrap_result(A, cc, r_A, "energy operator", err);
}

ElStatus el_curvature(
    const ElMeshInput *mesh, double *r_H, double *r_K, double *r_G, double *r_area, ElError *err)
{
  ElStatus st = el_validate_mesh(mesh, 0, err);
  if (st != EL_OK) {
    return st;
  }
  ElTopology topo;
  st = el_topology_build(mesh, &topo, err);
  if (st != EL_OK) {
    return st;
  }
  /* Compute into scratch so the caller's arrays stay untouched on failure. */
  const size_t nv = (size_t)mesh->num_verts;
  double *buf = malloc(4 * nv * sizeof(double));
  if (buf == NULL) {
    el_topology_free(&topo);
    return el_error_set(err,
                        EL_ERR_NO_MEMORY,
                        "out of memory computing curvatures (%zu "
                        "bytes)",
                        4 * nv * sizeof(double));
  }
  st = el_build_curvature(&topo, mesh->rest_co, buf, buf + nv, buf + 2 * nv, buf + 3 * nv, err);
  el_topology_free(&topo);
  if (st == EL_OK) {
    double *outs[4] = {r_H, r_K, r_G, r_area};
    for (int k = 0; k < 4; k++) {
      if (outs[k] != NULL) {
        memcpy(outs[k], buf + k * nv, nv * sizeof(double));
      }
    }
  }
  free(buf);
  return st;
}
