/*
 * progress.c - the bind's progress callback (ElParams.progress).
 *
 * Each stage covers a fixed share of the whole bind, estimated from the 100k- and
 * 1M-vertex bars of bench/ (bench/README.md, 2026-12-17: at 1M 0.7 / 2.6 / 14 / 12 / 1.2 s,
 * at 100k 0.17 / 0.32 / 1.0 / 0.5 / 0.04 s): topology 3 %, operators 10 %, ordering 42 %,
 * factorization 40 %, basis 5 %. The fraction reported is kept non-decreasing, so a
 * progress bar never moves back.
 */
#include "solver.h"

static const double stage_start[EL_BIND_STAGE_COUNT + 1] = {0.0, 0.03, 0.13, 0.55, 0.95, 1.0};

static const char *stage_name[EL_BIND_STAGE_COUNT] = {
    "topology", "operators", "ordering", "factorization", "basis"};

int el_progress(ElProgress *p, ElBindStage stage, double within)
{
  if (p == NULL || p->fn == NULL) {
    return 0;
  }
  within = within < 0.0 ? 0.0 : (within > 1.0 ? 1.0 : within);
  const double lo = stage_start[stage], hi = stage_start[stage + 1];
  double f = lo + within * (hi - lo);
  if (f < p->last) {
    f = p->last;
  }
  p->last = f;
  return p->fn(p->user, stage, f) != 0;
}

ElStatus el_progress_cancelled(ElError *err, ElBindStage stage)
{
  return el_error_set(err,
                      EL_ERR_CANCELLED,
                      "the bind was cancelled during the %s stage; nothing was kept (bind "
                      "again to deform)",
                      stage_name[stage]);
}
