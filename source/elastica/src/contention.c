/*
 * contention.c - a handle's parallel loops on a busy machine (ElContention, solver.h).
 *
 * A parallel loop waits at its end for its slowest thread. When another program, or another
 * thread of the caller (Blender evaluating a second object), holds a core, the loop's worker
 * on that core runs only when the scheduler gives it a time slice, and every loop of an
 * iteration then waits milliseconds for it: with one busy process beside it on 2 cores, an
 * ARAP iteration of a 17k-vertex mesh took 8.7-9.3 ms on two threads against about 3 on one.
 * So each thread of a split loop (el_parallel_range_weighted, threads.c) measures the time it
 * was not running, from the loop's start to its own end less its CPU time (a late start and
 * any time slice lost while working), and the longest counts as late above EL_LATE_START.
 * After EL_LATE_STRIKES late loops among the last EL_LATE_WINDOW, all within EL_LATE_BACKOFF
 * seconds, the handle's loops use half as many threads (on 2 cores the calling thread alone,
 * whose workers then go to sleep instead of spinning against the other work) for
 * EL_LATE_BACKOFF seconds, and halve again if they are still late; after that they try all
 * of them again. The split never changes a result, so neither does this. A new team size
 * makes libgomp build a team of that size (an allocation inside OpenMP) once a spell, not a
 * frame. bench/README.md has the measurements; test_contention the checks.
 */
#include "solver.h"

int el_contention_team(const ElContention *c, double now, int count)
{
  return now < c->reduced_until && c->team < count ? c->team : count;
}

int el_contention_note(ElContention *c, double late, double now, int team)
{
  const unsigned window = (1u << EL_LATE_WINDOW) - 1u;
  /* loops noted more than EL_LATE_BACKOFF ago say nothing about now */
  const unsigned recent = now - c->last_note <= EL_LATE_BACKOFF ? c->late_mask : 0u;
  c->last_note = now;
  c->late_mask = ((recent << 1) | (late > EL_LATE_START ? 1u : 0u)) & window;
  if (__builtin_popcount(c->late_mask) < EL_LATE_STRIKES) {
    return 0;
  }
  c->reduced_until = now + EL_LATE_BACKOFF;
  c->team = team / 2 > 1 ? team / 2 : 1;
  c->late_mask = 0;
  c->spells++;
  return 1;
}
