/*
 * test_ordering.c - the bind's fill-reducing ordering, factorization threads and operator
 * assembly (dissect.c, direct.c, threads.c, product.c, laplacian.c).
 *
 * Asserted:
 *  1. el_dissect_order with small parts (many METIS calls) gives a permutation, the same one
 *     twice, a factor no more than 1.2 times METIS's nonzeros and less than 0.7 times the natural
 *     order's, and the same solution as the AMD factor to 1e-10 of its size; its progress
 *     callback is called before every METIS call, and a cancel at each of those calls
 *     returns cancelled (nothing leaked under ASan);
 *  2. a bind of more than 32768 unknowns tries AMD and DISSECT (ElBindInfo, names from
 *     el_ordering_name), keeps the one with fewer predicted nonzeros, and its deform
 *     equals the deform of a bind of the same system with the unknowns renumbered (so
 *     ordered differently) to 1e-9 of the displacement (the bending system's rounding);
 *  3. the factorization pinned to one thread (max-active-levels 0) gives the same bits as
 *     with CHOLMOD's own 4-thread OpenMP loops (BLAS on one thread in both: OpenBLAS with
 *     two threads gives other bits);
 *     the engine's factor (allocated before the factorization for huge pages) has the bits
 *     of CHOLMOD's own factorization with the same ordering;
 *  4. el_sparse_product gives the bits of cholmod_l_ssmult (sorted) on L, and the in-place
 *     Laplacian assembly gives the bits of a triplet assembly of the same weights (cotangent
 *     and constant Laplacians), pattern included.
 */
#include "solver.h"
#include "testmesh.h"

#include <omp.h>
#include <string.h>

typedef struct System {
  TmMesh m;
  ElTopology topo;
  ElPartition part;
  ElSystem sys;
  cholmod_common cc;
} System;

/* The hard bending system of a bumped grid fixed at x = 0 and moved at x = size. */
static void system_build(System *s, int nx, int ny)
{
  memset(s, 0, sizeof(*s));
  s->m = tm_grid(nx, ny, 2.0, 1.5, 2, 0.25);
  for (int v = 0; v < s->m.num_verts; v++) {
    const double x = s->m.co[3 * v];
    s->m.roles[v] = x <= 1e-9 ? EL_ROLE_FIXED : (x >= 2.0 - 1e-9 ? EL_ROLE_HANDLE : EL_ROLE_FREE);
  }
  el_cholmod_start(&s->cc);
  const ElMeshInput in = tm_input(&s->m);
  ElParams p;
  el_params_default(&p);
  ElError e;
  TM_STATUS(el_topology_build(&in, &s->topo, &e), EL_OK);
  TM_STATUS(el_partition_build(&s->topo, s->m.roles, NULL, 0, &s->part, &e), EL_OK);
  cholmod_sparse *A = el_build_energy(&s->topo, s->m.co, &p, NULL, NULL, &s->cc, &e);
  TM_CHECK(A != NULL, "energy: %s", e.message);
  TM_STATUS(el_system_build_hard(A, &s->part, &s->sys, &s->cc, &e), EL_OK);
  cholmod_l_free_sparse(&A, &s->cc);
}

static void system_free(System *s)
{
  el_system_free(&s->sys, &s->cc);
  el_partition_free(&s->part);
  el_topology_free(&s->topo);
  cholmod_l_finish(&s->cc);
  tm_free(&s->m);
}

/* The symbolic factor of the system for a given permutation (NULL: AMD). */
static cholmod_factor *analyze(System *s, SuiteSparse_long *perm)
{
  cholmod_sparse view = *s->sys.M;
  view.stype = 1;
  s->cc.nmethods = 1;
  s->cc.method[0].ordering = perm ? CHOLMOD_GIVEN : CHOLMOD_AMD;
  cholmod_factor *L = perm ? cholmod_l_analyze_p(&view, perm, NULL, 0, &s->cc) :
                             cholmod_l_analyze(&view, &s->cc);
  TM_CHECK(L != NULL, "analyze: status %d", s->cc.status);
  return L;
}

/* x = M^-1 b for b = M 1 + row index, with factor L (numeric factorization done here). */
static double *solve(System *s, cholmod_factor *L)
{
  cholmod_sparse view = *s->sys.M;
  view.stype = 1;
  TM_CHECK(cholmod_l_factorize(&view, L, &s->cc), "factorize: %d", s->cc.status);
  const size_t n = (size_t)s->sys.n;
  cholmod_dense *b = cholmod_l_zeros(n, 1, CHOLMOD_REAL, &s->cc);
  double *bx = b->x;
  for (size_t i = 0; i < n; i++) {
    bx[i] = 1.0 + 1e-3 * (double)(i % 97);
  }
  cholmod_dense *x = cholmod_l_solve(CHOLMOD_A, L, b, &s->cc);
  TM_CHECK(x != NULL, "solve");
  double *r = malloc(sizeof(double) * n);
  memcpy(r, x->x, sizeof(double) * n);
  cholmod_l_free_dense(&b, &s->cc);
  cholmod_l_free_dense(&x, &s->cc);
  return r;
}

typedef struct Calls {
  int calls, cancel_at;
} Calls;

static int count_calls(void *user, ElBindStage stage, double fraction)
{
  Calls *c = user;
  (void)fraction;
  TM_CHECK(stage == EL_STAGE_ORDERING, "dissection reported stage %d", (int)stage);
  c->calls++;
  return c->cancel_at > 0 && c->calls == c->cancel_at;
}

static void test_dissect(void)
{
  System s;
  system_build(&s, 60, 45);
  const SuiteSparse_long n = (SuiteSparse_long)s.sys.n, leaf = 200;
  SuiteSparse_long *perm = malloc(sizeof(SuiteSparse_long) * (size_t)n);
  SuiteSparse_long *again = malloc(sizeof(SuiteSparse_long) * (size_t)n);
  char *seen = calloc((size_t)n, 1);
  Calls calls = {0, 0};
  ElProgress progress = {count_calls, &calls, 0.0};
  int cancelled = 1;
  TM_CHECK(el_dissect_order(s.sys.M, leaf, &progress, 0.0, 1.0, perm, &cancelled, &s.cc) &&
               !cancelled,
           "dissection failed: status %d",
           s.cc.status);
  for (SuiteSparse_long k = 0; k < n; k++) {
    TM_CHECK(perm[k] >= 0 && perm[k] < n && !seen[perm[k]], "not a permutation at %ld", (long)k);
    seen[perm[k]] = 1;
  }
  const int total = calls.calls;
  TM_CHECK(total >= 2 * (int)(n / leaf) - 1, "%d METIS calls for %ld nodes", total, (long)n);
  TM_CHECK(el_dissect_order(s.sys.M, leaf, NULL, 0.0, 1.0, again, &cancelled, &s.cc),
           "second dissection failed");
  TM_CHECK(memcmp(perm, again, sizeof(SuiteSparse_long) * (size_t)n) == 0,
           "the dissection differs between two calls");

  /* fill against METIS (one NodeND call: leaf >= n) and the natural order */
  cholmod_factor *Ld = analyze(&s, perm);
  const double lnz_dissect = s.cc.lnz;
  TM_CHECK(el_dissect_order(s.sys.M, n, NULL, 0.0, 1.0, again, &cancelled, &s.cc), "METIS");
  cholmod_factor *Lm = analyze(&s, again);
  const double lnz_metis = s.cc.lnz;
  for (SuiteSparse_long k = 0; k < n; k++) {
    again[k] = k;
  }
  cholmod_factor *Ln = analyze(&s, again);
  const double lnz_natural = s.cc.lnz;
  TM_CHECK(lnz_dissect <= 1.2 * lnz_metis && lnz_dissect < 0.7 * lnz_natural,
           "factor nonzeros: dissection %.0f, METIS %.0f, natural %.0f",
           lnz_dissect,
           lnz_metis,
           lnz_natural);
  cholmod_factor *La = analyze(&s, NULL);
  double *xd = solve(&s, Ld), *xa = solve(&s, La);
  double dmax = 0.0, xmax = 0.0;
  for (SuiteSparse_long i = 0; i < n; i++) {
    dmax = fmax(dmax, fabs(xd[i] - xa[i]));
    xmax = fmax(xmax, fabs(xa[i]));
  }
  TM_CHECK(dmax <= 1e-10 * xmax, "dissection vs AMD solution: %.3g of %.3g", dmax, xmax);
  printf(
      "dissection of %ld unknowns in %d METIS calls: factor %.0f nonzeros (METIS %.0f, "
      "natural %.0f), solution = AMD's to %.1e\n",
      (long)n,
      total,
      lnz_dissect,
      lnz_metis,
      lnz_natural,
      dmax / xmax);
  free(xd);
  free(xa);
  cholmod_l_free_factor(&Ld, &s.cc);
  cholmod_l_free_factor(&Lm, &s.cc);
  cholmod_l_free_factor(&Ln, &s.cc);
  cholmod_l_free_factor(&La, &s.cc);

  for (int k = 1; k <= total; k++) {
    Calls c = {0, k};
    ElProgress pk = {count_calls, &c, 0.0};
    const int ok = el_dissect_order(s.sys.M, leaf, &pk, 0.0, 1.0, again, &cancelled, &s.cc);
    TM_CHECK(!ok && cancelled && c.calls == k,
             "cancel at call %d of %d: ok %d, cancelled %d, %d calls",
             k,
             total,
             ok,
             cancelled,
             c.calls);
  }
  printf("dissection cancelled at each of its %d calls\n", total);
  free(perm);
  free(again);
  free(seen);
  system_free(&s);
}

/* A bind of more than 32768 unknowns: AMD and DISSECT tried; the deform is the same as on
 * the mesh with its vertices numbered backwards (other orderings, the same system). */
static void test_bind_dissect(void)
{
  TmMesh m = tm_grid(200, 170, 2.0, 1.5, 2, 0.25);
  const int nv = m.num_verts;
  for (int v = 0; v < nv; v++) {
    const double x = m.co[3 * v];
    m.roles[v] = x <= 1e-9 ? EL_ROLE_FIXED : (x >= 2.0 - 1e-9 ? EL_ROLE_HANDLE : EL_ROLE_FREE);
  }
  TmMesh r = tm_copy(&m); /* vertex v of m is vertex nv - 1 - v of r */
  for (int v = 0; v < nv; v++) {
    memcpy(r.co + 3 * (size_t)(nv - 1 - v), m.co + 3 * (size_t)v, sizeof(double) * 3);
    r.roles[nv - 1 - v] = m.roles[v];
  }
  for (int t = 0; t < 3 * m.num_tris; t++) {
    r.tris[t] = nv - 1 - m.tris[t];
  }
  ElParams p;
  el_params_default(&p);
  ElBind *b = NULL, *br = NULL;
  ElError e;
  const ElMeshInput in = tm_input(&m), inr = tm_input(&r);
  TM_STATUS(el_bind(&in, &p, &b, &e), EL_OK);
  TM_STATUS(el_bind(&inr, &p, &br, &e), EL_OK);
  ElBindInfo bi;
  el_bind_info(b, &bi);
  TM_CHECK(bi.system_size > 32768 && bi.num_orderings == 2 &&
               bi.orderings_tried[0] == EL_ORDERING_AMD &&
               bi.orderings_tried[1] == EL_ORDERING_DISSECT &&
               strcmp(el_ordering_name(bi.orderings_tried[1]), "DISSECT") == 0 &&
               strcmp(el_ordering_name(bi.orderings_tried[0]), "AMD") == 0,
           "%lld unknowns: %d orderings (%s, %s)",
           bi.system_size,
           bi.num_orderings,
           el_ordering_name(bi.orderings_tried[0]),
           el_ordering_name(bi.orderings_tried[1]));
  const int smaller = bi.ordering_lnz[1] < bi.ordering_lnz[0] ? 1 : 0;
  TM_CHECK(bi.ordering_chosen == bi.orderings_tried[smaller],
           "chose %s, smaller %s",
           el_ordering_name(bi.ordering_chosen),
           el_ordering_name(bi.orderings_tried[smaller]));
  double *t = malloc(sizeof(double) * 3 * (size_t)nv),
         *tr = malloc(sizeof(double) * 3 * (size_t)nv);
  double *x = malloc(sizeof(double) * 3 * (size_t)nv),
         *xr = malloc(sizeof(double) * 3 * (size_t)nv);
  for (int v = 0; v < nv; v++) {
    double *tv = t + 3 * (size_t)v;
    memcpy(tv, m.co + 3 * (size_t)v, sizeof(double) * 3);
    if (m.roles[v] == EL_ROLE_HANDLE) {
      tv[2] += 0.3;
      tv[1] += 0.1 * tv[0];
    }
    memcpy(tr + 3 * (size_t)(nv - 1 - v), tv, sizeof(double) * 3);
  }
  TM_STATUS(el_deform(b, t, x, NULL, &e), EL_OK);
  TM_STATUS(el_deform(br, tr, xr, NULL, &e), EL_OK);
  double dmax = 0.0, umax = 0.0;
  for (int v = 0; v < nv; v++) {
    for (int k = 0; k < 3; k++) {
      const double a = x[3 * (size_t)v + k], c = xr[3 * (size_t)(nv - 1 - v) + k];
      dmax = fmax(dmax, fabs(a - c));
      umax = fmax(umax, fabs(a - m.co[3 * (size_t)v + k]));
    }
  }
  ElBindInfo bir;
  el_bind_info(br, &bir);
  /* two exact solves of the bending system (condition number ~ h^-4) agree to its rounding */
  TM_CHECK(dmax <= 1e-9 * umax, "renumbered mesh: %.3g of displacement %.3g", dmax, umax);
  printf(
      "bind of %lld unknowns: AMD %.0f, DISSECT %.0f -> %s (renumbered: -> %s); deform = "
      "renumbered deform to %.1e\n",
      bi.system_size,
      bi.ordering_lnz[0],
      bi.ordering_lnz[1],
      el_ordering_name(bi.ordering_chosen),
      el_ordering_name(bir.ordering_chosen),
      dmax / umax);
  free(t);
  free(tr);
  free(x);
  free(xr);
  el_bind_free(b);
  el_bind_free(br);
  tm_free(&m);
  tm_free(&r);
}

static void test_factor_threads(void)
{
  System s;
  system_build(&s, 120, 90);
  cholmod_factor *L1 = analyze(&s, NULL);
  cholmod_factor *L4 = cholmod_l_copy_factor(L1, &s.cc);
  cholmod_sparse view = *s.sys.M;
  view.stype = 1;
  ElThreads threads;
  el_threads_init(&threads);
  const int levels = omp_get_max_active_levels();
  ElThreadsSaved saved = el_threads_pin(&threads, EL_CHOLMOD_THREADS);
  TM_CHECK(omp_get_max_active_levels() == 0,
           "pinned: max active levels %d",
           omp_get_max_active_levels());
  TM_CHECK(cholmod_l_factorize(&view, L1, &s.cc), "factorize pinned");
  el_threads_restore(&threads, saved);
  TM_CHECK(omp_get_max_active_levels() == levels,
           "restored: max active levels %d, was %d",
           omp_get_max_active_levels(),
           levels);
  /* BLAS pinned to one thread as well (its threads change the bits), CHOLMOD's loops not */
  saved = el_threads_pin(&threads, EL_CHOLMOD_THREADS);
  omp_set_max_active_levels(levels);
  TM_CHECK(cholmod_l_factorize(&view, L4, &s.cc), "factorize with CHOLMOD's own threads");
  el_threads_restore(&threads, saved);
  TM_CHECK(L1->is_super && L4->xsize == L1->xsize &&
               memcmp(L1->x, L4->x, sizeof(double) * L1->xsize) == 0,
           "the pinned factor differs from the unpinned one");
  printf("factor of %lld unknowns (%zu entries): the same bits pinned and unpinned\n",
         s.sys.n,
         L1->xsize);
  cholmod_l_free_factor(&L1, &s.cc);
  cholmod_l_free_factor(&L4, &s.cc);
  system_free(&s);
}

/* The engine's factor (numeric factor allocated before the factorization, its memory
 * advised to huge pages) against CHOLMOD's own allocation, same ordering: the same bits. */
static void test_factor_prealloc(void)
{
  System s;
  system_build(&s, 160, 120);
  ElDirect d;
  ElError e;
  TM_STATUS(el_direct_factor(&d, s.sys.M, 1, &s.cc, &e), EL_OK);
  TM_CHECK(d.kind == EL_DIRECT_CHOLMOD && d.L->is_super, "not a supernodal CHOLMOD factor");
  cholmod_factor *L = analyze(&s, d.L->Perm);
  cholmod_sparse view = *s.sys.M;
  view.stype = 1;
  TM_CHECK(L->xtype == CHOLMOD_PATTERN && cholmod_l_factorize(&view, L, &s.cc), "factorize");
  TM_CHECK(L->xsize == d.L->xsize && memcmp(L->x, d.L->x, sizeof(double) * L->xsize) == 0,
           "the engine's factor differs from CHOLMOD's own of the same ordering");
  printf("factor of %lld unknowns: the engine's preallocated factor has CHOLMOD's bits\n",
         s.sys.n);
  cholmod_l_free_factor(&L, &s.cc);
  el_direct_free(&d, &s.cc);
  system_free(&s);
}

static int same_sparse(const cholmod_sparse *A, const cholmod_sparse *B)
{
  const SuiteSparse_long n = (SuiteSparse_long)A->ncol;
  const SuiteSparse_long *Ap = A->p, *Bp = B->p;
  if (A->ncol != B->ncol || A->nrow != B->nrow || !A->sorted || !B->sorted ||
      memcmp(Ap, Bp, sizeof(SuiteSparse_long) * (size_t)(n + 1)) != 0) {
    return 0;
  }
  return memcmp(A->i, B->i, sizeof(SuiteSparse_long) * (size_t)Ap[n]) == 0 &&
         memcmp(A->x, B->x, sizeof(double) * (size_t)Ap[n]) == 0;
}

/* The triplet assembly the Laplacian used to be built with: weights in corner order. */
static cholmod_sparse *triplet_laplacian(const ElTopology *topo,
                                         const double *co,
                                         ElLaplacian type,
                                         cholmod_common *cc)
{
  const int nv = topo->num_verts;
  cholmod_triplet *T = cholmod_l_allocate_triplet(
      (size_t)nv, (size_t)nv, 6 * (size_t)topo->num_tris + (size_t)nv, 0, CHOLMOD_REAL, cc);
  double *diag = calloc((size_t)nv, sizeof(double));
  SuiteSparse_long *ti = T->i, *tj = T->j;
  double *tx = T->x;
  size_t k = 0;
#define PUT(i_, j_, w_) \
  do { \
    ti[k] = (i_); \
    tj[k] = (j_); \
    tx[k] = (w_); \
    k++; \
    diag[(i_)] -= (w_); \
  } while (0)
  if (type == EL_LAPLACIAN_COTAN) {
    for (int c = 0; c < 3 * topo->num_tris; c++) {
      ElCorner cn;
      if (el_corner(topo, co, c, &cn)) {
        const double w = el_cot(cn.ea, cn.eb);
        PUT(cn.i, cn.j, w);
        PUT(cn.j, cn.i, w);
      }
    }
  }
  else {
    for (int i = 0; i < nv; i++) {
      for (int p = topo->vert_adj_start[i]; p < topo->vert_adj_start[i + 1]; p++) {
        PUT(i, topo->vert_adj[p], 1.0);
      }
    }
  }
#undef PUT
  for (int i = 0; i < nv; i++) {
    if (topo->component[i] >= 0) {
      ti[k] = tj[k] = i;
      tx[k++] = diag[i];
    }
  }
  T->nnz = k;
  cholmod_sparse *L = cholmod_l_triplet_to_sparse(T, 0, cc);
  cholmod_l_free_triplet(&T, cc);
  free(diag);
  return L;
}

static void test_assembly(void)
{
  TmMesh meshes[2] = {tm_grid(40, 30, 2.0, 1.5, 2, 0.25), tm_torus(30, 16, 1.0, 0.3)};
  tm_jitter(&meshes[1], 0.01, 7);
  const ElLaplacian types[2] = {EL_LAPLACIAN_COTAN, EL_LAPLACIAN_CONSTANT};
  for (int mi = 0; mi < 2; mi++) {
    cholmod_common cc;
    el_cholmod_start(&cc);
    const ElMeshInput in = tm_input(&meshes[mi]);
    ElTopology topo;
    ElError e;
    TM_STATUS(el_topology_build(&in, &topo, &e), EL_OK);
    for (int ti = 0; ti < 2; ti++) {
      cholmod_sparse *L = el_build_laplacian(&topo, meshes[mi].co, types[ti], &cc, &e);
      cholmod_sparse *R = triplet_laplacian(&topo, meshes[mi].co, types[ti], &cc);
      TM_CHECK(L && R && same_sparse(L, R),
               "mesh %d Laplacian %d: not the triplet assembly's bits",
               mi,
               (int)types[ti]);
      cholmod_sparse *P = el_sparse_product(L, L, &cc);
      cholmod_sparse *S = cholmod_l_ssmult(L, L, 0, 1, 1, &cc);
      TM_CHECK(P && S && same_sparse(P, S),
               "mesh %d Laplacian %d: L^2 not ssmult's bits",
               mi,
               (int)types[ti]);
      printf("mesh %d, Laplacian %d: L (%ld entries) and L^2 (%ld) bit for bit\n",
             mi,
             (int)types[ti],
             (long)cholmod_l_nnz(L, &cc),
             (long)cholmod_l_nnz(P, &cc));
      cholmod_l_free_sparse(&L, &cc);
      cholmod_l_free_sparse(&R, &cc);
      cholmod_l_free_sparse(&P, &cc);
      cholmod_l_free_sparse(&S, &cc);
    }
    el_topology_free(&topo);
    cholmod_l_finish(&cc);
    tm_free(&meshes[mi]);
  }
}

int main(void)
{
  test_dissect();
  test_bind_dissect();
  test_factor_threads();
  test_factor_prealloc();
  test_assembly();
  printf("test_ordering: all checks passed\n");
  return 0;
}
