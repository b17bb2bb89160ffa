/*
 * volume_correction.c - Preserve Volume (ElParams.preserve_volume) in the detail modes: the
 * iteration's result moved by the least-energy displacement that gives back the rest volume
 * (el_detail_restore_volume, after the iteration), and that move taken back out at the next
 * warm start (el_detail_undo_volume_correction). The volume, its gradient and the cubic along
 * the displacement are volume.c's; docs/method.md describes the correction and its measures.
 */
#include "detail.h"

#include <string.h>

/* Preserve Volume (volume.c): ds->cur += t z, z = K^-1 grad V(X) on the unknowns (X the
 * positions of ds->cur), t the root of V(X + t z) = V(rest) that el_volume_root reaches from
 * 0; without one ds->cur stays. A result that already encloses the rest volume (to rounding:
 * the rest shape, a rigid motion) is kept without a solve. Sets ds->volume_before,
 * ds->volume_restored and the volume's t_last (z stays in its grad, by vertex). */
ElStatus el_detail_restore_volume(ElBind *b, ElIterativeResult *res, ElError *err)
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
  const ElStatus st = el_detail_solve_direction(b, res, err);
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
void el_detail_undo_volume_correction(ElBind *b)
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
