/*
 * threads.c - the engine's control of BLAS and OpenMP threads around its CHOLMOD calls.
 *
 * CHOLMOD's supernodal factorization and solves call BLAS/LAPACK; Debian links them to
 * OpenBLAS, whose thread count is process-wide and whose idle threads spin. The engine
 * sets it itself, no environment variable needed: el_threads_pin sets OpenBLAS (found at
 * run time with dlsym, so a reference BLAS without these controls also works) and the
 * calling thread's OpenMP team size to a fixed count and returns what was set before;
 * el_threads_restore puts it back. A fixed count makes CHOLMOD's results independent of
 * the caller's settings and the machine's core count (issue: deterministic evaluation).
 *
 * CHOLMOD's supernodal factorization also has OpenMP loops of its own (clearing and
 * assembling each supernode's columns) that ask for 4 threads with a num_threads clause,
 * which the team size set above does not limit. Their results do not depend on the thread
 * count (every entry is written by one iteration), but on 2 cores 4 threads per supernode
 * cost more than they give: pinned to one thread, the 300k-vertex bar's factorization took
 * 2.8 s instead of 3.3-4.5 s (loaded machine, same bits). So a pin to one thread also sets
 * the calling thread's max-active-levels to 0, which makes every parallel region inactive
 * (one thread) whatever its clause; it is a per-thread setting like the team size (checked
 * with libgomp: another thread keeps its own), restored afterwards.
 *
 * The OpenBLAS controls are looked up once per handle (el_threads_init, at bind): dlsym of
 * a missing symbol sets a dlerror string, which allocates; a deform only calls the
 * pointers it found.
 *
 * The split loops measure how long their threads were not running, and a handle on a busy
 * machine uses fewer of them for a while (contention.c).
 */
#define _GNU_SOURCE
#include "solver.h"

#include <dlfcn.h>
#include <math.h>
#include <string.h>
#ifdef _OPENMP
#  include <omp.h>
#endif

void el_threads_init(ElThreads *t)
{
  t->blas_set = (void (*)(int))dlsym(RTLD_DEFAULT, "openblas_set_num_threads");
  t->blas_get = (int (*)(void))dlsym(RTLD_DEFAULT, "openblas_get_num_threads");
  if (t->blas_set == NULL || t->blas_get == NULL) {
    t->blas_set = NULL;
    t->blas_get = NULL;
  }
  t->loop_threads = 0;
  t->contention = NULL;
  t->parallel_min = EL_PARALLEL_MIN;
  t->combine_min = EL_COMBINE_PARALLEL_MIN;
#ifdef _OPENMP
  /* with more cores than two, one core no longer fills the memory bandwidth and a
   * descheduled thread is less likely: the combination splits like the other loops */
  if (omp_get_num_procs() > EL_COMBINE_SERIAL_PROCS) {
    t->combine_min = EL_PARALLEL_MIN;
  }
#endif
}

ElThreadsSaved el_threads_pin(const ElThreads *t, int count)
{
  ElThreadsSaved s = {0, 0, -1};
  if (t->blas_get != NULL) {
    s.blas = t->blas_get();
    if (s.blas != count) {
      t->blas_set(count);
    }
  }
#ifdef _OPENMP
  s.omp = omp_get_max_threads();
  if (s.omp != count) {
    omp_set_num_threads(count);
  }
  if (count <= 1) {
    s.levels = omp_get_max_active_levels();
    if (s.levels != 0) {
      omp_set_max_active_levels(0);
    }
  }
#endif
  return s;
}

void el_threads_restore(const ElThreads *t, ElThreadsSaved saved)
{
  if (t->blas_get != NULL && saved.blas > 0 && t->blas_get() != saved.blas) {
    t->blas_set(saved.blas);
  }
#ifdef _OPENMP
  if (saved.omp > 0 && omp_get_max_threads() != saved.omp) {
    omp_set_num_threads(saved.omp);
  }
  if (saved.levels >= 0 && omp_get_max_active_levels() != saved.levels) {
    omp_set_max_active_levels(saved.levels);
  }
#endif
}

void el_parallel_range(const ElThreads *t, long n, ElRangeFn fn, void *ctx)
{
  el_parallel_range_weighted(t, n, 1, fn, ctx);
}

void el_parallel_range_weighted(const ElThreads *t, long n, long weight, ElRangeFn fn, void *ctx)
{
#ifdef _OPENMP
  /* A team is entered only when it has several threads: libgomp allocates a new team
   * for every one-thread region, but reuses its pool's team for the same size. */
  int count = omp_get_max_threads();
  if (t->loop_threads > 0 && t->loop_threads < count) {
    count = t->loop_threads;
  }
  ElContention *busy = t->contention;
  const int wide = n * weight >= t->parallel_min && count > 1;
  const double start = busy != NULL && wide ? el_now_seconds() : 0.0;
  if (busy != NULL && wide) {
    count = el_contention_team(busy, start, count);
  }
  if (wide && count > 1) {
    /* the longest time a thread was not running, as bits (el_max_bits), and the team OpenMP
     * gave (it may be smaller than asked) */
    uint64_t latest = 0;
    int team_got = count;
#  pragma omp parallel num_threads(count)
    {
      const long i = omp_get_thread_num(), team = omp_get_num_threads();
      const double cpu0 = busy != NULL ? el_thread_cpu_seconds() : 0.0;
      fn(ctx, n * i / team, n * (i + 1) / team);
      if (busy != NULL) {
        /* from the loop's start to this thread's end, the time it did not run: its late
         * start, and any time slice it lost while working (NaN if a clock failed: prompt) */
        const double lost = el_now_seconds() - start - (el_thread_cpu_seconds() - cpu0);
        if (lost > 0.0) {
          uint64_t bits;
          memcpy(&bits, &lost, sizeof(bits));
          el_max_bits(&latest, bits);
        }
        if (i == 0) {
          team_got = (int)team;
        }
      }
    }
    if (busy != NULL) {
      double late;
      memcpy(&late, &latest, sizeof(late));
      el_contention_note(busy, late, start, team_got);
    }
    return;
  }
#endif
  (void)t;
  (void)weight;
  fn(ctx, 0, n);
}

void el_bind_set_threads(ElBind *bind, int threads)
{
  if (bind == NULL) {
    return;
  }
  bind->threads.loop_threads = threads < 0 ? 0 : threads;
  if (bind->general != NULL) {
    el_bind_set_threads(bind->general, threads);
  }
  if (bind->linear_start != NULL) {
    el_bind_set_threads(bind->linear_start, threads);
  }
}

int el_parallel_start(void)
{
  /* libgomp creates its threads, their stacks and thread-local storage, at the first parallel
   * region of a process and keeps them: starting it at bind keeps that out of the first deform */
  int threads = 0;
#ifdef _OPENMP
#  pragma omp parallel
  {
#  pragma omp atomic
    threads++;
  }
#endif
  return threads;
}
