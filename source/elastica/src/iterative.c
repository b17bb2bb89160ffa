/*
 * iterative.c - the thesis's iterative solvers (GMRES, LSQR; thesis IV.2), with every workspace
 * allocated at bind.
 *
 * Hard constraints: restarted GMRES(m), m = min(50, n), right-preconditioned with the
 * Jacobi (diagonal) preconditioner M = diag(A): it solves A M^-1 y = b, x = M^-1 y, so the
 * residual it minimizes is the true residual b - A x. Arnoldi by modified Gram-Schmidt,
 * Givens rotations for the small least-squares problem.
 *
 * Soft constraints: LSQR (Paige & Saunders 1982) on the square penalized system S d = rhs.
 * Solving S itself (not the thesis's stacked [A; sqrt(lambda) I_c] system, and not the
 * squared normal equations) gives the same vector as the direct soft solution.
 *
 * Both: stop when the relative residual |b - A x| / |b| <= tolerance (checked on the true
 * residual at every restart, so an estimate drifting from the truth cannot stop them
 * early) or after max_iterations iterations per coordinate (an iteration is one
 * multiplication by A, plus one by A^T for LSQR). A zero right-hand side returns x = 0
 * exactly (targets at rest reproduce the rest shape whatever the warm start). The warm
 * start is the previous solution of the same handle, held by the caller in x.
 *
 * Sparse products run on the cholmod_sparse CSC arrays directly (csc.c), no allocation.
 */
#include "solver.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define EL_GMRES_RESTART 50

void el_iterative_free(ElIterative *it)
{
  if (it == NULL) {
    return;
  }
  free(it->inv_diag);
  free(it->V);
  free(it->H);
  free(it->cs);
  free(it->sn);
  free(it->g);
  free(it->y);
  free(it->w);
  free(it->z);
  free(it->u);
  free(it->v);
  free(it->p);
  free(it->r);
  memset(it, 0, sizeof(*it));
}

static double *alloc_doubles(size_t count, size_t *bytes)
{
  *bytes += sizeof(double) * (count > 0 ? count : 1);
  return malloc(sizeof(double) * (count > 0 ? count : 1));
}

ElStatus el_iterative_setup(ElIterative *it,
                            const cholmod_sparse *A,
                            int lsqr,
                            double tolerance,
                            int max_iterations,
                            ElError *err)
{
  memset(it, 0, sizeof(*it));
  it->method = lsqr ? 1 : 0;
  it->n = (int)A->nrow;
  it->A = A;
  it->tolerance = tolerance;
  it->max_iterations = max_iterations;
  const size_t n = (size_t)it->n;
  int ok = 1;
  it->w = alloc_doubles(n, &it->bytes);
  it->z = alloc_doubles(n, &it->bytes);
  ok = it->w && it->z;
  if (!lsqr) {
    it->m = it->n < EL_GMRES_RESTART ? it->n : EL_GMRES_RESTART;
    if (it->m < 1) {
      it->m = 1;
    }
    const size_t m = (size_t)it->m;
    it->inv_diag = alloc_doubles(n, &it->bytes);
    it->V = alloc_doubles(n * (m + 1), &it->bytes);
    it->H = alloc_doubles((m + 1) * m, &it->bytes);
    it->cs = alloc_doubles(m, &it->bytes);
    it->sn = alloc_doubles(m, &it->bytes);
    it->g = alloc_doubles(m + 1, &it->bytes);
    it->y = alloc_doubles(m, &it->bytes);
    ok = ok && it->inv_diag && it->V && it->H && it->cs && it->sn && it->g && it->y;
    if (ok) {
      el_csc_diag(A, it->inv_diag);
      for (size_t i = 0; i < n; i++) {
        const double dgi = it->inv_diag[i];
        it->inv_diag[i] = (dgi != 0.0 && isfinite(dgi)) ? 1.0 / dgi : 1.0;
      }
    }
  }
  else {
    it->u = alloc_doubles(n, &it->bytes);
    it->v = alloc_doubles(n, &it->bytes);
    it->p = alloc_doubles(n, &it->bytes);
    it->r = alloc_doubles(n, &it->bytes);
    ok = ok && it->u && it->v && it->p && it->r;
  }
  if (!ok) {
    const size_t bytes = it->bytes;
    el_iterative_free(it);
    return el_error_set(err,
                        EL_ERR_NO_MEMORY,
                        "out of memory allocating the %s workspace (%zu bytes)",
                        lsqr ? "LSQR" : "GMRES",
                        bytes);
  }
  return EL_OK;
}

static double norm2(const double *a, size_t n)
{
  return sqrt(el_dot(a, a, n));
}

/* r = b - A x, returns |r| */
static double residual(
    const cholmod_sparse *A, const double *b, const double *x, double *r, size_t n)
{
  el_csc_mul(A, x, r);
  for (size_t i = 0; i < n; i++) {
    r[i] = b[i] - r[i];
  }
  return norm2(r, n);
}

/* One coordinate of GMRES(m). Returns the iterations done; *r_rel the true relative
 * residual. */
static int gmres_solve(ElIterative *it, const double *b, double *x, double *r_rel)
{
  const size_t n = (size_t)it->n, m = (size_t)it->m;
  const cholmod_sparse *A = it->A;
  double *V = it->V, *H = it->H, *w = it->w, *z = it->z;
  const double bnorm = norm2(b, n);
  if (bnorm == 0.0) {
    memset(x, 0, sizeof(double) * n);
    *r_rel = 0.0;
    return 0;
  }
  int total = 0;
  double rel = 0.0;
  for (;;) {
    const double beta = residual(A, b, x, V, n); /* V[:,0] = r */
    rel = beta / bnorm;
    if (rel <= it->tolerance || total >= it->max_iterations || !isfinite(rel)) {
      break;
    }
    for (size_t i = 0; i < n; i++) {
      V[i] /= beta;
    }
    memset(it->g, 0, sizeof(double) * (m + 1));
    it->g[0] = beta;
    size_t j = 0;
    while (j < m && total < it->max_iterations) {
      double *vj = V + j * n, *vn = V + (j + 1) * n;
      for (size_t i = 0; i < n; i++) {
        z[i] = it->inv_diag[i] * vj[i];
      }
      el_csc_mul(A, z, w);
      double *hj = H + j * (m + 1); /* column j of H, (m + 1) entries */
      for (size_t i = 0; i <= j; i++) {
        const double *vi = V + i * n;
        const double h = el_dot(w, vi, n);
        hj[i] = h;
        for (size_t k = 0; k < n; k++) {
          w[k] -= h * vi[k];
        }
      }
      const double hn = norm2(w, n);
      hj[j + 1] = hn;
      if (hn > 0.0) {
        for (size_t k = 0; k < n; k++) {
          vn[k] = w[k] / hn;
        }
      }
      /* apply the previous rotations, then a new one zeroing hj[j + 1] */
      for (size_t i = 0; i < j; i++) {
        const double t = it->cs[i] * hj[i] + it->sn[i] * hj[i + 1];
        hj[i + 1] = -it->sn[i] * hj[i] + it->cs[i] * hj[i + 1];
        hj[i] = t;
      }
      const double den = hypot(hj[j], hj[j + 1]);
      const double c = den > 0.0 ? hj[j] / den : 1.0;
      const double s = den > 0.0 ? hj[j + 1] / den : 0.0;
      it->cs[j] = c;
      it->sn[j] = s;
      hj[j] = den;
      hj[j + 1] = 0.0;
      it->g[j + 1] = -s * it->g[j];
      it->g[j] = c * it->g[j];
      total++;
      j++;
      if (fabs(it->g[j]) <= it->tolerance * bnorm || hn == 0.0) {
        break;
      }
    }
    /* back substitution H(0:j, 0:j) y = g, then x += M^-1 V y */
    for (size_t ii = j; ii-- > 0;) {
      double s = it->g[ii];
      for (size_t k = ii + 1; k < j; k++) {
        s -= H[k * (m + 1) + ii] * it->y[k];
      }
      const double hii = H[ii * (m + 1) + ii];
      it->y[ii] = hii != 0.0 ? s / hii : 0.0;
    }
    memset(z, 0, sizeof(double) * n);
    for (size_t k = 0; k < j; k++) {
      const double yk = it->y[k];
      const double *vk = V + k * n;
      for (size_t i = 0; i < n; i++) {
        z[i] += yk * vk[i];
      }
    }
    for (size_t i = 0; i < n; i++) {
      x[i] += it->inv_diag[i] * z[i];
    }
  }
  *r_rel = rel;
  return total;
}

/* One coordinate of LSQR on the square system, restarted from the true residual whenever
 * the estimate claims convergence that the true residual does not confirm. */
static int lsqr_solve(ElIterative *it, const double *b, double *x, double *r_rel)
{
  const size_t n = (size_t)it->n;
  const cholmod_sparse *A = it->A;
  double *u = it->u, *v = it->v, *wd = it->p, *dx = it->r, *tmp = it->z;
  const double bnorm = norm2(b, n);
  if (bnorm == 0.0) {
    memset(x, 0, sizeof(double) * n);
    *r_rel = 0.0;
    return 0;
  }
  int total = 0;
  double rel = 0.0;
  for (;;) {
    double beta = residual(A, b, x, u, n);
    rel = beta / bnorm;
    if (rel <= it->tolerance || total >= it->max_iterations || !isfinite(rel)) {
      break;
    }
    for (size_t i = 0; i < n; i++) {
      u[i] /= beta;
    }
    el_csc_mul_t(A, u, v);
    double alpha = norm2(v, n);
    if (alpha == 0.0) {
      break; /* A^T r = 0 with r != 0: no progress possible (singular system) */
    }
    for (size_t i = 0; i < n; i++) {
      v[i] /= alpha;
      wd[i] = v[i];
      dx[i] = 0.0;
    }
    double phibar = beta, rhobar = alpha;
    while (total < it->max_iterations) {
      /* bidiagonalization: beta u = A v - alpha u ; alpha v = A^T u - beta v */
      el_csc_mul(A, v, tmp);
      for (size_t i = 0; i < n; i++) {
        u[i] = tmp[i] - alpha * u[i];
      }
      beta = norm2(u, n);
      if (beta > 0.0) {
        for (size_t i = 0; i < n; i++) {
          u[i] /= beta;
        }
        el_csc_mul_t(A, u, tmp);
        for (size_t i = 0; i < n; i++) {
          v[i] = tmp[i] - beta * v[i];
        }
        alpha = norm2(v, n);
        if (alpha > 0.0) {
          for (size_t i = 0; i < n; i++) {
            v[i] /= alpha;
          }
        }
      }
      else {
        alpha = 0.0;
      }
      /* plane rotation eliminating beta */
      const double rho = hypot(rhobar, beta);
      const double c = rhobar / rho, s = beta / rho;
      const double theta = s * alpha;
      rhobar = -c * alpha;
      const double phi = c * phibar;
      phibar = s * phibar;
      const double t1 = phi / rho, t2 = -theta / rho;
      for (size_t i = 0; i < n; i++) {
        dx[i] += t1 * wd[i];
        wd[i] = v[i] + t2 * wd[i];
      }
      total++;
      if (phibar <= it->tolerance * bnorm || beta == 0.0 || alpha == 0.0) {
        break;
      }
    }
    for (size_t i = 0; i < n; i++) {
      x[i] += dx[i];
    }
  }
  *r_rel = rel;
  return total;
}

void el_iterative_solve(ElIterative *it, const double *b, double *x, ElIterativeResult *res)
{
  const size_t n = (size_t)it->n;
  if (n == 0) {
    return;
  }
  for (int k = 0; k < 3; k++) {
    double rel = 0.0;
    const int iters = it->method == 0 ? gmres_solve(it, b + k * n, x + k * n, &rel) :
                                        lsqr_solve(it, b + k * n, x + k * n, &rel);
    res->iterations += iters;
    if (!(rel <= res->residual)) {
      res->residual = rel; /* also propagates NaN */
    }
    if (!(rel <= it->tolerance)) {
      res->converged = 0;
    }
  }
}
