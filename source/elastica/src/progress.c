/*
 * progress.c - the bind's progress callback (ElParams.progress).
 *
 * Each stage covers a fixed share of the whole bind, estimated from the 100k- and
 * 1M-vertex bars of bench/ (bench/README.md, 2026-12-17: at 1M 0.7 / 2.6 / 14 / 12 / 1.2 s,
 * at 100k 0.17 / 0.32 / 1.0 / 0.5 / 0.04 s): topology 3 %, operators 10 %, ordering 42 %,
 * factorization 40 %, basis 5 %. The fraction reported is kept non-decreasing, so a
 * progress bar never moves back.
 *
 * The ticker: CHOLMOD's numeric factorization is one call that reports nothing (9-12 s of
 * the 1M bind), so while it runs a thread of the ticker's reports the stage's progress every
 * EL_TICK_SECONDS, estimated from the time elapsed against the time expected for the
 * factor's size: within = EL_TICK_CEILING (1 - exp(-t / T)), which moves at once, slows as
 * t passes T and never reaches the ceiling, so a wrong T only changes the pace. A cancel
 * asked for meanwhile is recorded and takes effect when the factorization ends.
 */
#include "solver.h"

#include <math.h>
#include <string.h>
#include <time.h>

#define EL_TICK_SECONDS 0.1
#define EL_TICK_CEILING 0.85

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

static void *ticker_main(void *arg)
{
  ElProgressTicker *t = arg;
  pthread_mutex_lock(&t->lock);
  while (!t->stop) {
    const double now = el_now_seconds();
    const double wake = now + t->interval;
    struct timespec until;
    until.tv_sec = (time_t)wake;
    until.tv_nsec = (long)((wake - (double)until.tv_sec) * 1e9);
    pthread_cond_timedwait(&t->wake, &t->lock, &until);
    if (t->stop || t->cancelled) {
      continue;
    }
    const double elapsed = el_now_seconds() - t->start;
    const double within = EL_TICK_CEILING * (1.0 - exp(-elapsed / t->expected_seconds));
    if (el_progress(t->progress, t->stage, within)) {
      t->cancelled = 1;
    }
  }
  pthread_mutex_unlock(&t->lock);
  return NULL;
}

int el_progress_ticker_start(ElProgressTicker *t,
                             ElProgress *progress,
                             ElBindStage stage,
                             double expected_seconds,
                             double interval)
{
  memset(t, 0, sizeof(*t));
  if (progress == NULL || progress->fn == NULL) {
    return 0;
  }
  t->progress = progress;
  t->stage = stage;
  t->expected_seconds = expected_seconds > 1e-3 ? expected_seconds : 1e-3;
  t->interval = interval > 0.0 ? interval : EL_TICK_SECONDS;
  t->start = el_now_seconds();
  pthread_condattr_t attr;
  if (pthread_condattr_init(&attr) != 0) {
    return 0;
  }
  const int clock_ok = pthread_condattr_setclock(&attr, CLOCK_MONOTONIC) == 0;
  const int cond_ok = clock_ok && pthread_cond_init(&t->wake, &attr) == 0;
  pthread_condattr_destroy(&attr);
  if (!cond_ok) {
    return 0;
  }
  if (pthread_mutex_init(&t->lock, NULL) != 0) {
    pthread_cond_destroy(&t->wake);
    return 0;
  }
  if (pthread_create(&t->thread, NULL, ticker_main, t) != 0) {
    pthread_mutex_destroy(&t->lock);
    pthread_cond_destroy(&t->wake);
    return 0;
  }
  t->running = 1;
  return 1;
}

int el_progress_ticker_stop(ElProgressTicker *t)
{
  if (!t->running) {
    return 0;
  }
  pthread_mutex_lock(&t->lock);
  t->stop = 1;
  pthread_cond_signal(&t->wake);
  pthread_mutex_unlock(&t->lock);
  pthread_join(t->thread, NULL);
  pthread_mutex_destroy(&t->lock);
  pthread_cond_destroy(&t->wake);
  t->running = 0;
  return t->cancelled;
}
