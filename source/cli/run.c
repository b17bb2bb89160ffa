/*
 * run.c - one bind and its deform frames, shared by `deform` and `demo` (see cli.h)
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "clierr.h"
#include "vec3.h"

static int cmp_double(const void *a, const void *b)
{
  double x = *(const double *)a, y = *(const double *)b;
  return x < y ? -1 : x > y;
}

/* "DEND", "ARAP", "SR-ARAP" (nothing for none), as the report names the detail modes. */
static const char *detail_label(ElDetail d)
{
  switch (d) {
    case EL_DETAIL_DEND:
      return "DEND";
    case EL_DETAIL_ARAP:
      return "ARAP";
    case EL_DETAIL_SR_ARAP:
      return "SR-ARAP";
    default:
      return "";
  }
}

static void print_bind_info(const ElBindInfo *bi, const ElParams *p, double wall)
{
  cli_report(
      "bind: %.6f s (engine %.6f s = operators %.6f s + factor %.6f s): laplacian %s, "
      "energy %s, %s constraints, %s solver%s%s%s",
      wall,
      bi->bind_seconds,
      bi->operator_seconds,
      bi->factor_seconds,
      cli_enum_name(cli_laplacian_names, p->laplacian),
      cli_enum_name(cli_energy_names, p->energy),
      cli_enum_name(cli_constraint_names, p->constraint),
      cli_enum_name(cli_solver_names, p->solver),
      p->detail == EL_DETAIL_NONE ? "" : ", ",
      detail_label(p->detail),
      p->detail == EL_DETAIL_NONE ? "" : " detail");
  cli_report(
      "bind info: vertices %d, triangles %d, fixed %d, handle %d, free %d, loose %d "
      "(of which %d attached doubles), components %d",
      bi->num_verts,
      bi->num_tris,
      bi->num_fixed,
      bi->num_handle,
      bi->num_free,
      bi->num_loose,
      bi->num_attached,
      bi->num_components);
  cli_report(
      "bind info: solver used %s%s, symmetric %d, system %lld x %lld, nnz %lld, "
      "factor nnz %lld%s, memory %.2f MB",
      bi->factorized ?
          (bi->used_cholmod ? "direct CHOLMOD LL^T" : "direct UMFPACK LU") :
          (p->constraint == EL_CONSTRAINT_SOFT ? "iterative (LSQR)" : "iterative (GMRES)"),
      bi->fell_back ? " (fell back)" : "",
      bi->symmetric,
      bi->system_size,
      bi->system_size,
      bi->system_nnz,
      bi->factor_nnz,
      bi->single_precision ? " (solves in single precision)" : "",
      (double)bi->memory_bytes / (1024.0 * 1024.0));
  if (bi->fell_back)
    cli_report("bind info: fallback reason: %s", bi->fallback_reason);
}

int cli_run_deform(const CliMesh *m,
                   const unsigned char *roles,
                   const double *weights,
                   const ElParams *params,
                   const CliTransform *tr,
                   const CliRunOpts *ro,
                   CliRunResult *res)
{
  char err[512];
  int nv = m->num_verts, rc = 0;
  memset(res, 0, sizeof(*res));
  ElMeshInput in = {nv, m->co, m->num_tris, m->tris, roles, weights, NULL, 0};
  ElBind *bind = NULL;
  ElError e;
  memset(&e, 0, sizeof(e));
  double t0 = el_now_seconds();
  ElStatus st = el_bind(&in, params, &bind, &e);
  res->bind_seconds = el_now_seconds() - t0;
  if (st != EL_OK)
    return cli_engine_fail("bind", st, &e);
  el_bind_info(bind, &res->info);
  print_bind_info(&res->info, params, res->bind_seconds);

  /* Handle centroid (default pivot). */
  double c[3] = {0, 0, 0};
  int nh = 0;
  for (int i = 0; i < nv; i++)
    if (roles[i] == EL_ROLE_HANDLE) {
      for (int k = 0; k < 3; k++)
        c[k] += m->co[3 * (size_t)i + k];
      nh++;
    }
  if (nh)
    for (int k = 0; k < 3; k++)
      c[k] /= nh;

  size_t n3 = 3 * (size_t)nv;
  double *targets = malloc(sizeof(double) * (n3 ? n3 : 1));
  double *pos = malloc(sizeof(double) * (n3 ? n3 : 1));
  float *ftargets = ro->use_float ? malloc(sizeof(float) * (n3 ? n3 : 1)) : NULL;
  float *fpos = ro->use_float ? malloc(sizeof(float) * (n3 ? n3 : 1)) : NULL;
  double *times = malloc(sizeof(double) * (size_t)ro->frames);
  if (!targets || !pos || !times || (ro->use_float && (!ftargets || !fpos))) {
    rc = cli_fail(CLI_EXIT_MEMORY, "out of memory for %d vertices", nv);
    goto done;
  }
  for (int f = 1; f <= ro->frames; f++) {
    double t = (double)f / ro->frames;
    double M[16];
    cli_transform_matrix(tr, c, t, M);
    memcpy(targets, m->co, sizeof(double) * n3);
    for (int i = 0; i < nv; i++)
      if (roles[i] == EL_ROLE_HANDLE &&
          cli_apply_matrix(M, m->co + 3 * (size_t)i, targets + 3 * (size_t)i)) {
        rc = cli_fail(CLI_EXIT_USAGE, "the handle matrix maps vertex %d to infinity (w = 0)", i);
        goto done;
      }
    ElDeformInfo di;
    memset(&di, 0, sizeof(di));
    double d0 = el_now_seconds();
    if (ro->use_float) {
      for (size_t k = 0; k < n3; k++)
        ftargets[k] = (float)targets[k];
      st = el_deform_float(bind, ftargets, fpos, &di, &e);
      times[f - 1] = el_now_seconds() - d0;
      if (st == EL_OK)
        for (size_t k = 0; k < n3; k++) {
          pos[k] = fpos[k];
          targets[k] = ftargets[k];
        }
    }
    else {
      st = el_deform(bind, targets, pos, &di, &e);
      times[f - 1] = el_now_seconds() - d0;
    }
    if (st != EL_OK) {
      rc = cli_engine_fail("deform", st, &e);
      goto done;
    }
    res->last = di;
    if (ro->frames > 1 || params->solver == EL_SOLVER_ITERATIVE ||
        params->detail != EL_DETAIL_NONE)
      cli_report(
          "frame %d/%d: deform %.6f s (engine %.6f s), iterations %d, residual %.3g, "
          "converged %d",
          f,
          ro->frames,
          times[f - 1],
          di.seconds,
          di.iterations,
          di.residual,
          di.converged);
    if (params->detail != EL_DETAIL_NONE)
      cli_report("frame %d/%d: %s outer iterations %d",
                 f,
                 ro->frames,
                 detail_label(params->detail),
                 di.detail_iterations);
    if (params->preserve_volume)
      cli_report("frame %d/%d: volume %.6f of rest before the correction, %s",
                 f,
                 ro->frames,
                 di.volume_before,
                 di.volume_restored ? "restored" : "not restored (no root near the result)");
    if (ro->out_frames) {
      char path[4096];
      snprintf(path, sizeof(path), ro->out_frames, f);
      int w = cli_mesh_write_ex(path, m, pos, ro->rgb, err, sizeof(err));
      if (w) {
        rc = cli_fail_io(w, err);
        goto done;
      }
    }
  }
  /* Statistics of the last frame. */
  for (int i = 0; i < nv; i++) {
    const double *p = pos + 3 * (size_t)i;
    double d = cli_dist3(p, m->co + 3 * (size_t)i);
    if (d > res->max_displacement)
      res->max_displacement = d;
    if (roles[i] != EL_ROLE_FREE) {
      double ce = cli_dist3(p, targets + 3 * (size_t)i);
      if (ce > res->max_constraint_err)
        res->max_constraint_err = ce;
    }
  }
  res->deform_last = times[ro->frames - 1];
  qsort(times, (size_t)ro->frames, sizeof(double), cmp_double);
  res->deform_min = times[0];
  res->deform_median = ro->frames % 2 ? times[ro->frames / 2] :
                                        0.5 * (times[ro->frames / 2 - 1] + times[ro->frames / 2]);
  cli_report(
      "deform: %d frame(s), last %.6f s, median %.6f s, min %.6f s; max |X'-C| at "
      "constraints %.3g, max displacement %.6g",
      ro->frames,
      res->deform_last,
      res->deform_median,
      res->deform_min,
      res->max_constraint_err,
      res->max_displacement);
  if (ro->out) {
    int w = cli_mesh_write_ex(ro->out, m, pos, ro->rgb, err, sizeof(err));
    if (w) {
      rc = cli_fail_io(w, err);
      goto done;
    }
    cli_report("wrote %s", ro->out);
  }
done:
  free(targets);
  free(pos);
  free(ftargets);
  free(fpos);
  free(times);
  el_bind_free(bind);
  return rc;
}
