/*
 * test_realtime.c - the per-frame path with threads on: deterministic and allocation-free.
 *
 * Mesh: the handle grid of handletest.h at 140 x 110 = 15400 vertices, 2 handles; each
 * handle's thresholds for a parallel loop (ElThreads.parallel_min, EL_PARALLEL_MIN = 262144
 * iterations by default, and combine_min, EL_COMBINE_PARALLEL_MIN: the fast path's
 * combination, never split by default) are lowered to 1024 so that every per-vertex loop
 * really runs split over the threads.
 * Asserted:
 *  1. determinism (the render-farm issue): bind and deform under OpenMP 1 and 2 threads
 *     and OpenBLAS 1 and 2 threads (set by this test as a caller would, through
 *     openblas_set_num_threads when the BLAS is OpenBLAS): the fast path (el_deform_affine)
 *     and the general path (el_deform_handles with a moved fixed input) give bitwise
 *     identical positions in all four settings, and the engine restores the caller's
 *     OpenBLAS and OpenMP thread counts after bind and deform;
 *  2. no allocation with 2 threads: after one warm-up deform of each kind (libgomp starts
 *     its threads then), 4 rounds of el_deform_affine, el_deform_handles on both paths,
 *     el_deform_float and el_bind_inputs_at_rest make 0 allocator calls in the process
 *     (alloccount.h; a bind must count > 20, proving the counter is live), and the
 *     handle's cholmod_common counters do not move. Skipped under AddressSanitizer (it
 *     owns malloc), where only 1. runs.
 */
#define _GNU_SOURCE
#include "alloccount.h"
#include "handletest.h"
#include "solver.h"

#include <dlfcn.h>
#include <omp.h>
#include <stdio.h>

typedef struct Blas {
  void (*set)(int);
  int (*get)(void);
} Blas;

static Blas blas_controls(void)
{
  Blas b;
  b.set = (void (*)(int))dlsym(RTLD_DEFAULT, "openblas_set_num_threads");
  b.get = (int (*)(void))dlsym(RTLD_DEFAULT, "openblas_get_num_threads");
  if (b.set == NULL || b.get == NULL) {
    b.set = NULL;
    b.get = NULL;
  }
  return b;
}

typedef struct Frame {
  float *fast, *general;
} Frame;

static void run_setting(
    const HtMesh *h, int omp_threads, int blas_threads, const Blas *bl, Frame *r)
{
  omp_set_num_threads(omp_threads);
  if (bl->set) {
    bl->set(blas_threads);
  }
  ElParams p;
  el_params_default(&p);
  ElBind *b = ht_bind(h, &p, "determinism");
  b->threads.parallel_min = 1024;
  b->threads.combine_min = 1024;
  const size_t n3 = 3 * (size_t)h->m.num_verts;
  float *co = ht_floats(n3);
  for (size_t i = 0; i < n3; i++) {
    co[i] = (float)h->m.co[i];
  }
  double M[24];
  ht_affine_all(2, 0.8, M);
  ElError err;
  ElDeformInfo info;
  TM_STATUS(el_deform_affine(b, M, r->fast, &info, &err), EL_OK);
  co[0] += 0.02f; /* vertex 0 is FIXED: the general path */
  TM_STATUS(el_deform_handles(b, co, M, r->general, &info, &err), EL_OK);
  TM_CHECK(info.path == EL_PATH_GENERAL, "expected the general path");
  TM_CHECK(omp_get_max_threads() == omp_threads,
           "OpenMP threads not restored: %d, set %d",
           omp_get_max_threads(),
           omp_threads);
  TM_CHECK(bl->get == NULL || bl->get() == blas_threads,
           "OpenBLAS threads not restored: %d, set %d",
           bl->get ? bl->get() : 0,
           blas_threads);
  el_bind_free(b);
  free(co);
}

static void test_determinism(const HtMesh *h)
{
  const Blas bl = blas_controls();
  const size_t n3 = 3 * (size_t)h->m.num_verts;
  const int settings[4][2] = {{1, 1}, {2, 1}, {1, 2}, {2, 2}};
  Frame ref = {ht_floats(n3), ht_floats(n3)};
  Frame cur = {ht_floats(n3), ht_floats(n3)};
  run_setting(h, 1, 1, &bl, &ref);
  for (int s = 1; s < 4; s++) {
    run_setting(h, settings[s][0], settings[s][1], &bl, &cur);
    TM_CHECK(memcmp(ref.fast, cur.fast, sizeof(float) * n3) == 0,
             "fast path: OpenMP %d / BLAS %d threads differ from 1 / 1",
             settings[s][0],
             settings[s][1]);
    TM_CHECK(memcmp(ref.general, cur.general, sizeof(float) * n3) == 0,
             "general path: OpenMP %d / BLAS %d threads differ from 1 / 1",
             settings[s][0],
             settings[s][1]);
  }
  printf(
      "determinism: fast and general paths bitwise equal with OpenMP 1/2 x BLAS 1/2 "
      "threads (%s)\n",
      bl.set ? "OpenBLAS controls found" : "BLAS is not OpenBLAS: only OpenMP varied");
  free(ref.fast);
  free(ref.general);
  free(cur.fast);
  free(cur.general);
}

static void test_no_alloc(const HtMesh *h)
{
#if AC_COUNT_MALLOC
  omp_set_num_threads(2);
  ElParams p;
  el_params_default(&p);
  const ElMeshInput in = ht_input(h);
  ElBind *b = NULL;
  ac_start();
  TM_STATUS(el_bind(&in, &p, &b, NULL), EL_OK);
  const long bind_calls = ac_stop();
  b->threads.parallel_min = 1024;
  b->threads.combine_min = 1024;
  const char *preload = getenv("LD_PRELOAD");
  if (bind_calls <= 20) {
    TM_CHECK(preload != NULL && strstr(preload, "vgpreload") != NULL,
             "the allocation counter does not work: %ld calls in el_bind",
             bind_calls);
    printf("no allocation: not counted (valgrind replaces malloc)\n");
    el_bind_free(b);
    return;
  }
  const size_t n3 = 3 * (size_t)h->m.num_verts;
  float *co = ht_floats(n3), *moved = ht_floats(n3), *out = ht_floats(n3);
  for (size_t i = 0; i < n3; i++) {
    co[i] = moved[i] = (float)h->m.co[i];
  }
  moved[0] += 0.02f;
  double M[24];
  ElError err;
  ElDeformInfo info;
  ht_affine_all(2, 0.3, M);
  TM_STATUS(el_deform_handles(b, co, M, out, &info, &err), EL_OK);    /* warm-up */
  TM_STATUS(el_deform_handles(b, moved, M, out, &info, &err), EL_OK); /* warm-up */
  const size_t count0 = b->cc.malloc_count, inuse0 = b->cc.memory_inuse,
               peak0 = b->cc.memory_usage;
  int ok = 1, paths = 0;
  ac_start();
  for (int k = 0; k < 4 && ok; k++) {
    ht_affine_all(2, 0.2 * (k + 1), M);
    ok = el_deform_affine(b, M, out, &info, &err) == EL_OK;
    ok = ok && el_deform_handles(b, co, M, out, &info, &err) == EL_OK;
    paths += info.path == EL_PATH_FAST;
    ok = ok && el_deform_handles(b, moved, M, out, &info, &err) == EL_OK;
    paths += info.path == EL_PATH_GENERAL;
    ok = ok && el_deform_float(b, moved, out, &info, &err) == EL_OK;
    ok = ok && el_bind_inputs_at_rest(b, co) == 1 && el_bind_inputs_at_rest(b, moved) == 0;
  }
  const long calls = ac_stop();
  TM_CHECK(ok && paths == 8, "deform failed or took the wrong path: %s", err.message);
  TM_CHECK(calls == 0, "%ld allocator calls in 16 deforms with 2 threads", calls);
  TM_CHECK(b->cc.malloc_count == count0 && b->cc.memory_inuse == inuse0 &&
               b->cc.memory_usage == peak0,
           "CHOLMOD allocated during a deform");
  printf(
      "no allocation: 16 deforms (fast and general) with %d OpenMP threads, %ld calls "
      "(bind: %ld)\n",
      omp_get_max_threads(),
      calls,
      bind_calls);
  el_bind_free(b);
  free(co);
  free(moved);
  free(out);
#else
  (void)h;
  printf("no allocation: not counted (AddressSanitizer owns malloc)\n");
#endif
}

int main(void)
{
  HtMesh h = ht_mesh(140, 110, 2, 0);
  test_determinism(&h);
  test_no_alloc(&h);
  ht_free(&h);
  printf("test_realtime: all checks passed\n");
  return 0;
}
