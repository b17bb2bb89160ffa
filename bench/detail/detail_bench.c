/*
 * detail_bench.c - the detail modes against each other (and against CGAL's ARAP, whose
 * deformed mesh bench/cgal writes) on one mesh, region and motion:
 *
 *   fixed:  the vertices in the lowest tenth of the mesh's extent along --up (default z);
 *   handle: the highest tenth; turned by --angle degrees (default 90) about the horizontal
 *           axis --axis (default x) through the handle's centroid.
 *
 * For each mode (linear bending, linear membrane, DEND, ARAP, SR-ARAP) it binds, deforms with
 * --iterations detail iterations (tolerance 0: exactly that many), and prints the rigidity
 * error, volume ratio, mean edge change (el_measure), the bind time and the time per detail
 * iteration. --write-roles FILE writes the region as one line per vertex (0 free, 1 fixed,
 * 2 handle) and the handle's rotation, for bench/cgal; --measure FILE measures a deformed
 * mesh (same vertex order) instead.
 *
 * --expect MODE MAX (repeatable) makes it a check: it exits 1 unless MODE's rigidity error is
 * at most MAX; --expect-volume MODE TOL unless MODE's volume ratio is within TOL of 1;
 * --expect-ratio MODE REF F unless MODE's rigidity error is at most F times REF's.
 * tests/detail/CMakeLists.txt uses them with CGAL's figures recorded there.
 *
 * --write-positions DIR writes each mode's result to DIR/MODE.pos (3 doubles a vertex, this
 * machine's byte order); --reference FILE prints each result's largest and root-mean-square
 * distance from such a file (say a converged run's), over the bounding-box diagonal; a file
 * that cannot be written, or read as this mesh's positions, makes the exit status 1.
 *
 *   elastica_detail_bench MESH.off [--up x|y|z] [--axis x|y|z] [--angle DEG]
 *       [--iterations N] [--write-roles FILE] [--measure DEFORMED.off] [--modes LIST]
 *       [--start identity|linear] (ElParams.detail_start)
 *       [--preserve-volume 0|1] (ElParams.preserve_volume, in the detail modes)
 *       [--write-positions DIR] [--reference FILE]
 *       [--expect MODE MAX]... [--expect-volume MODE TOL]...
 */
#include "elastica.h"
#include "meshio.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MAX_EXPECT 8

typedef struct Expect {
  const char *mode;
  double max; /* rigidity: at most max; volume: |ratio - 1| at most max; ratio: factor */
  int volume;
  const char *ref; /* --expect-ratio: the reference mode */
} Expect;

typedef struct Setup {
  int up, axis;
  double angle;
  int iterations;
  double tolerance; /* detail_tolerance; 0 (default): run exactly `iterations` */
  double smoothing; /* rotation_smoothing; < 0 (default): the engine's default */
  const char *roles_out, *measure_in, *modes;
  const char *reference;     /* --reference FILE: positions (3 doubles a vertex) to compare with */
  const char *positions_out; /* --write-positions DIR: each mode's result as DIR/MODE.pos */
  int linear_start;          /* --start linear: ElParams.detail_start LINEAR */
  int preserve_volume;       /* --preserve-volume 1: ElParams.preserve_volume in the detail
                                modes */
  Expect expect[MAX_EXPECT];
  int num_expect;
} Setup;

static int axis_of(const char *s)
{
  return s[0] == 'x' ? 0 : (s[0] == 'y' ? 1 : 2);
}

/* Roles by the up coordinate and the handle's rotation (row-major R, centre c). */
static void make_region(
    const CliMesh *m, const Setup *s, unsigned char *roles, double R[9], double c[3])
{
  double lo = INFINITY, hi = -INFINITY;
  for (int v = 0; v < m->num_verts; v++) {
    lo = fmin(lo, m->co[3 * v + s->up]);
    hi = fmax(hi, m->co[3 * v + s->up]);
  }
  const double t0 = lo + 0.1 * (hi - lo), t1 = hi - 0.1 * (hi - lo);
  int nh = 0;
  c[0] = c[1] = c[2] = 0.0;
  for (int v = 0; v < m->num_verts; v++) {
    const double z = m->co[3 * v + s->up];
    roles[v] = z <= t0 ? EL_ROLE_FIXED : (z >= t1 ? EL_ROLE_HANDLE : EL_ROLE_FREE);
    if (roles[v] == EL_ROLE_HANDLE) {
      for (int k = 0; k < 3; k++) {
        c[k] += m->co[3 * v + k];
      }
      nh++;
    }
  }
  for (int k = 0; k < 3; k++) {
    c[k] /= nh > 0 ? nh : 1;
  }
  const double a = s->angle * 3.14159265358979323846 / 180.0, ca = cos(a), sa = sin(a);
  const int i = s->axis, j = (i + 1) % 3, k = (i + 2) % 3;
  memset(R, 0, sizeof(double) * 9);
  R[3 * i + i] = 1.0;
  R[3 * j + j] = ca;
  R[3 * j + k] = -sa;
  R[3 * k + j] = sa;
  R[3 * k + k] = ca;
}

/* Whether the comma-separated list names the mode (whole names: "srarap" is not "arap"). */
static int lists_mode(const char *list, const char *name)
{
  const size_t len = strlen(name);
  for (const char *p = list; *p != '\0';) {
    const char *end = strchr(p, ',');
    const size_t n = end != NULL ? (size_t)(end - p) : strlen(p);
    if (n == len && strncmp(p, name, len) == 0) {
      return 1;
    }
    p += n + (end != NULL);
  }
  return 0;
}

/* Writes n doubles to path (the machine's byte order); 1 (reported on stderr) on failure. */
static int write_positions(const char *path, const double *x, size_t n)
{
  FILE *f = fopen(path, "wb");
  int failed = f == NULL || fwrite(x, sizeof(double), n, f) != n;
  if (f != NULL) {
    failed |= fclose(f) != 0;
  }
  if (failed) {
    perror(path);
  }
  return failed;
}

/* Prints the largest and the root-mean-square distance of co from the positions in path (as
 * write_positions writes them, for the same mesh), both over the rest mesh's bounding-box
 * diagonal; a file of another size is refused. */
static int print_distance(const CliMesh *m, const double *co, const char *path)
{
  int failed = 0;
  const size_t n3 = 3 * (size_t)m->num_verts;
  FILE *f = fopen(path, "rb");
  double *ref = malloc(sizeof(double) * n3);
  long size = -1;
  if (f != NULL && fseek(f, 0, SEEK_END) == 0) {
    size = ftell(f);
    rewind(f);
  }
  if (f == NULL || ref == NULL || size != (long)(sizeof(double) * n3) ||
      fread(ref, sizeof(double), n3, f) != n3) {
    printf("  %s: not %zu positions of this mesh\n", path, n3 / 3);
    failed = 1;
  }
  else {
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    double worst = 0.0, sum = 0.0;
    for (int v = 0; v < m->num_verts; v++) {
      double d2 = 0.0;
      for (int k = 0; k < 3; k++) {
        lo[k] = fmin(lo[k], m->co[3 * v + k]);
        hi[k] = fmax(hi[k], m->co[3 * v + k]);
        const double d = co[3 * v + k] - ref[3 * v + k];
        d2 += d * d;
      }
      worst = fmax(worst, d2);
      sum += d2;
    }
    const double diag = sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) +
                             (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                             (hi[2] - lo[2]) * (hi[2] - lo[2]));
    printf("  distance to %s: largest %.3e, rms %.3e of the diagonal\n",
           path,
           sqrt(worst) / diag,
           sqrt(sum / m->num_verts) / diag);
  }
  if (f != NULL) {
    fclose(f);
  }
  free(ref);
  return failed;
}

/* Prints the measures; returns the number of failed expectations (1 if measuring failed). */
static int print_measure(const Setup *s,
                         const char *name,
                         const ElMeshInput *in,
                         const double *co,
                         double bind_s,
                         double iter_s,
                         int iters)
{
  ElMeasure me;
  ElError err;
  if (el_measure(in, co, &me, &err) != EL_OK) {
    printf("%-22s measure failed: %s\n", name, err.message);
    return 1;
  }
  printf("%-22s rigidity %.6e  volume %.4f  edge %.4f  bind %.3f s  iter %.2f ms  (%d it)\n",
         name,
         me.rigidity_error,
         me.closed ? me.volume_ratio : 0.0,
         me.mean_edge_change,
         bind_s,
         1e3 * iter_s,
         iters);
  int failed = 0;
  for (int k = 0; k < s->num_expect; k++) {
    const Expect *x = &s->expect[k];
    if (strcmp(x->mode, name) != 0 || x->ref != NULL) {
      continue;
    }
    const double got = x->volume ? fabs(me.volume_ratio - 1.0) : me.rigidity_error;
    const int ok = x->volume ? me.closed && got <= x->max : got <= x->max;
    printf("  check %s %s: %.6e %s %.6e: %s\n",
           name,
           x->volume ? "|volume - 1|" : "rigidity",
           got,
           ok ? "<=" : ">",
           x->max,
           ok ? "ok" : "FAILED");
    failed += !ok;
  }
  fflush(stdout);
  return failed;
}

int main(int argc, char **argv)
{
  if (argc < 2) {
    fprintf(
        stderr,
        "usage: %s MESH [--up z] [--axis x] [--angle 90] [--iterations 50] "
        "[--write-roles FILE] [--measure DEFORMED] [--modes bending,membrane,dend,"
        "arap,srarap] [--start identity|linear] [--preserve-volume 0|1] [--write-positions DIR] "
        "[--reference FILE]\n",
        argv[0]);
    return 2;
  }
  Setup s = {2, 0, 90.0, 50, 0.0, -1.0, NULL, NULL, "bending,membrane,dend,arap,srarap"};
  for (int a = 2; a + 1 < argc; a += 2) {
    if ((!strcmp(argv[a], "--expect") || !strcmp(argv[a], "--expect-volume")) && a + 2 < argc &&
        s.num_expect < MAX_EXPECT) {
      Expect *x = &s.expect[s.num_expect++];
      x->volume = !strcmp(argv[a], "--expect-volume");
      x->mode = argv[a + 1];
      x->max = atof(argv[a + 2]);
      x->ref = NULL;
      a++;
    }
    else if (!strcmp(argv[a], "--expect-ratio") && a + 3 < argc && s.num_expect < MAX_EXPECT) {
      Expect *x = &s.expect[s.num_expect++];
      x->volume = 0;
      x->mode = argv[a + 1];
      x->ref = argv[a + 2];
      x->max = atof(argv[a + 3]);
      a += 2;
    }
    else if (!strcmp(argv[a], "--up")) {
      s.up = axis_of(argv[a + 1]);
    }
    else if (!strcmp(argv[a], "--axis")) {
      s.axis = axis_of(argv[a + 1]);
    }
    else if (!strcmp(argv[a], "--angle")) {
      s.angle = atof(argv[a + 1]);
    }
    else if (!strcmp(argv[a], "--start")) {
      s.linear_start = !strcmp(argv[a + 1], "linear");
    }
    else if (!strcmp(argv[a], "--preserve-volume")) {
      s.preserve_volume = atoi(argv[a + 1]) != 0;
    }
    else if (!strcmp(argv[a], "--smoothing")) {
      s.smoothing = atof(argv[a + 1]);
    }
    else if (!strcmp(argv[a], "--tolerance")) {
      s.tolerance = atof(argv[a + 1]);
    }
    else if (!strcmp(argv[a], "--iterations")) {
      s.iterations = atoi(argv[a + 1]);
    }
    else if (!strcmp(argv[a], "--write-roles")) {
      s.roles_out = argv[a + 1];
    }
    else if (!strcmp(argv[a], "--measure")) {
      s.measure_in = argv[a + 1];
    }
    else if (!strcmp(argv[a], "--reference")) {
      s.reference = argv[a + 1];
    }
    else if (!strcmp(argv[a], "--write-positions")) {
      s.positions_out = argv[a + 1];
    }
    else if (!strcmp(argv[a], "--modes")) {
      s.modes = argv[a + 1];
    }
  }
  CliMesh m;
  char msg[512];
  cli_mesh_init(&m);
  if (cli_mesh_read(argv[1], &m, msg, sizeof(msg)) != 0) {
    fprintf(stderr, "%s: %s\n", argv[1], msg);
    return 1;
  }
  const size_t n3 = 3 * (size_t)m.num_verts;
  unsigned char *roles = malloc((size_t)m.num_verts);
  double *targets = malloc(sizeof(double) * n3), *out = malloc(sizeof(double) * n3);
  double R[9], c[3];
  make_region(&m, &s, roles, R, c);
  for (int v = 0; v < m.num_verts; v++) {
    const double *x = m.co + 3 * v;
    for (int k = 0; k < 3; k++) {
      targets[3 * v + k] = x[k];
      if (roles[v] == EL_ROLE_HANDLE) {
        targets[3 * v + k] = c[k] + R[3 * k] * (x[0] - c[0]) + R[3 * k + 1] * (x[1] - c[1]) +
                             R[3 * k + 2] * (x[2] - c[2]);
      }
    }
  }
  ElMeshInput in = {m.num_verts, m.co, m.num_tris, m.tris, roles, NULL};
  printf("mesh %s: %d vertices, %d triangles; up %c, axis %c, angle %g, %d iterations\n",
         argv[1],
         m.num_verts,
         m.num_tris,
         "xyz"[s.up],
         "xyz"[s.axis],
         s.angle,
         s.iterations);
  if (s.roles_out) {
    FILE *f = fopen(s.roles_out, "w");
    if (f == NULL) {
      perror(s.roles_out);
      return 1;
    }
    fprintf(f, "%.17g %.17g %.17g\n", c[0], c[1], c[2]);
    for (int k = 0; k < 9; k++) {
      fprintf(f, "%.17g%c", R[k], k == 8 ? '\n' : ' ');
    }
    for (int v = 0; v < m.num_verts; v++) {
      fprintf(f, "%d\n", roles[v]);
    }
    fclose(f);
  }
  if (s.measure_in) {
    CliMesh d;
    cli_mesh_init(&d);
    if (cli_mesh_read(s.measure_in, &d, msg, sizeof(msg)) != 0 || d.num_verts != m.num_verts) {
      fprintf(stderr,
              "%s: %s\n",
              s.measure_in,
              d.num_verts != m.num_verts ? "vertex count differs" : msg);
      return 1;
    }
    const int failed = print_measure(&s, "measured", &in, d.co, 0.0, 0.0, 0);
    cli_mesh_free(&d);
    return failed ? 1 : 0;
  }
  struct {
    const char *name;
    ElEnergy energy;
    ElDetail detail;
  } modes[] = {{"bending", EL_ENERGY_BENDING, EL_DETAIL_NONE},
               {"membrane", EL_ENERGY_MEMBRANE, EL_DETAIL_NONE},
               {"dend", EL_ENERGY_BENDING, EL_DETAIL_DEND},
               {"arap", EL_ENERGY_BENDING, EL_DETAIL_ARAP},
               {"srarap", EL_ENERGY_BENDING, EL_DETAIL_SR_ARAP}};
  int failed = 0;
  double rigidity[5] = {-1.0, -1.0, -1.0, -1.0, -1.0};
  for (size_t q = 0; q < sizeof(modes) / sizeof(modes[0]); q++) {
    if (!lists_mode(s.modes, modes[q].name)) {
      continue;
    }
    ElParams p;
    el_params_default(&p);
    p.energy = modes[q].energy;
    p.detail = modes[q].detail;
    p.detail_iterations = s.iterations;
    p.detail_tolerance = s.tolerance > 0.0 ? s.tolerance : 1e-300;
    if (s.linear_start) {
      p.detail_start = EL_DETAIL_START_LINEAR;
    }
    if (s.smoothing >= 0.0) {
      p.rotation_smoothing = s.smoothing;
    }
    p.preserve_volume = s.preserve_volume && p.detail != EL_DETAIL_NONE;
    const char *ds = getenv("DETAIL_STRENGTH");
    if (ds) {
      p.detail_strength = atof(ds);
    }
    ElBind *b = NULL;
    ElError err;
    double t0 = el_now_seconds();
    if (el_bind(&in, &p, &b, &err) != EL_OK) {
      printf("%-22s bind failed: %s\n", modes[q].name, err.message);
      failed++;
      continue;
    }
    const double bind_s = el_now_seconds() - t0;
    ElDeformInfo info;
    t0 = el_now_seconds();
    if (el_deform(b, targets, out, &info, &err) != EL_OK) {
      printf("%-22s deform failed: %s\n", modes[q].name, err.message);
      el_bind_free(b);
      failed++;
      continue;
    }
    const double dt = el_now_seconds() - t0;
    const int it = info.detail_iterations > 0 ? info.detail_iterations : 1;
    ElMeasure me;
    if (el_measure(&in, out, &me, &err) == EL_OK) {
      rigidity[q] = me.rigidity_error;
    }
    failed += print_measure(&s, modes[q].name, &in, out, bind_s, dt / it, info.detail_iterations);
    if (s.reference != NULL) {
      failed += print_distance(&m, out, s.reference);
    }
    if (s.positions_out != NULL) {
      char path[512];
      snprintf(path, sizeof(path), "%s/%s.pos", s.positions_out, modes[q].name);
      failed += write_positions(path, out, n3);
    }
    const char *dump = getenv("DETAIL_DUMP");
    if (dump) {
      char path[512];
      snprintf(path, sizeof(path), "%s/%s.off", dump, modes[q].name);
      if (cli_mesh_write_co(path, &m, out, msg, sizeof(msg)) != 0) {
        fprintf(stderr, "%s\n", msg);
      }
    }
    el_bind_free(b);
  }
  for (int k = 0; k < s.num_expect; k++) {
    const Expect *x = &s.expect[k];
    if (x->ref == NULL) {
      continue;
    }
    double a = -1.0, r = -1.0;
    for (size_t q = 0; q < sizeof(modes) / sizeof(modes[0]); q++) {
      a = strcmp(modes[q].name, x->mode) == 0 ? rigidity[q] : a;
      r = strcmp(modes[q].name, x->ref) == 0 ? rigidity[q] : r;
    }
    const int ok = a >= 0.0 && r >= 0.0 && a <= x->max * r;
    printf("  check %s rigidity %.6e <= %g x %s %.6e: %s\n",
           x->mode,
           a,
           x->max,
           x->ref,
           r,
           ok ? "ok" : "FAILED");
    failed += !ok;
  }
  free(roles);
  free(targets);
  free(out);
  cli_mesh_free(&m);
  return failed ? 1 : 0;
}
