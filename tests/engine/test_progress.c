/*
 * test_progress.c - bind progress, cancel, and the orderings report.
 *
 * Asserted:
 *  1. a direct linear bind reports every stage in order (topology, operators, ordering,
 *     factorization, basis), fractions in [0, 1], non-decreasing, the last call (basis, 1);
 *     a DEND bind reports the basis stage only as that last call; with detail_start LINEAR
 *     it reports its linear start's bind inside the basis stage (several calls, still in
 *     order and non-decreasing) and says so in ElBindInfo, with the iterative solver too;
 *     the callback gets the user pointer;
 *  2. cancel at every call: for every k, a callback that returns non-zero at its k-th call
 *     makes el_bind return EL_ERR_CANCELLED with a message naming the stage it was in,
 *     *r_bind NULL and (under AddressSanitizer / LeakSanitizer) nothing leaked; this covers
 *     every stage, hard and soft, CHOLMOD and UMFPACK, and the iterative set-up;
 *  3. orderings: a CHOLMOD bind tried AMD and METIS (Debian's CHOLMOD has METIS; a build
 *     without it would try AMD only and fail here), the chosen one has the fewest predicted factor
 *     nonzeros of those tried; a UMFPACK bind reports none; el_ordering_name names them;
 *  4. the ticker (the progress of CHOLMOD's numeric factorization, which reports nothing
 *     itself): in 0.25 s at 10 ms intervals it reports at least 5 times, from a thread other
 *     than the caller's, stage FACTORIZATION, fractions strictly increasing inside the
 *     stage's share and below its 85 %; a callback that cancels at its 3rd call gets no
 *     4th and stop reports the cancel; without a callback nothing starts.
 */
#include "handletest.h"
#include "internal.h"

#include <pthread.h>
#include <stdio.h>
#include <time.h>

typedef struct Log {
  int calls;
  int cancel_at; /* 1-based call to cancel at, 0 never */
  ElBindStage stages[256];
  double fractions[256];
  int bad_user;
} Log;

static int on_progress(void *user, ElBindStage stage, double fraction)
{
  Log *log = user;
  if (log->calls < 256) {
    log->stages[log->calls] = stage;
    log->fractions[log->calls] = fraction;
  }
  log->calls++;
  return log->cancel_at > 0 && log->calls == log->cancel_at;
}

static const char *stage_word[EL_BIND_STAGE_COUNT] = {
    "topology", "operators", "ordering", "factorization", "basis"};

static ElStatus bind_logged(const HtMesh *h, ElParams p, Log *log, ElBind **r_b, ElError *err)
{
  p.progress = on_progress;
  p.progress_user = log;
  const ElMeshInput in = ht_input(h);
  return el_bind(&in, &p, r_b, err);
}

static void check_order(const HtMesh *h, const ElParams *p, int expect_basis, const char *what)
{
  Log log;
  memset(&log, 0, sizeof(log));
  ElBind *b = NULL;
  ElError err;
  TM_STATUS(bind_logged(h, *p, &log, &b, &err), EL_OK);
  TM_CHECK(log.calls >= 8 && log.calls < 256, "%s: %d progress calls", what, log.calls);
  int seen[EL_BIND_STAGE_COUNT] = {0}, basis_calls = 0;
  for (int i = 0; i < log.calls; i++) {
    TM_CHECK(
        log.fractions[i] >= 0.0 && log.fractions[i] <= 1.0, "%s: fraction out of range", what);
    if (i > 0) {
      TM_CHECK(log.stages[i] >= log.stages[i - 1] && log.fractions[i] >= log.fractions[i - 1],
               "%s: call %d goes back (stage %d -> %d, %g -> %g)",
               what,
               i,
               log.stages[i - 1],
               log.stages[i],
               log.fractions[i - 1],
               log.fractions[i]);
    }
    seen[log.stages[i]] = 1;
    basis_calls += log.stages[i] == EL_STAGE_BASIS;
  }
  /* the iterative set-up has no ordering */
  TM_CHECK(seen[0] && seen[1] && (seen[2] || p->solver == EL_SOLVER_ITERATIVE) && seen[3],
           "%s: a stage was not reported",
           what);
  /* with a basis (or a detail mode's linear start): its start (before its first block
   * solve), each further block, its end; without: only the end of the bind */
  TM_CHECK(expect_basis ? basis_calls >= 2 : basis_calls == 1,
           "%s: %d basis-stage calls",
           what,
           basis_calls);
  TM_CHECK(log.stages[log.calls - 1] == EL_STAGE_BASIS, "%s: the last call is not the end", what);
  TM_NEAR(log.fractions[log.calls - 1], 1.0, 0.0);
  ElBindInfo bi;
  el_bind_info(b, &bi);
  TM_CHECK(bi.linear_start ==
               (p->detail != EL_DETAIL_NONE && p->detail_start == EL_DETAIL_START_LINEAR),
           "%s: linear start %d",
           what,
           bi.linear_start);
  printf("%-28s %d progress calls, stages in order, ends at 1\n", what, log.calls);
  el_bind_free(b);
}

static void check_cancel_everywhere(const HtMesh *h, const ElParams *p, const char *what)
{
  Log log;
  memset(&log, 0, sizeof(log));
  ElBind *b = NULL;
  ElError err;
  TM_STATUS(bind_logged(h, *p, &log, &b, &err), EL_OK);
  el_bind_free(b);
  const int total = log.calls;
  int per_stage[EL_BIND_STAGE_COUNT] = {0};
  for (int k = 1; k <= total; k++) {
    Log c;
    memset(&c, 0, sizeof(c));
    c.cancel_at = k;
    b = (ElBind *)&c; /* must be reset to NULL */
    const ElStatus st = bind_logged(h, *p, &c, &b, &err);
    TM_CHECK(st == EL_ERR_CANCELLED && b == NULL,
             "%s: cancel at call %d of %d: %s, handle %p",
             what,
             k,
             total,
             el_status_name(st),
             (void *)b);
    const ElBindStage s = c.stages[k - 1];
    TM_CHECK(strstr(err.message, stage_word[s]) != NULL && err.status == EL_ERR_CANCELLED,
             "%s: cancel in stage %s: message '%s'",
             what,
             stage_word[s],
             err.message);
    TM_CHECK(c.calls == k, "%s: %d calls after cancelling at %d", what, c.calls, k);
    per_stage[s]++;
  }
  printf("%-28s cancelled at each of %d calls (per stage %d %d %d %d %d)\n",
         what,
         total,
         per_stage[0],
         per_stage[1],
         per_stage[2],
         per_stage[3],
         per_stage[4]);
}

static void test_orderings(const HtMesh *h)
{
  ElParams p;
  el_params_default(&p);
  ElBind *b = ht_bind(h, &p, "orderings");
  ElBindInfo bi;
  el_bind_info(b, &bi);
  TM_CHECK(bi.used_cholmod && bi.num_orderings == 2 && bi.orderings_tried[0] == EL_ORDERING_AMD &&
               bi.orderings_tried[1] == EL_ORDERING_METIS,
           "CHOLMOD bind: %d orderings",
           bi.num_orderings);
  double best = bi.ordering_lnz[0];
  int best_ord = bi.orderings_tried[0];
  for (int i = 1; i < bi.num_orderings; i++) {
    if (bi.ordering_lnz[i] < best) {
      best = bi.ordering_lnz[i];
      best_ord = bi.orderings_tried[i];
    }
  }
  TM_CHECK(bi.ordering_chosen == best_ord, "chose %d, smallest %d", bi.ordering_chosen, best_ord);
  printf("orderings:");
  for (int i = 0; i < bi.num_orderings; i++) {
    printf(" %s %.0f", el_ordering_name(bi.orderings_tried[i]), bi.ordering_lnz[i]);
  }
  printf("; chosen %s\n", el_ordering_name(bi.ordering_chosen));
  el_bind_free(b);
  p.laplacian = EL_LAPLACIAN_UMBRELLA; /* unsymmetric: UMFPACK */
  b = ht_bind(h, &p, "orderings UMFPACK");
  el_bind_info(b, &bi);
  TM_CHECK(!bi.used_cholmod && bi.num_orderings == 0, "UMFPACK: %d orderings", bi.num_orderings);
  el_bind_free(b);
  TM_CHECK(strcmp(el_ordering_name(EL_ORDERING_METIS), "METIS") == 0 &&
               strcmp(el_ordering_name(99), "none") == 0,
           "el_ordering_name");
}

typedef struct TickLog {
  int calls, cancel_at, other_thread, wrong_stage;
  double first, last;
  int decreasing;
  pthread_t caller;
} TickLog;

static int on_tick(void *user, ElBindStage stage, double fraction)
{
  TickLog *t = user;
  t->other_thread += !pthread_equal(pthread_self(), t->caller);
  t->wrong_stage += stage != EL_STAGE_FACTORIZATION;
  if (t->calls == 0) {
    t->first = fraction;
  }
  else if (!(fraction > t->last)) {
    t->decreasing++;
  }
  t->last = fraction;
  t->calls++;
  return t->cancel_at > 0 && t->calls == t->cancel_at;
}

static void sleep_seconds(double s)
{
  struct timespec ts = {(time_t)s, (long)((s - (double)(time_t)s) * 1e9)};
  nanosleep(&ts, NULL);
}

static void check_ticker(void)
{
  /* the stage's share of the whole bind: from el_progress itself, at 0 and 1 */
  Log probe = {0};
  ElProgress pp = {on_progress, &probe, 0.0};
  el_progress(&pp, EL_STAGE_FACTORIZATION, 0.0);
  const double lo = probe.fractions[0];
  el_progress(&pp, EL_STAGE_FACTORIZATION, 1.0);
  const double hi = probe.fractions[1];
  TM_CHECK(hi > lo, "the factorization's share of the bind");

  TickLog t = {0};
  t.caller = pthread_self();
  ElProgress p = {on_tick, &t, lo};
  ElProgressTicker ticker;
  TM_CHECK(el_progress_ticker_start(&ticker, &p, EL_STAGE_FACTORIZATION, 0.5, 0.01),
           "ticker did not start");
  sleep_seconds(0.25);
  TM_CHECK(el_progress_ticker_stop(&ticker) == 0, "no cancel was asked");
  TM_CHECK(t.calls >= 5, "%d reports in 0.25 s at 10 ms", t.calls);
  TM_CHECK(t.other_thread == t.calls, "reports from the caller's thread");
  TM_CHECK(t.wrong_stage == 0 && t.decreasing == 0, "stage or order wrong");
  TM_CHECK(t.first > lo && t.last < lo + 0.85 * (hi - lo) && t.last > t.first,
           "fractions %.4f .. %.4f outside (%.4f, %.4f)",
           t.first,
           t.last,
           lo,
           lo + 0.85 * (hi - lo));
  TM_CHECK(p.last == t.last, "the ElProgress keeps the last fraction reported");

  TickLog c = {0};
  c.caller = pthread_self();
  c.cancel_at = 3;
  ElProgress pc = {on_tick, &c, 0.0};
  TM_CHECK(el_progress_ticker_start(&ticker, &pc, EL_STAGE_FACTORIZATION, 0.5, 0.01),
           "ticker did not start");
  sleep_seconds(0.15);
  TM_CHECK(el_progress_ticker_stop(&ticker) != 0, "the cancel was not reported");
  TM_CHECK(c.calls == 3, "%d reports, the 3rd cancelled", c.calls);

  ElProgress none = {NULL, NULL, 0.0};
  TM_CHECK(el_progress_ticker_start(&ticker, &none, EL_STAGE_FACTORIZATION, 1.0, 0.01) == 0 &&
               el_progress_ticker_stop(&ticker) == 0,
           "a ticker without a callback");
  printf("ticker: %d reports in 0.25 s, fractions %.4f .. %.4f of the bind; cancel at the 3rd\n",
         t.calls,
         t.first,
         t.last);
}

int main(void)
{
  check_ticker();
  HtMesh h = ht_mesh(24, 18, 2, 1);
  ElParams p;
  el_params_default(&p);
  check_order(&h, &p, 1, "CHOLMOD hard");
  ElParams d = p;
  d.detail = EL_DETAIL_DEND;
  check_order(&h, &d, 0, "DEND");
  ElParams dl = d;
  dl.detail_start = EL_DETAIL_START_LINEAR;
  check_order(&h, &dl, 1, "DEND, linear start");
  {
    ElParams di = dl;
    di.solver = EL_SOLVER_ITERATIVE;
    check_order(&h, &di, 1, "DEND iterative, linear start");
  }
  check_cancel_everywhere(&h, &p, "CHOLMOD hard");
  p.constraint = EL_CONSTRAINT_SOFT;
  check_cancel_everywhere(&h, &p, "CHOLMOD soft");
  p.laplacian = EL_LAPLACIAN_UMBRELLA;
  check_cancel_everywhere(&h, &p, "UMFPACK soft");
  el_params_default(&p);
  p.solver = EL_SOLVER_ITERATIVE;
  check_cancel_everywhere(&h, &p, "GMRES");
  check_cancel_everywhere(&h, &d, "DEND");
  check_cancel_everywhere(&h, &dl, "DEND, linear start");
  test_orderings(&h);
  ht_free(&h);
  printf("test_progress: all checks passed\n");
  return 0;
}
