/*
 * realtime.c - `elastica_bench --realtime`: the affine fast path against the general path
 * and against a plain memory copy of the same bytes, on the bars of bench.c (bar-100k and
 * bar-1M: same slabs, bending energy, cotan Laplacian, hard constraints, the handle twisted
 * about z). One run; times are medians of --reps repetitions (the general path: of
 * min(reps, 3)); there is no pass/fail. Per case it reports:
 *   - the bind and its stages (from the progress callback), the longest wait between two
 *     progress calls outside the factorization (how long a cancel can take), the peak
 *     resident memory after the bind, the orderings tried with their predicted factor
 *     nonzeros and the one chosen, the basis memory;
 *   - fast: el_deform_handles with the constrained inputs at rest (the affine basis);
 *   - general: el_deform_handles with one fixed input moved (a prefactored solve);
 *   - memcpy: copying basis + rest + output bytes (the data the fast path streams), the
 *     physical floor of the fast path;
 *   - the ratios fast / memcpy and general / fast, and the fast path's largest distance to
 *     el_deform of the same targets, relative to the bounding-box diagonal.
 */
#include <float.h>
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>

#include "elastica.h"
#include "meshgen.h"
#include "meshio.h"
#include "select.h"
#include "transform.h"

int bench_realtime_main(int argc, char **argv);

static const char *stage_word[EL_BIND_STAGE_COUNT] = {
    "topology", "operators", "ordering", "factorization", "basis"};

static int rt_cmp(const void *a, const void *b)
{
  const double x = *(const double *)a, y = *(const double *)b;
  return x < y ? -1 : (x > y ? 1 : 0);
}

static double rt_median(double *v, int n)
{
  qsort(v, (size_t)n, sizeof(double), rt_cmp);
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

typedef struct StageClock {
  double t0;
  double start[EL_BIND_STAGE_COUNT + 1];
  int last;
  double prev_t;      /* time of the previous call */
  int prev_stage;     /* its stage (-1 before the first) */
  double max_wait;    /* longest time between two calls, factorization excluded */
  int max_wait_stage; /* the stage that ran then */
} StageClock;

static int rt_progress(void *user, ElBindStage stage, double fraction)
{
  StageClock *c = user;
  const double t = el_now_seconds();
  while (c->last < (int)stage) {
    c->last++;
    c->start[c->last] = t;
  }
  /* the wait since the previous call is spent in the previous call's stage; a cancel
   * there takes effect at this call */
  const int ran = c->prev_stage < 0 ? (int)stage : c->prev_stage;
  const double wait = t - (c->prev_stage < 0 ? c->t0 : c->prev_t);
  if (ran != EL_STAGE_FACTORIZATION && wait > c->max_wait) {
    c->max_wait = wait;
    c->max_wait_stage = ran;
  }
  c->prev_t = t;
  c->prev_stage = (int)stage;
  (void)fraction;
  return 0;
}

typedef struct RtResult {
  int ok;
  char msg[256];
  int nv, handles;
  double bind_s, stage_s[EL_BIND_STAGE_COUNT];
  double max_wait;    /* longest wait between progress calls outside the factorization */
  int max_wait_stage; /* in this stage */
  double rss_mb;      /* peak resident memory after the bind (of the whole run so far) */
  ElBindInfo bi;
  double fast_s, fast1_s, general_s, memcpy_s, memcpy_mb, max_rel;
  int threads;
} RtResult;

/* reps + 1 frames of the twist (the first a warm-up) from the input co through
 * el_deform_handles, which must take `path`; *r_median: the median time. M4: the last map. */
static int rt_frames(ElBind *b,
                     const float *co,
                     const CliTransform *tr,
                     const double centroid[3],
                     int reps,
                     ElDeformPath path,
                     double M4[16],
                     float *out,
                     double *times,
                     double *r_median,
                     char msg[256])
{
  ElError e;
  ElDeformInfo info;
  for (int k = -1; k < reps; k++) {
    cli_transform_matrix(tr, centroid, (k + 2.0) / (reps + 1.0), M4);
    const double ts = el_now_seconds();
    const ElStatus st = el_deform_handles(b, co, M4, out, &info, &e);
    if (k >= 0) {
      times[k] = el_now_seconds() - ts;
    }
    if (st != EL_OK || info.path != path) {
      snprintf(msg,
               256,
               "%s path: %s %.200s",
               path == EL_PATH_FAST ? "fast" : "general",
               el_status_name(st),
               e.message);
      return 1;
    }
  }
  *r_median = rt_median(times, reps);
  return 0;
}

static void rt_case(long verts, int reps, RtResult *r)
{
  memset(r, 0, sizeof(*r));
  char err[256];
  CliMesh m;
  if (cli_gen_bar_verts(&m, verts, err, sizeof(err))) {
    snprintf(r->msg, sizeof(r->msg), "generate: %.200s", err);
    return;
  }
  const int nv = m.num_verts;
  const size_t n3 = 3 * (size_t)nv;
  r->nv = nv;
  r->handles = 1;
  r->threads = omp_get_max_threads();
  unsigned char *fx = calloc((size_t)nv, 1), *hd = calloc((size_t)nv, 1),
                *roles = malloc((size_t)nv);
  float *co = malloc(sizeof(float) * n3), *moved = malloc(sizeof(float) * n3);
  float *out = malloc(sizeof(float) * n3);
  double *targets = malloc(sizeof(double) * n3), *ref = malloc(sizeof(double) * n3);
  double *times = malloc(sizeof(double) * (size_t)reps);
  ElBind *b = NULL;
  unsigned char *src = NULL, *dst = NULL;
  if (!fx || !hd || !roles || !co || !moved || !out || !targets || !ref || !times) {
    snprintf(r->msg, sizeof(r->msg), "out of memory");
    goto done;
  }
  cli_select_slab(m.co, nv, CLI_BAR_FIXED_SLAB, fx, err, sizeof(err));
  cli_select_slab(m.co, nv, CLI_BAR_HANDLE_SLAB, hd, err, sizeof(err));
  if (cli_roles_from_marks(nv, fx, hd, roles, err, sizeof(err))) {
    snprintf(r->msg, sizeof(r->msg), "%.200s", err);
    goto done;
  }
  double c[3] = {0, 0, 0}, lo[3] = {DBL_MAX, DBL_MAX, DBL_MAX},
         hi[3] = {-DBL_MAX, -DBL_MAX, -DBL_MAX};
  int nh = 0, first_fixed = -1;
  for (int i = 0; i < nv; i++) {
    for (int k = 0; k < 3; k++) {
      lo[k] = fmin(lo[k], m.co[3 * (size_t)i + k]);
      hi[k] = fmax(hi[k], m.co[3 * (size_t)i + k]);
    }
    if (roles[i] == EL_ROLE_HANDLE) {
      nh++;
      for (int k = 0; k < 3; k++) {
        c[k] += m.co[3 * (size_t)i + k];
      }
    }
    if (roles[i] == EL_ROLE_FIXED && first_fixed < 0) {
      first_fixed = i;
    }
  }
  const double diag = sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                           (hi[2] - lo[2]) * (hi[2] - lo[2]));
  for (int k = 0; k < 3; k++) {
    c[k] /= nh;
  }
  for (size_t i = 0; i < n3; i++) {
    co[i] = moved[i] = (float)m.co[i];
  }
  moved[3 * (size_t)first_fixed] += 0.01f; /* an upstream modifier moved a fixed vertex */

  ElMeshInput in = {nv, m.co, m.num_tris, m.tris, roles, NULL, NULL, 0};
  ElParams p;
  el_params_default(&p); /* cotan, bending, hard, direct */
  StageClock clock;
  memset(&clock, 0, sizeof(clock));
  clock.last = -1;
  clock.prev_stage = -1;
  p.progress = rt_progress;
  p.progress_user = &clock;
  ElError e;
  fprintf(stderr, "bench --realtime: %d vertices: bind\n", nv);
  const double t0 = el_now_seconds();
  clock.t0 = t0;
  ElStatus st = el_bind(&in, &p, &b, &e);
  const double t1 = el_now_seconds();
  r->bind_s = t1 - t0;
  if (st != EL_OK) {
    snprintf(r->msg, sizeof(r->msg), "bind: %s: %.200s", el_status_name(st), e.message);
    goto done;
  }
  clock.start[EL_BIND_STAGE_COUNT] = t1;
  r->max_wait = clock.max_wait;
  r->max_wait_stage = clock.max_wait_stage;
  struct rusage ru;
  getrusage(RUSAGE_SELF, &ru);
  r->rss_mb = (double)ru.ru_maxrss / 1024.0;
  for (int s = 0; s < EL_BIND_STAGE_COUNT; s++) {
    r->stage_s[s] = clock.start[s + 1] - clock.start[s];
  }
  el_bind_info(b, &r->bi);

  CliTransform tr;
  cli_transform_init(&tr);
  tr.has_rotation = 1;
  tr.degrees = 90.0;
  cli_parse_axis("z", tr.axis);
  double M4[16];
  /* fast path, a different frame each repetition; then the same on one thread */
  fprintf(stderr, "bench --realtime: %d vertices: fast path x %d\n", nv, reps);
  if (rt_frames(b, co, &tr, c, reps, EL_PATH_FAST, M4, out, times, &r->fast_s, r->msg)) {
    goto done;
  }
  el_bind_set_threads(b, 1);
  if (rt_frames(b, co, &tr, c, reps, EL_PATH_FAST, M4, out, times, &r->fast1_s, r->msg)) {
    goto done;
  }
  el_bind_set_threads(b, 0);
  /* accuracy of the last frame against el_deform of the same targets */
  memcpy(targets, m.co, sizeof(double) * n3);
  for (int i = 0; i < nv; i++) {
    if (roles[i] == EL_ROLE_HANDLE) {
      cli_apply_matrix(M4, m.co + 3 * (size_t)i, targets + 3 * (size_t)i);
    }
  }
  if (el_deform(b, targets, ref, NULL, &e) != EL_OK) {
    snprintf(r->msg, sizeof(r->msg), "el_deform: %.200s", e.message);
    goto done;
  }
  for (size_t i = 0; i < n3; i++) {
    r->max_rel = fmax(r->max_rel, fabs((double)out[i] - ref[i]) / diag);
  }
  /* general path */
  const int greps = reps < 3 ? reps : 3;
  fprintf(stderr, "bench --realtime: %d vertices: general path x %d\n", nv, greps);
  double M4g[16];
  if (rt_frames(
          b, moved, &tr, c, greps, EL_PATH_GENERAL, M4g, out, times, &r->general_s, r->msg)) {
    goto done;
  }
  /* memcpy of the bytes the fast path streams: basis + rest + output */
  const size_t bytes = (size_t)nv * (16 * (size_t)r->handles + 12 + 12);
  r->memcpy_mb = (double)bytes / 1e6;
  src = malloc(bytes);
  dst = malloc(bytes);
  if (!src || !dst) {
    snprintf(r->msg, sizeof(r->msg), "out of memory for the copy");
    goto done;
  }
  memset(src, 1, bytes);
  memset(dst, 0, bytes);
  for (int k = -1; k < reps; k++) {
    const double ts = el_now_seconds();
    memcpy(dst, src, bytes);
    if (k >= 0) {
      times[k] = el_now_seconds() - ts;
    }
    src[(size_t)k % bytes] ^= dst[bytes / 2]; /* keep the copy observable */
  }
  r->memcpy_s = rt_median(times, reps);
  r->ok = 1;
done:
  el_bind_free(b);
  cli_mesh_free(&m);
  free(fx);
  free(hd);
  free(roles);
  free(co);
  free(moved);
  free(out);
  free(targets);
  free(ref);
  free(times);
  free(src);
  free(dst);
}

int bench_realtime_main(int argc, char **argv)
{
  int reps = 15, big = 1;
  for (int i = 1; i < argc; i++) {
    if (!strcmp(argv[i], "--reps") && i + 1 < argc) {
      reps = atoi(argv[++i]);
    }
    else if (!strcmp(argv[i], "--no-big")) {
      big = 0;
    }
  }
  if (reps < 1 || reps > 1000) {
    fprintf(stderr, "elastica_bench --realtime: --reps must be from 1 to 1000\n");
    return 2;
  }
  const long sizes[2] = {100000, 1000000};
  const char *names[2] = {"bar-100k", "bar-1M"};
  RtResult res[2];
  const int ncases = big ? 2 : 1;
  for (int c = 0; c < ncases; c++) {
    rt_case(sizes[c], reps, &res[c]);
    if (!res[c].ok) {
      fprintf(stderr, "bench --realtime: %s failed: %s\n", names[c], res[c].msg);
    }
  }
  printf("## elastica_bench --realtime (one run, medians of %d; general path of %d)\n\n",
         reps,
         reps < 3 ? reps : 3);
  printf("Bending, cotan, hard, 1 handle twisted 90 degrees about z. Times in ms.\n\n");
  printf(
      "| case | vertices | threads | bind (s) | topology / operators / ordering / "
      "factorization / basis (s) | longest wait between progress calls, factorization "
      "excluded (s) | bind peak RSS (MB) | orderings tried (factor nnz, time) -> chosen | basis "
      "(MB) | "
      "fast | fast, 1 thread | general | memcpy (MB) | memcpy | fast / memcpy | general / fast | "
      "fast vs "
      "el_deform / diag |\n");
  printf("|---|---:|---:|---:|---|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  for (int c = 0; c < ncases; c++) {
    const RtResult *r = &res[c];
    if (!r->ok) {
      printf("| %s | %d | failed: %s |||||||||||||\n", names[c], r->nv, r->msg);
      continue;
    }
    char ord[160] = "";
    for (int i = 0; i < r->bi.num_orderings; i++) {
      char one[48];
      snprintf(one,
               sizeof(one),
               "%s%s %.3gM %.1fs",
               i ? ", " : "",
               el_ordering_name(r->bi.orderings_tried[i]),
               r->bi.ordering_lnz[i] / 1e6,
               r->bi.ordering_seconds[i]);
      strncat(ord, one, sizeof(ord) - strlen(ord) - 1);
    }
    printf(
        "| %s | %d | %d | %.2f | %.2f / %.2f / %.2f / %.2f / %.2f | %.2f (%s) | %.0f | %s -> %s | "
        "%.1f | %.3f | "
        "%.3f | %.1f | %.1f | %.3f | %.2f | %.0f | %.1e |\n",
        names[c],
        r->nv,
        r->threads,
        r->bind_s,
        r->stage_s[0],
        r->stage_s[1],
        r->stage_s[2],
        r->stage_s[3],
        r->stage_s[4],
        r->max_wait,
        stage_word[r->max_wait_stage],
        r->rss_mb,
        ord,
        el_ordering_name(r->bi.ordering_chosen),
        (double)r->bi.basis_bytes / 1e6,
        1e3 * r->fast_s,
        1e3 * r->fast1_s,
        1e3 * r->general_s,
        r->memcpy_mb,
        1e3 * r->memcpy_s,
        r->fast_s / r->memcpy_s,
        r->general_s / r->fast_s,
        r->max_rel);
  }
  return 0;
}
