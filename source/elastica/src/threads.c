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
 * A busy machine (ElContention, per handle). A parallel loop waits at its end for its
 * slowest thread. When another program, or another thread of the caller (Blender evaluating
 * a second object), holds a core, the loop's worker on that core runs only when the
 * scheduler gives it a time slice, and every loop of an iteration then waits milliseconds
 * for it: with one busy process beside it on the 2 cores, an ARAP iteration of a 17k-vertex
 * mesh took 8.7-9.3 ms on two threads against about 3 on one. So each thread of a split loop
 * measures the time it was not running, from the loop's start to its own end less its CPU
 * time (CLOCK_THREAD_CPUTIME_ID: a late start and any time slice lost while working), and
 * the longest counts as late above EL_LATE_START. After EL_LATE_STRIKES late loops among the
 * last EL_LATE_WINDOW the handle's loops use half as many threads (on 2 cores the calling
 * thread alone, whose workers then go to sleep instead of spinning against the other work)
 * for EL_LATE_BACKOFF seconds, and halve again if they are still late; after that they try
 * all of them again. The split never changes a result, so neither does this; bench/README.md
 * has the measurements.
 */
#define _GNU_SOURCE
#include "solver.h"

#include <dlfcn.h>
#include <math.h>
#include <string.h>
#include <time.h>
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

/* The calling thread's CPU time (seconds). */
static double thread_cpu_seconds(void)
{
  struct timespec ts;
  if (clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts) != 0) {
    return 0.0;
  }
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

int el_contention_team(const ElContention *c, double now, int count)
{
  return now < c->reduced_until && c->team < count ? c->team : count;
}

int el_contention_note(ElContention *c, double late, double now, int team)
{
  const unsigned window = (1u << EL_LATE_WINDOW) - 1u;
  c->late_mask = ((c->late_mask << 1) | (late > EL_LATE_START ? 1u : 0u)) & window;
  if (__builtin_popcount(c->late_mask) < EL_LATE_STRIKES) {
    return 0;
  }
  c->reduced_until = now + EL_LATE_BACKOFF;
  c->team = team / 2 > 1 ? team / 2 : 1;
  c->late_mask = 0;
  c->spells++;
  return 1;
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
  const double start = busy != NULL && wide ? omp_get_wtime() : 0.0;
  if (busy != NULL && wide) {
    count = el_contention_team(busy, start, count);
  }
  if (wide && count > 1) {
    uint64_t latest = 0; /* the longest time a thread was not running, as bits (el_max_bits) */
#  pragma omp parallel num_threads(count)
    {
      const long i = omp_get_thread_num(), team = omp_get_num_threads();
      const double cpu0 = busy != NULL ? thread_cpu_seconds() : 0.0;
      fn(ctx, n * i / team, n * (i + 1) / team);
      if (busy != NULL) {
        /* from the loop's start to this thread's end, the time it did not run: its late
         * start, and any time slice it lost while working */
        const double lost = fmax(omp_get_wtime() - start - (thread_cpu_seconds() - cpu0), 0.0);
        uint64_t bits;
        memcpy(&bits, &lost, sizeof(bits));
        el_max_bits(&latest, bits);
      }
    }
    if (busy != NULL) {
      double late;
      memcpy(&late, &latest, sizeof(late));
      el_contention_note(busy, late, start, count);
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
