/*
 * test_concurrency.c - handles used from several threads at once, as Blender's depsgraph
 * evaluates the modifiers of different objects on different threads: the engine keeps no
 * state outside its handles, so each handle's results are the same bits as when the handles
 * are used one after another.
 *
 * Three handles on the detail bar (ARAP, DEND and the linear bending energy, every parallel
 * loop split: parallel_min 0, so each thread's deforms also open OpenMP teams of their own)
 * each deform four frames of a growing turn (each frame warm-started from the one before).
 * The frames are first deformed one handle after another, then with three fresh handles, one
 * per thread, all at once, twice over; every frame of every handle must give the first run's
 * bits. On two cores the three threads and their teams outnumber the cores, so the handles'
 * busy-machine back-off (contention.c) may reduce their loops midway: that must not change a
 * bit either.
 */
#include "bindtest.h"
#include "solver.h"
#include "testmesh.h"

#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define NUM_HANDLES 3
#define NUM_FRAMES 4

typedef struct Job {
  const TmMesh *m;
  ElParams params;
  const char *name;
  double *targets[NUM_FRAMES];
  double *out[NUM_FRAMES];
  ElStatus status;
  char message[256];
} Job;

static ElParams job_params(int h)
{
  ElParams p;
  el_params_default(&p);
  if (h == 0) {
    p.detail = EL_DETAIL_ARAP;
    p.detail_iterations = 12;
  }
  else if (h == 1) {
    p.detail = EL_DETAIL_DEND;
    p.detail_iterations = 8;
  }
  return p;
}

/* Binds the job's handle and deforms its frames in order (on the calling thread). */
static void *run_job(void *arg)
{
  Job *job = arg;
  const ElMeshInput in = tm_input(job->m);
  ElBind *b = NULL;
  ElError err;
  memset(&err, 0, sizeof(err));
  job->status = el_bind(&in, &job->params, &b, &err);
  if (job->status == EL_OK) {
    b->threads.parallel_min = 0;
    for (int k = 0; k < NUM_FRAMES && job->status == EL_OK; k++) {
      job->status = el_deform(b, job->targets[k], job->out[k], NULL, &err);
    }
  }
  if (job->status != EL_OK) {
    snprintf(job->message, sizeof(job->message), "%s", err.message);
  }
  el_bind_free(b);
  return NULL;
}

int main(void)
{
  TmMesh m = bt_detail_bar(0.0);
  const size_t n3 = 3 * (size_t)m.num_verts;
  const double center[3] = {4.0, 0.25, 0.25}, axis[3] = {0.0, 1.0, 0.0};
  static const char *names[NUM_HANDLES] = {"ARAP", "DEND", "linear"};
  double *targets[NUM_FRAMES];
  for (int k = 0; k < NUM_FRAMES; k++) {
    targets[k] = bt_targets_rotated(&m, center, axis, (k + 1) * M_PI / 8.0, NULL);
  }
  Job seq[NUM_HANDLES], con[NUM_HANDLES];
  for (int h = 0; h < NUM_HANDLES; h++) {
    seq[h] = (Job){&m, job_params(h), names[h], {0}, {0}, EL_OK, ""};
    for (int k = 0; k < NUM_FRAMES; k++) {
      seq[h].targets[k] = targets[k];
      seq[h].out[k] = bt_doubles(n3);
    }
    run_job(&seq[h]);
    TM_CHECK(seq[h].status == EL_OK, "%s, one after another: %s", names[h], seq[h].message);
  }
  for (int round = 0; round < 2; round++) {
    pthread_t threads[NUM_HANDLES];
    for (int h = 0; h < NUM_HANDLES; h++) {
      con[h] = seq[h];
      for (int k = 0; k < NUM_FRAMES; k++) {
        con[h].out[k] = bt_doubles(n3);
      }
      TM_CHECK(pthread_create(&threads[h], NULL, run_job, &con[h]) == 0,
               "could not start a thread");
    }
    for (int h = 0; h < NUM_HANDLES; h++) {
      TM_CHECK(pthread_join(threads[h], NULL) == 0, "could not join a thread");
    }
    for (int h = 0; h < NUM_HANDLES; h++) {
      TM_CHECK(con[h].status == EL_OK, "%s, at once: %s", names[h], con[h].message);
      for (int k = 0; k < NUM_FRAMES; k++) {
        TM_CHECK(memcmp(con[h].out[k], seq[h].out[k], sizeof(double) * n3) == 0,
                 "%s frame %d, round %d: at once differs from one after another by %.3g",
                 names[h],
                 k,
                 round,
                 bt_max_diff(con[h].out[k], seq[h].out[k], m.num_verts));
        free(con[h].out[k]);
      }
    }
  }
  /* the frames really differ: the test compares deforms, not copies of the rest shape */
  TM_CHECK(bt_max_diff(seq[0].out[0], m.co, m.num_verts) > 1e-3 &&
               bt_max_diff(seq[0].out[3], seq[0].out[0], m.num_verts) > 1e-3,
           "the ARAP frames did not move");
  printf("%d handles, %d frames each, from %d threads at once (twice): the same bits\n",
         NUM_HANDLES,
         NUM_FRAMES,
         NUM_HANDLES);
  for (int h = 0; h < NUM_HANDLES; h++) {
    for (int k = 0; k < NUM_FRAMES; k++) {
      free(seq[h].out[k]);
    }
  }
  for (int k = 0; k < NUM_FRAMES; k++) {
    free(targets[k]);
  }
  tm_free(&m);
  printf("test_concurrency: all passed\n");
  return 0;
}
