/*
 * test_contention.c - threads.c's busy-machine back-off: the parallel loops of a handle use
 * fewer threads when their workers start or run late, and the results do not change.
 *
 *  1. The rule (el_contention_note, el_contention_team), on given times: prompt loops never
 *     reduce the threads; EL_LATE_STRIKES late loops within EL_LATE_WINDOW halve them (two to
 *     one; eight to four, then two, then one while still late, never fewer), for
 *     EL_LATE_BACKOFF seconds from the loop that made the count, and the window starts
 *     afresh; late loops further apart than the window, or than EL_LATE_BACKOFF in time, do
 *     not; a loop at most EL_LATE_START late, or whose loss is NaN (a clock failed), is
 *     prompt.
 *  2. el_parallel_range_weighted with a handle's state: a loop whose worker sleeps 10 ms (it
 *     does not run: its CPU time stays small while the loop's wall time grows, as when another
 *     thread holds its core) counts as late, and after EL_LATE_STRIKES such loops the next
 *     loop runs as one call [0, n) on the calling thread; a state without back-off splits.
 *     OpenMP is set to two threads, so the loops split on any machine.
 *  3. A handle (ARAP on the detail bar, every loop split: parallel_min 0, no busy-machine
 *     state) deforms to the same bits with its loops reduced to one thread, and a deform on
 *     one thread notes no loop.
 */
#include "bindtest.h"
#include "solver.h"
#include "testmesh.h"

#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

/* k late loops of `team` threads at `now`; the last one's el_contention_note. */
static int late_loops(ElContention *c, int k, double now, int team)
{
  int reduced = 0;
  for (int q = 0; q < k; q++) {
    reduced = el_contention_note(c, 2.0 * EL_LATE_START, now, team);
  }
  return reduced;
}

static void test_rule(void)
{
  ElContention c;
  memset(&c, 0, sizeof(c));
  double now = 100.0;
  for (int k = 0; k < 1000; k++, now += 1e-3) {
    TM_CHECK(!el_contention_note(&c, 0.5 * EL_LATE_START, now, 2), "a prompt loop at %d", k);
    TM_CHECK(el_contention_team(&c, now, 2) == 2, "reduced after prompt loops at %d", k);
  }
  /* exactly EL_LATE_START is prompt */
  TM_CHECK(!el_contention_note(&c, EL_LATE_START, now, 2), "a loop EL_LATE_START late is late");
  TM_CHECK(!el_contention_note(&c, EL_LATE_START, now, 2), "a loop EL_LATE_START late is late");
  /* late loops EL_LATE_WINDOW apart: never two in one window */
  for (int k = 0; k < 20; k++) {
    TM_CHECK(!el_contention_note(&c, 10.0 * EL_LATE_START, now, 2), "late loop %d", k);
    for (int q = 0; q < EL_LATE_WINDOW - 1; q++) {
      TM_CHECK(!el_contention_note(&c, 0.0, now, 2), "prompt loop %d.%d", k, q);
    }
  }
  TM_CHECK(c.spells == 0, "%ld spells without contention", c.spells);
  /* EL_LATE_STRIKES late loops within the window, but the last more than EL_LATE_BACKOFF
   * after the others */
  TM_CHECK(!late_loops(&c, EL_LATE_STRIKES - 1, now, 2), "old strikes");
  now += 1.5 * EL_LATE_BACKOFF;
  TM_CHECK(!late_loops(&c, EL_LATE_STRIKES - 1, now, 2),
           "strikes long after the last loop counted the old ones");
  /* a clock that failed (NaN) is prompt */
  TM_CHECK(!el_contention_note(&c, NAN, now, 2), "a NaN loss counted late");
  now += 2.0 * EL_LATE_BACKOFF; /* the strikes above are old from here on */
  /* EL_LATE_STRIKES late loops within the window (the first at its far end): two threads
   * become one */
  for (int q = 0; q < EL_LATE_WINDOW - 1; q++) {
    const double late = q < EL_LATE_STRIKES - 1 ? 2.0 * EL_LATE_START : 0.0;
    TM_CHECK(!el_contention_note(&c, late, now, 2), "loop %d of the window", q);
  }
  TM_CHECK(el_contention_note(&c, 3.0 * EL_LATE_START, now, 2), "the last strike in the window");
  TM_CHECK(c.spells == 1 && c.late_mask == 0, "spells %ld, mask %#x", c.spells, c.late_mask);
  TM_CHECK(el_contention_team(&c, now, 2) == 1, "two threads at the strike");
  TM_CHECK(el_contention_team(&c, now + 0.999 * EL_LATE_BACKOFF, 2) == 1,
           "two threads within the back-off");
  TM_CHECK(el_contention_team(&c, now + EL_LATE_BACKOFF, 2) == 2, "one thread after the back-off");
  /* the window started afresh: EL_LATE_STRIKES - 1 late loops are not enough */
  TM_CHECK(!late_loops(&c, EL_LATE_STRIKES - 1, now + 2.0, 2), "strikes after a spell");
  TM_CHECK(late_loops(&c, 1, now + 2.0, 2), "the last strike after a spell");
  TM_CHECK(c.spells == 2, "spells %ld", c.spells);
  /* eight threads: halved, and halved again while still late; never below one */
  memset(&c, 0, sizeof(c));
  const int teams[] = {8, 4, 2, 1};
  for (int s = 0; s < 3; s++) {
    const int team = el_contention_team(&c, now, 8);
    TM_CHECK(team == teams[s], "spell %d: %d threads, %d expected", s, team, teams[s]);
    TM_CHECK(late_loops(&c, EL_LATE_STRIKES, now, team), "strikes of spell %d", s);
    TM_CHECK(el_contention_team(&c, now, 8) == teams[s + 1],
             "after spell %d: %d threads",
             s,
             el_contention_team(&c, now, 8));
  }
  TM_CHECK(el_contention_team(&c, now, 1) == 1, "one thread of one");
  TM_CHECK(el_contention_team(&c, now + 2.0 * EL_LATE_BACKOFF, 8) == 8, "all after it");
  printf("rule: prompt loops, isolated late loops, %d late in %d halve the threads for %g s: ok\n",
         EL_LATE_STRIKES,
         EL_LATE_WINDOW,
         EL_LATE_BACKOFF);
}

typedef struct Probe {
  int calls;     /* calls of probe_range (atomic) */
  long lo0, hi0; /* the range of the last call on thread 0 */
  int sleepy;    /* workers (thread > 0) sleep 10 ms */
} Probe;

static void probe_range(void *ctx, long lo, long hi)
{
  Probe *p = ctx;
  __atomic_add_fetch(&p->calls, 1, __ATOMIC_RELAXED);
  if (omp_get_thread_num() == 0) {
    p->lo0 = lo;
    p->hi0 = hi;
  }
  else if (p->sleepy) {
    const struct timespec ts = {0, 10000000};
    nanosleep(&ts, NULL);
  }
}

static void test_loops(void)
{
  ElContention c;
  memset(&c, 0, sizeof(c));
  ElThreads t;
  el_threads_init(&t);
  t.parallel_min = 0;
  t.contention = &c;
  const long n = 1000;
  Probe p = {0, -1, -1, 0};
  el_parallel_range_weighted(&t, n, 1, probe_range, &p);
  TM_CHECK(p.calls == 2 && p.lo0 == 0 && p.hi0 == n / 2,
           "a prompt loop splits: %d calls, thread 0 [%ld, %ld)",
           p.calls,
           p.lo0,
           p.hi0);
  /* (whether that loop was prompt depends on the machine's load: the state starts afresh) */
  memset(&c, 0, sizeof(c));
  p.sleepy = 1;
  for (int k = 0; k < EL_LATE_STRIKES; k++) {
    p.calls = 0;
    el_parallel_range_weighted(&t, n, 1, probe_range, &p);
    TM_CHECK(p.calls == 2, "loop %d with a sleeping worker: %d calls", k, p.calls);
  }
  TM_CHECK(
      c.spells == 1, "%d loops with a sleeping worker: %ld spells", EL_LATE_STRIKES, c.spells);
  p.calls = 0;
  el_parallel_range_weighted(&t, n, 1, probe_range, &p);
  TM_CHECK(p.calls == 1 && p.lo0 == 0 && p.hi0 == n,
           "after the strikes: %d calls, [%ld, %ld) (one call [0, %ld) expected)",
           p.calls,
           p.lo0,
           p.hi0,
           n);
  /* without a state the same loops always split */
  t.contention = NULL;
  for (int k = 0; k < 2 * EL_LATE_STRIKES; k++) {
    p.calls = 0;
    el_parallel_range_weighted(&t, n, 1, probe_range, &p);
    TM_CHECK(p.calls == 2, "no state, loop %d: %d calls", k, p.calls);
  }
  printf("loops: a worker that does not run counts as late, then one thread: ok\n");
}

static void test_same_bits(void)
{
  TmMesh m = bt_detail_bar(0.0);
  const size_t n3 = 3 * (size_t)m.num_verts;
  const double center[3] = {4.0, 0.25, 0.25}, axis[3] = {0.0, 1.0, 0.0};
  double *targets = bt_targets_rotated(&m, center, axis, M_PI / 2.0, NULL);
  double *split = bt_doubles(n3), *serial = bt_doubles(n3);
  ElParams p;
  el_params_default(&p);
  p.detail = EL_DETAIL_ARAP;
  p.detail_iterations = 20;
  ElBind *b = bt_bind(&m, &p, "ARAP bar");
  TM_CHECK(b->threads.contention == &b->contention, "the handle's loops have no state");
  b->threads.parallel_min = 0;
  /* split whatever the machine's load: no state */
  b->threads.contention = NULL;
  bt_deform(b, targets, split, NULL, "split");
  el_bind_reset_warm_start(b);
  b->threads.contention = &b->contention;
  b->contention.reduced_until = INFINITY;
  b->contention.team = 1;
  b->contention.late_mask = 1u;
  bt_deform(b, targets, serial, NULL, "one thread");
  TM_CHECK(b->contention.late_mask == 1u,
           "a deform on one thread noted loops (mask %#x)",
           b->contention.late_mask);
  TM_CHECK(memcmp(split, serial, sizeof(double) * n3) == 0,
           "one thread differs from the split by %.3g",
           bt_max_diff(split, serial, m.num_verts));
  printf("handle: ARAP on one thread gives the split's bits: ok\n");
  el_bind_free(b);
  free(split);
  free(serial);
  free(targets);
  tm_free(&m);
}

int main(void)
{
  omp_set_num_threads(2); /* the loops split on any machine */
  test_rule();
  test_loops();
  test_same_bits();
  printf("test_contention: all passed\n");
  return 0;
}
