/*
 * measure.c - el_measure: how far a deformation is from rigid, and what it does to volume and
 * edge lengths. Used by the tests, the benchmark and `elastica measure`.
 *
 *   rigidity error  sum_i sum_{j in N(i)} |e'_ij - R_i e_ij|^2 / sum_i sum_j |e_ij|^2, over
 *                   directed 1-ring edges e_ij = x_j - x_i of used triangles, R_i the best
 *                   proper rotation of vertex i's 1-ring with uniform weights
 *                   (el_best_rotation); 0 for any rigid motion, scale-free;
 *   volume ratio    for a closed mesh (every edge of a used triangle in exactly two used
 *                   triangles), the enclosed volume deformed over rest (volume.c: about
 *                   the mean corner of each mesh, each triangle in one consistent
 *                   orientation);
 *   edge change     mean over unique edges of used triangles of |l' - l| / l (edges of
 *                   length 0 skipped).
 */
#include "internal.h"
#include "vec3.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* The enclosed volume about the mesh's mean corner (volume.c). */
static double signed_volume(const ElTopology *topo, const signed char *sign, const double *co)
{
  double o[3], d[4];
  el_mean_corner(topo, co, o);
  el_volume_polynomial(topo->tris, sign, topo->tri_ok, topo->num_tris, o, co, NULL, d);
  return d[0];
}

ElStatus el_measure(const ElMeshInput *rest,
                    const double *deformed_co,
                    ElMeasure *r_measure,
                    ElError *err)
{
  if (r_measure == NULL || deformed_co == NULL) {
    return el_error_set(err,
                        EL_ERR_INVALID_ARGUMENT,
                        "no %s was given",
                        r_measure == NULL ? "place for the measures" : "deformed positions");
  }
  memset(r_measure, 0, sizeof(*r_measure));
  ElStatus st = el_validate_mesh(rest, 0, err);
  if (st != EL_OK) {
    return st;
  }
  const size_t n3 = 3 * (size_t)rest->num_verts;
  for (size_t i = 0; i < n3; i++) {
    if (!isfinite(deformed_co[i])) {
      return el_error_set(err,
                          EL_ERR_NONFINITE,
                          "deformed vertex %zu is not finite; the measures need finite positions",
                          i / 3);
    }
  }
  ElTopology topo;
  st = el_topology_build(rest, &topo, err);
  if (st != EL_OK) {
    return st;
  }
  const double *X = rest->rest_co, *Y = deformed_co;
  double num = 0.0, den = 0.0, change = 0.0;
  long long edges = 0;
  for (int i = 0; i < topo.num_verts; i++) {
    const int q0 = topo.vert_adj_start[i], q1 = topo.vert_adj_start[i + 1];
    if (q0 == q1) {
      continue;
    }
    const double *xi = X + 3 * (size_t)i, *yi = Y + 3 * (size_t)i;
    double M[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
    for (int q = q0; q < q1; q++) {
      const size_t j = (size_t)topo.vert_adj[q];
      const double e[3] = {X[3 * j] - xi[0], X[3 * j + 1] - xi[1], X[3 * j + 2] - xi[2]};
      const double f[3] = {Y[3 * j] - yi[0], Y[3 * j + 1] - yi[1], Y[3 * j + 2] - yi[2]};
      for (int a = 0; a < 3; a++) {
        for (int b = 0; b < 3; b++) {
          M[3 * a + b] += f[a] * e[b];
        }
      }
      const double l = el_v3_norm(e), l2 = el_v3_norm(f);
      if ((int)j > i && l > 0.0) {
        change += fabs(l2 - l) / l;
        edges++;
      }
    }
    double R[9];
    el_best_rotation(M, R);
    for (int q = q0; q < q1; q++) {
      const size_t j = (size_t)topo.vert_adj[q];
      const double e[3] = {X[3 * j] - xi[0], X[3 * j + 1] - xi[1], X[3 * j + 2] - xi[2]};
      const double f[3] = {Y[3 * j] - yi[0], Y[3 * j + 1] - yi[1], Y[3 * j + 2] - yi[2]};
      for (int a = 0; a < 3; a++) {
        const double r = f[a] - (R[3 * a] * e[0] + R[3 * a + 1] * e[1] + R[3 * a + 2] * e[2]);
        num += r * r;
        den += e[a] * e[a];
      }
    }
  }
  r_measure->rigidity_error = den > 0.0 ? num / den : 0.0;
  r_measure->mean_edge_change = edges > 0 ? change / (double)edges : 0.0;
  r_measure->closed = el_mesh_is_closed(&topo);
  if (r_measure->closed) {
    /* each triangle with the sign of one orientation (orientation.c): a mesh whose faces
     * are ordered inconsistently still encloses its volume */
    signed char *sign = malloc((size_t)(topo.num_tris > 0 ? topo.num_tris : 1));
    st = sign != NULL ? el_orient_triangles(&topo, sign, err) :
                        el_error_set(err, EL_ERR_NO_MEMORY, "out of memory measuring the volume");
    if (st != EL_OK) {
      free(sign);
      el_topology_free(&topo);
      return st;
    }
    const double v0 = signed_volume(&topo, sign, X);
    r_measure->volume_ratio = v0 != 0.0 ? signed_volume(&topo, sign, Y) / v0 : 0.0;
    free(sign);
  }
  el_topology_free(&topo);
  el_error_clear(err);
  return EL_OK;
}
