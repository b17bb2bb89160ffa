/*
 * test_solvers.c - direct and iterative solvers, allocation-free deforms.
 *
 *  1. direct vs iterative: GMRES (hard) and LSQR (soft) with tolerance 1e-10 and a high
 *     iteration cap converge and agree with the direct solution:
 *       max |X'_iter - X'_direct| <= F * tolerance * max |d_direct|,
 *     F = 1e3 hard, 1e5 soft. The relative residual bounds the relative error only up to
 *     the condition number of the system: the hard systems of these 108-vertex meshes
 *     measure ratios up to ~1.4e2, the soft ones (whose condition number carries the
 *     penalty lambda = 1e3) up to ~5e3; the measured ratio is printed;
 *  2. no allocation in a deform, checked two ways for CHOLMOD, UMFPACK, GMRES, LSQR, DEND
 *     and ARAP (and both with preserve volume, on a closed bar), double and float API:
 *       a. the handle's cholmod_common: malloc_count, memory_inuse and memory_usage (peak)
 *          are unchanged across deforms (any CHOLMOD allocation would raise the peak or
 *          the count);
 *       b. the process: this test defines malloc/calloc/realloc/free/posix_memalign/
 *          aligned_alloc itself, forwarding to glibc's __libc_* functions and counting
 *          calls while a deform runs; the executable's definitions interpose those of
 *          libc for the shared SuiteSparse libraries too. The count must be 0; a bind
 *          must count > 20 calls, proving the counter is live. (Not compiled under
 *          AddressSanitizer, which owns malloc; under valgrind, which replaces malloc in
 *          the executable as well, the counter sees nothing and only check a. applies.)
 *  3. iterative cap: max_iterations 3 returns EL_OK, converged 0, iterations 9;
 *  4. warm start: the same deform again needs no iteration; after
 *     el_bind_reset_warm_start it needs as many as the first time; targets at rest return
 *     the rest shape exactly even with a non-zero warm start;
 *  5. direct.c units: a symmetric indefinite matrix goes to UMFPACK (CHOLMOD refuses it)
 *     and solves correctly; an exactly singular and a numerically singular (rcond ~1e-15)
 *     matrix give EL_ERR_SINGULAR with a message.
 *     ([1 1; 1 1+1e-15]: a pivot of 1e-15, whatever the row scaling.)
 */
#include "bindtest.h"
#include "solver.h"

#include <stdatomic.h>
#include <stdio.h>

/* ---- counting allocator ---------------------------------------------------------- */

static atomic_long g_alloc_calls;
static atomic_int g_counting;
static int g_counter_works; /* set by the sanity check in test_no_alloc */

#if defined(__GLIBC__) && !defined(__SANITIZE_ADDRESS__)
#  define BT_COUNT_MALLOC 1
extern void *__libc_malloc(size_t);
extern void *__libc_calloc(size_t, size_t);
extern void *__libc_realloc(void *, size_t);
extern void __libc_free(void *);
extern void *__libc_memalign(size_t, size_t);

static void count_call(void)
{
  if (atomic_load(&g_counting)) {
    atomic_fetch_add(&g_alloc_calls, 1);
  }
}
void *malloc(size_t n)
{
  count_call();
  return __libc_malloc(n);
}
void *calloc(size_t a, size_t n)
{
  count_call();
  return __libc_calloc(a, n);
}
void *realloc(void *p, size_t n)
{
  count_call();
  return __libc_realloc(p, n);
}
void free(void *p)
{
  if (p != NULL) {
    count_call();
  }
  __libc_free(p);
}
int posix_memalign(void **r, size_t align, size_t n)
{
  count_call();
  void *p = __libc_memalign(align, n);
  if (p == NULL) {
    return 12; /* ENOMEM */
  }
  *r = p;
  return 0;
}
void *aligned_alloc(size_t align, size_t n)
{
  count_call();
  return __libc_memalign(align, n);
}
#else
#  define BT_COUNT_MALLOC 0
#endif

/* ---- meshes ------------------------------------------------------------------------ */

static TmMesh make_grid(void)
{
  TmMesh m = tm_grid(12, 9, 2.0, 1.5, 2, 0.25);
  bt_roles_by_x(&m, 1e-9, 2.0 - 1e-9);
  return m;
}

/* handle rotated about the y axis through the middle, and shifted (all three coordinates
 * of the displacement are non-zero) */
static void bend_targets(const TmMesh *m, double angle, double *targets)
{
  const double center[3] = {1.0, 0.75, 0.0}, axis[3] = {0.0, 1.0, 0.0};
  const double shift[3] = {0.05, 0.1, 0.0};
  bt_targets_rotate(m, center, axis, angle, shift, targets);
}

/* ---- 1. direct vs iterative ---------------------------------------------------------- */

static void test_direct_vs_iterative(void)
{
  TmMesh m = make_grid();
  const size_t n3 = 3 * (size_t)m.num_verts;
  double *targets = bt_doubles(n3), *dir = bt_doubles(n3), *itr = bt_doubles(n3);
  bend_targets(&m, 0.5, targets);
  struct {
    ElLaplacian l;
    ElEnergy e;
  } cases[] = {{EL_LAPLACIAN_COTAN, EL_ENERGY_MEMBRANE},
               {EL_LAPLACIAN_COTAN, EL_ENERGY_BENDING},
               {EL_LAPLACIAN_COTAN, EL_ENERGY_TOTAL_CURVATURE},
               {EL_LAPLACIAN_UMBRELLA, EL_ENERGY_BENDING},
               {EL_LAPLACIAN_MEAN_VALUE, EL_ENERGY_COMBINED}};
  const double tol = 1e-10;
  for (size_t c = 0; c < sizeof(cases) / sizeof(cases[0]); c++) {
    for (int soft = 0; soft < EL_CONSTRAINT_COUNT; soft++) {
      ElParams p = bt_params(
          cases[c].l, cases[c].e, soft ? EL_CONSTRAINT_SOFT : EL_CONSTRAINT_HARD);
      char what[128];
      snprintf(what,
               sizeof(what),
               "%s/%s/%s",
               bt_lap_name[p.laplacian],
               bt_energy_name[p.energy],
               soft ? "soft LSQR" : "hard GMRES");
      bt_solve_once(&m, &p, targets, dir, NULL, what);
      p.solver = EL_SOLVER_ITERATIVE;
      p.tolerance = tol;
      p.max_iterations = 200000;
      ElDeformInfo info;
      ElBind *b = bt_bind(&m, &p, what);
      ElBindInfo bi;
      el_bind_info(b, &bi);
      TM_CHECK(bi.factorized == 0 && bi.used_cholmod == 0 && bi.factor_nnz == 0,
               "%s: iterative bind info",
               what);
      bt_deform(b, targets, itr, &info, what);
      el_bind_free(b);
      TM_CHECK(info.converged == 1 && info.residual <= tol,
               "%s: converged %d residual %.3g",
               what,
               info.converged,
               info.residual);
      double dmax = 0.0;
      for (size_t i = 0; i < n3; i++) {
        dmax = fmax(dmax, fabs(dir[i] - m.co[i]));
      }
      const double diff = bt_max_diff(itr, dir, m.num_verts);
      printf("%-40s iterations %6d residual %.2e  |x_it - x_dir| / (tol |d|) = %.3g\n",
             what,
             info.iterations,
             info.residual,
             diff / (tol * dmax));
      const double factor = soft ? 1e5 : 1e3;
      TM_CHECK(
          diff <= factor * tol * dmax, "%s: iterative differs from direct by %.3g", what, diff);
    }
  }
  free(targets);
  free(dir);
  free(itr);
  tm_free(&m);
}

/* ---- 2. no allocation ---------------------------------------------------------------- */

/* The mesh of a no-allocation check: make_grid's; a finer grid whose factor splits, with
 * every parallel loop and the split solve on two threads (the bind must have started OpenMP's
 * threads: this case runs before any other parallel region of the process); or a closed bar
 * (for preserve_volume). */
typedef enum NoAllocMesh { NA_GRID, NA_SPLIT_GRID, NA_CLOSED_BAR } NoAllocMesh;

static void check_no_alloc_on(const ElParams *p, const char *what, NoAllocMesh kind)
{
  const int split_solve = kind == NA_SPLIT_GRID;
  TmMesh m = kind == NA_GRID ? make_grid() :
                               (split_solve ? tm_grid(60, 40, 2.0, 1.5, 2, 0.25) :
                                              tm_box_bar(16, 4, 4, 2.0, 0.5, 0.5));
  if (kind != NA_GRID) {
    bt_roles_by_x(&m, 0.1, 1.9);
  }
  const size_t n3 = 3 * (size_t)m.num_verts;
  double *targets = bt_doubles(n3), *out = bt_doubles(n3);
  float *tf = bt_alloc(sizeof(float) * n3), *of = bt_alloc(sizeof(float) * n3);
  ElBind *b = bt_bind(&m, p, what);
  if (split_solve) {
    TM_CHECK(b->use_direct && b->direct.super.b_end > 0,
             "%s: the factor should split (b_end %zu)",
             what,
             b->direct.super.b_end);
    b->threads.parallel_min = 0;
  }
  const size_t count0 = b->cc.malloc_count, inuse0 = b->cc.memory_inuse,
               peak0 = b->cc.memory_usage;
  ElError err;
  int ok = 1;
  atomic_store(&g_alloc_calls, 0);
  for (int k = 0; k < 4 && ok; k++) {
    bend_targets(&m, 0.2 * (k + 1), targets);
    for (size_t i = 0; i < n3; i++) {
      tf[i] = (float)targets[i];
    }
    atomic_store(&g_counting, 1);
    ok = el_deform(b, targets, out, NULL, &err) == EL_OK &&
         el_deform_float(b, tf, of, NULL, &err) == EL_OK;
    atomic_store(&g_counting, 0);
  }
  const long calls = atomic_load(&g_alloc_calls);
  TM_CHECK(ok, "%s: deform failed: %s", what, err.message);
  TM_CHECK(b->cc.malloc_count == count0 && b->cc.memory_inuse == inuse0 &&
               b->cc.memory_usage == peak0,
           "%s: CHOLMOD allocated during a deform: count %zu -> %zu, in use %zu -> %zu, "
           "peak %zu -> %zu",
           what,
           count0,
           b->cc.malloc_count,
           inuse0,
           b->cc.memory_inuse,
           peak0,
           b->cc.memory_usage);
  TM_CHECK(calls == 0, "%s: %ld allocator calls during 8 deforms", what, calls);
  printf("%-40s no allocation in 8 deforms (cc count %zu, process %s)\n",
         what,
         count0,
         g_counter_works ? "counted" : "not counted: allocator replaced by ASan or valgrind");
  el_bind_free(b);
  free(targets);
  free(out);
  free(tf);
  free(of);
  tm_free(&m);
}

static void check_no_alloc(const ElParams *p, const char *what)
{
  check_no_alloc_on(p, what, NA_GRID);
}

static void test_no_alloc(void)
{
  ElParams p;
  el_params_default(&p);
#if BT_COUNT_MALLOC
  {
    /* the counter sees the allocations of a bind (ours and CHOLMOD's) */
    TmMesh m = make_grid();
    ElMeshInput in = tm_input(&m);
    ElBind *b = NULL;
    atomic_store(&g_alloc_calls, 0);
    atomic_store(&g_counting, 1);
    const ElStatus st = el_bind(&in, &p, &b, NULL);
    atomic_store(&g_counting, 0);
    TM_CHECK(st == EL_OK, "bind for the counter check");
    /* valgrind replaces malloc & co. in the executable too, so the counter sees nothing
     * there (its LD_PRELOAD names vgpreload); everywhere else it must see the bind */
    const char *preload = getenv("LD_PRELOAD");
    g_counter_works = atomic_load(&g_alloc_calls) > 20;
    TM_CHECK(g_counter_works || (preload != NULL && strstr(preload, "vgpreload") != NULL),
             "the allocation counter does not work: %ld calls in el_bind",
             atomic_load(&g_alloc_calls));
    el_bind_free(b);
    tm_free(&m);
  }
#endif
  check_no_alloc_on(&p, "CHOLMOD hard, split solve on two threads", NA_SPLIT_GRID);
  check_no_alloc(&p, "CHOLMOD hard");
  p.constraint = EL_CONSTRAINT_SOFT;
  check_no_alloc(&p, "CHOLMOD soft");
  p.energy = EL_ENERGY_TOTAL_CURVATURE;
  check_no_alloc(&p, "UMFPACK soft");
  p.constraint = EL_CONSTRAINT_HARD;
  check_no_alloc(&p, "UMFPACK hard");
  el_params_default(&p);
  p.solver = EL_SOLVER_ITERATIVE;
  check_no_alloc(&p, "GMRES");
  p.constraint = EL_CONSTRAINT_SOFT;
  check_no_alloc(&p, "LSQR");
  el_params_default(&p);
  p.detail = EL_DETAIL_DEND;
  check_no_alloc(&p, "DEND CHOLMOD");
  p.laplacian = EL_LAPLACIAN_UMBRELLA;
  check_no_alloc(&p, "DEND UMFPACK");
  p.solver = EL_SOLVER_ITERATIVE;
  check_no_alloc(&p, "DEND GMRES");
  el_params_default(&p);
  p.detail = EL_DETAIL_ARAP;
  check_no_alloc(&p, "ARAP CHOLMOD");
  p.constraint = EL_CONSTRAINT_SOFT;
  check_no_alloc(&p, "ARAP soft");
  p.preserve_volume = 1;
  check_no_alloc_on(&p, "ARAP soft, preserve volume", NA_CLOSED_BAR);
  p.constraint = EL_CONSTRAINT_HARD;
  p.detail = EL_DETAIL_DEND;
  check_no_alloc_on(&p, "DEND, preserve volume", NA_CLOSED_BAR);
}

/* ---- 3./4. iteration cap and warm start ------------------------------------------- */

static void test_cap_and_warm_start(void)
{
  TmMesh m = make_grid();
  const size_t n3 = 3 * (size_t)m.num_verts;
  double *targets = bt_doubles(n3), *out = bt_doubles(n3), *out2 = bt_doubles(n3);
  bend_targets(&m, 0.5, targets);
  ElParams p;
  el_params_default(&p);
  p.solver = EL_SOLVER_ITERATIVE;
  for (int soft = 0; soft < EL_CONSTRAINT_COUNT; soft++) {
    p.constraint = soft ? EL_CONSTRAINT_SOFT : EL_CONSTRAINT_HARD;
    /* cap */
    p.max_iterations = 3;
    p.tolerance = 1e-12;
    ElBind *b = bt_bind(&m, &p, "cap");
    ElDeformInfo info;
    bt_deform(b, targets, out, &info, "cap");
    TM_CHECK(info.converged == 0 && info.iterations == 9 && info.residual > 1e-12,
             "cap: converged %d iterations %d residual %.3g",
             info.converged,
             info.iterations,
             info.residual);
    el_bind_free(b);

    /* warm start */
    p.max_iterations = 100000;
    p.tolerance = 1e-8;
    b = bt_bind(&m, &p, "warm");
    ElDeformInfo first, second, third;
    bt_deform(b, targets, out, &first, "warm 1");
    bt_deform(b, targets, out2, &second, "warm 2");
    TM_CHECK(first.converged && first.iterations > 3 && second.converged && second.iterations == 0,
             "%s warm start: first %d iterations, second %d",
             soft ? "LSQR" : "GMRES",
             first.iterations,
             second.iterations);
    TM_CHECK(memcmp(out, out2, sizeof(double) * n3) == 0, "warm start changed the result");
    el_bind_reset_warm_start(b);
    bt_deform(b, targets, out2, &third, "warm 3");
    TM_CHECK(third.iterations == first.iterations,
             "after reset: %d iterations, first %d",
             third.iterations,
             first.iterations);
    /* rest targets with a non-zero warm start: exactly the rest shape */
    bt_deform(b, m.co, out2, &third, "warm rest");
    TM_CHECK(memcmp(out2, m.co, sizeof(double) * n3) == 0,
             "rest targets after a bend do not give the rest shape exactly");
    el_bind_free(b);
  }
  free(targets);
  free(out);
  free(out2);
  tm_free(&m);
}

/* ---- 5. direct.c units --------------------------------------------------------------- */

/* n x n symmetric tridiagonal-free matrix from a dense array (column-major). */
static cholmod_sparse *dense_to_sparse(const double *a, int n, cholmod_common *cc)
{
  cholmod_sparse *A = cholmod_l_allocate_sparse(
      (size_t)n, (size_t)n, (size_t)(n * n), 1, 1, 0, CHOLMOD_REAL, cc);
  TM_CHECK(A != NULL, "allocate");
  SuiteSparse_long *Ap = A->p, *Ai = A->i;
  double *Ax = A->x;
  SuiteSparse_long nz = 0;
  for (int j = 0; j < n; j++) {
    Ap[j] = nz;
    for (int i = 0; i < n; i++) {
      if (a[j * n + i] != 0.0) {
        Ai[nz] = i;
        Ax[nz] = a[j * n + i];
        nz++;
      }
    }
  }
  Ap[n] = nz;
  return A;
}

static void test_direct_units(void)
{
  cholmod_common cc;
  el_cholmod_start(&cc);
  /* symmetric indefinite: eigenvalues 3 and -1 */
  const double indef[4] = {1.0, 2.0, 2.0, 1.0};
  cholmod_sparse *A = dense_to_sparse(indef, 2, &cc);
  ElDirect d;
  ElError err;
  TM_STATUS(el_direct_factor(&d, A, 1, &cc, &err), EL_OK);
  TM_CHECK(d.kind == EL_DIRECT_UMFPACK && d.cholmod_not_posdef == 1,
           "indefinite: kind %d not_posdef %d",
           (int)d.kind,
           d.cholmod_not_posdef);
  /* A x = b for x = (1, -2) in each of the three columns */
  const double rhs[6] = {-3.0, 0.0, -3.0, 0.0, -3.0, 0.0};
  double sol[6];
  TM_STATUS(el_direct_solve(&d, rhs, sol, &cc, &err), EL_OK);
  for (int k = 0; k < 3; k++) {
    TM_NEAR(sol[2 * k], 1.0, 1e-14);
    TM_NEAR(sol[2 * k + 1], -2.0, 1e-14);
  }
  el_direct_free(&d, &cc);
  cholmod_l_free_sparse(&A, &cc);

  /* SPD: CHOLMOD */
  const double spd[4] = {2.0, -1.0, -1.0, 2.0};
  A = dense_to_sparse(spd, 2, &cc);
  TM_STATUS(el_direct_factor(&d, A, 1, &cc, &err), EL_OK);
  TM_CHECK(d.kind == EL_DIRECT_CHOLMOD, "spd: CHOLMOD");
  el_direct_free(&d, &cc);
  cholmod_l_free_sparse(&A, &cc);

  /* exactly singular, unsymmetric and symmetric */
  const double sing[9] = {1.0, 2.0, 3.0, 2.0, 4.0, 6.0, 0.0, 1.0, 5.0};
  A = dense_to_sparse(sing, 3, &cc);
  err.message[0] = '\0';
  TM_STATUS(el_direct_factor(&d, A, 0, &cc, &err), EL_ERR_SINGULAR);
  TM_CHECK(err.message[0] != '\0' && d.kind == EL_DIRECT_NONE, "singular: message");
  cholmod_l_free_sparse(&A, &cc);
  const double ssing[4] = {1.0, 1.0, 1.0, 1.0};
  A = dense_to_sparse(ssing, 2, &cc);
  err.message[0] = '\0';
  const ElStatus st = el_direct_factor(&d, A, 1, &cc, &err);
  TM_CHECK(st == EL_ERR_SINGULAR && err.message[0] != '\0',
           "symmetric singular: %s %s",
           el_status_name(st),
           err.message);
  cholmod_l_free_sparse(&A, &cc);

  /* numerically singular */
  const double ill[4] = {1.0, 1.0, 1.0, 1.0 + 1e-15}; /* rcond ~ 1e-15 after any scaling */
  for (int sym = 0; sym < 2; sym++) {
    A = dense_to_sparse(ill, 2, &cc);
    err.message[0] = '\0';
    TM_STATUS(el_direct_factor(&d, A, sym, &cc, &err), EL_ERR_SINGULAR);
    TM_CHECK(strstr(err.message, "singular") != NULL, "ill-conditioned: %s", err.message);
    cholmod_l_free_sparse(&A, &cc);
  }
  cholmod_l_free_work(&cc); /* the Common's own workspace counts as allocated objects */
  TM_CHECK(cc.malloc_count == 0, "direct.c leaked %zu CHOLMOD objects", cc.malloc_count);
  cholmod_l_finish(&cc);
}

int main(void)
{
  test_direct_units();
  test_direct_vs_iterative();
  test_no_alloc();
  test_cap_and_warm_start();
  printf("test_solvers: all checks passed\n");
  return 0;
}
