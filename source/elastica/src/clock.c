/*
 * clock.c - the engine's clocks: the monotonic wall clock (ElBindInfo and ElDeformInfo
 * timings, the busy-machine measure of contention.c) and the calling thread's CPU time (the
 * same measure). Both are NaN if the clock cannot be read.
 */
#define _POSIX_C_SOURCE 199309L
#include "solver.h"

#include <math.h>
#include <time.h>

static double clock_seconds(clockid_t id)
{
  struct timespec ts;
  if (clock_gettime(id, &ts) != 0) {
    return NAN;
  }
  return (double)ts.tv_sec + 1.0e-9 * (double)ts.tv_nsec;
}

double el_now_seconds(void)
{
  return clock_seconds(CLOCK_MONOTONIC);
}

double el_thread_cpu_seconds(void)
{
  return clock_seconds(CLOCK_THREAD_CPUTIME_ID);
}
