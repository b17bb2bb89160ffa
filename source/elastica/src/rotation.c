/*
 * rotation.c - el_best_rotation: the rotation R that best maps a set of rest edges onto
 * their deformed images, R = argmin_R sum_k |e'_k - R e_k|^2 over proper rotations, given
 * M = sum_k e'_k e_k^T (the Kabsch / orthogonal Procrustes problem).
 *
 * With the SVD M = U S V^T (singular values descending), R = U diag(1, 1, det(U V^T)) V^T.
 * The SVD comes from the symmetric eigen-decomposition M^T M = V S^2 V^T (cyclic Jacobi
 * rotations, which converge for every symmetric 3 x 3 matrix), u_k = M v_k / s_k for the two
 * largest singular values, and u_3 = u_1 x u_2. With V made proper (det V = +1), that u_3
 * is the Kabsch-corrected third column whatever the sign of det M, and it also completes U
 * when M has rank 2 (the edges of a flat 1-ring are coplanar, so M is rank 2 there). When
 * the second singular value is not above EL_ROT_RANK_TOL times the first (a collapsed or
 * degenerate 1-ring) there is no defined rotation and R = I.
 *
 * el_best_rotation_near reaches the same rotation from a nearby start R0 (the previous
 * iteration's, in ARAP's local step) by Newton's method on SO(3): with B = R0^T M and
 * R = R0 exp([t]x), f(t) = tr(R^T M) = tr B + g.t - t^T H t / 2 + O(|t|^3), where
 * g = axial(B - B^T) and H = tr(B) I - sym(B), so t = H^-1 g. The step is applied through the
 * Cayley map of t / 2, which is exactly orthogonal and equals exp([t]x) to second order, so
 * the convergence stays quadratic. A stationary point of f with H positive definite is a
 * strict local maximum, and tr(R^T M) has no local maximum on SO(3) but the global one, so
 * when the iteration ends there the result is el_best_rotation's (to round-off). When it does
 * not (H not positive definite, as at a start about 180 degrees away or for a rank-deficient M,
 * or no convergence within EL_ROT_NEWTON_STEPS steps) it falls back to el_best_rotation.
 * el_best_rotation_near4 takes two steps in each of four lanes at once, and a lane that has
 * not converged after them goes on here (so up to 2 + EL_ROT_NEWTON_STEPS steps).
 */
#include "internal.h"
#include "vec3.h"

#include <math.h>
#include <string.h>

#define EL_ROT_RANK_TOL 1.0e-10
/* Newton's method: at most this many steps; converged when the step's angle is below
 * EL_ROT_NEWTON_TOL radians (the error after it is of the order of its square, about 1e-12
 * radians, against the 1e-4 of the bounding box the iteration stops at); H counts as
 * positive definite when every pivot of its LDL^T exceeds EL_ROT_PIVOT_TOL tr(H). */
#define EL_ROT_NEWTON_STEPS 4
#define EL_ROT_NEWTON_TOL 1.0e-6
#define EL_ROT_PIVOT_TOL 1.0e-8

/* Eigen-decomposition of the symmetric 3 x 3 matrix A (row-major, overwritten): on return
 * A's diagonal holds the eigenvalues and the columns of V the eigenvectors. */
static void jacobi3(double A[9], double V[9])
{
  static const double I3[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  memcpy(V, I3, sizeof(I3));
  for (int sweep = 0; sweep < 50; sweep++) {
    const double off = A[1] * A[1] + A[2] * A[2] + A[5] * A[5];
    const double diag = A[0] * A[0] + A[4] * A[4] + A[8] * A[8];
    if (off <= 1e-30 * diag || off == 0.0) {
      break;
    }
    for (int p = 0; p < 2; p++) {
      for (int q = p + 1; q < 3; q++) {
        const double apq = A[3 * p + q];
        if (apq == 0.0) {
          continue;
        }
        const double theta = (A[3 * q + q] - A[3 * p + p]) / (2.0 * apq);
        const double t = (theta >= 0.0 ? 1.0 : -1.0) / (fabs(theta) + sqrt(theta * theta + 1.0));
        const double c = 1.0 / sqrt(t * t + 1.0), s = t * c;
        /* A <- J^T A J, J the rotation in the (p, q) plane */
        for (int k = 0; k < 3; k++) {
          const double akp = A[3 * k + p], akq = A[3 * k + q];
          A[3 * k + p] = c * akp - s * akq;
          A[3 * k + q] = s * akp + c * akq;
        }
        for (int k = 0; k < 3; k++) {
          const double apk = A[3 * p + k], aqk = A[3 * q + k];
          A[3 * p + k] = c * apk - s * aqk;
          A[3 * q + k] = s * apk + c * aqk;
        }
        for (int k = 0; k < 3; k++) {
          const double vkp = V[3 * k + p], vkq = V[3 * k + q];
          V[3 * k + p] = c * vkp - s * vkq;
          V[3 * k + q] = s * vkp + c * vkq;
        }
      }
    }
  }
}

void el_best_rotation(const double M[9], double R[9])
{
  static const double I3[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  double A[9], V[9];
  for (int i = 0; i < 3; i++) {
    for (int j = 0; j < 3; j++) {
      A[3 * i + j] = M[i] * M[j] + M[3 + i] * M[3 + j] + M[6 + i] * M[6 + j]; /* M^T M */
    }
  }
  jacobi3(A, V);
  /* order the eigenpairs descending */
  int idx[3] = {0, 1, 2};
  for (int a = 0; a < 2; a++) {
    for (int b = a + 1; b < 3; b++) {
      if (A[4 * idx[b]] > A[4 * idx[a]]) {
        const int t = idx[a];
        idx[a] = idx[b];
        idx[b] = t;
      }
    }
  }
  const double s1 = sqrt(fmax(A[4 * idx[0]], 0.0)), s2 = sqrt(fmax(A[4 * idx[1]], 0.0));
  if (!(s1 > 0.0) || !(s2 > EL_ROT_RANK_TOL * s1) || !isfinite(s1)) {
    memcpy(R, I3, sizeof(I3));
    return;
  }
  double v[3][3], u[3][3];
  for (int k = 0; k < 3; k++) {
    for (int r = 0; r < 3; r++) {
      v[k][r] = V[3 * r + idx[k]];
    }
  }
  /* proper V: v3 = v1 x v2 */
  el_v3_cross(v[0], v[1], v[2]);
  const double sk[2] = {s1, s2};
  for (int k = 0; k < 2; k++) {
    for (int r = 0; r < 3; r++) {
      u[k][r] = (M[3 * r] * v[k][0] + M[3 * r + 1] * v[k][1] + M[3 * r + 2] * v[k][2]) / sk[k];
    }
  }
  /* re-orthonormalize u2 against u1 (round-off when s2 << s1) */
  const double d12 = el_v3_dot(u[0], u[1]);
  for (int r = 0; r < 3; r++) {
    u[1][r] -= d12 * u[0][r];
  }
  const double n1 = sqrt(el_v3_dot(u[0], u[0])), n2 = sqrt(el_v3_dot(u[1], u[1]));
  if (!(n1 > 0.0) || !(n2 > 0.0)) {
    memcpy(R, I3, sizeof(I3));
    return;
  }
  for (int r = 0; r < 3; r++) {
    u[0][r] /= n1;
    u[1][r] /= n2;
  }
  el_v3_cross(u[0], u[1], u[2]);
  for (int i = 0; i < 3; i++) {
    for (int j = 0; j < 3; j++) {
      R[3 * i + j] = u[0][i] * v[0][j] + u[1][i] * v[1][j] + u[2][i] * v[2][j];
    }
  }
}

/* R = A B (row-major 3 x 3; R may not alias A or B). */
static void mat3_mul(const double A[9], const double B[9], double R[9])
{
  for (int i = 0; i < 3; i++) {
    for (int j = 0; j < 3; j++) {
      R[3 * i + j] = A[3 * i] * B[j] + A[3 * i + 1] * B[3 + j] + A[3 * i + 2] * B[6 + j];
    }
  }
}

/* Rows of R made orthonormal and right-handed (Gram-Schmidt, third row the cross product):
 * keeps round-off from building up over a long chain of warm starts. Returns 0 if a row
 * vanishes. */
static int reorthonormalize(double R[9])
{
  double *r0 = R, *r1 = R + 3, *r2 = R + 6;
  const double n0 = sqrt(el_v3_dot(r0, r0));
  if (!(n0 > 0.0)) {
    return 0;
  }
  for (int k = 0; k < 3; k++) {
    r0[k] *= 1.0 / n0;
  }
  const double d = el_v3_dot(r0, r1);
  for (int k = 0; k < 3; k++) {
    r1[k] -= d * r0[k];
  }
  const double n1 = sqrt(el_v3_dot(r1, r1));
  if (!(n1 > 0.0)) {
    return 0;
  }
  for (int k = 0; k < 3; k++) {
    r1[k] *= 1.0 / n1;
  }
  el_v3_cross(r0, r1, r2);
  return 1;
}

/* One Newton step at R (see the file comment): the step t solving H t = g, H = tr(B) I -
 * sym(B), B = R^T M, by the adjugate (one division). H counts as positive definite when the
 * pivots of its LDL^T, h00, m2 / h00 and det / m2 (m2 the leading 2 x 2 minor), all exceed
 * EL_ROT_PIVOT_TOL tr(H) > 0; the tests are written without the divisions, which is the same
 * once tr(H) > 0 is required (then h00 > 0 and m2 > 0; without it an H with two negative
 * pivots and tr(H) <= 0 would pass). Returns 0 if H is not positive definite. */
static int newton_step(const double M[9], const double R[9], double t[3])
{
  double B[9];
  for (int i = 0; i < 3; i++) {
    for (int j = 0; j < 3; j++) {
      B[3 * i + j] = R[i] * M[j] + R[3 + i] * M[3 + j] + R[6 + i] * M[6 + j]; /* R^T M */
    }
  }
  const double g[3] = {B[7] - B[5], B[2] - B[6], B[3] - B[1]};
  const double tr = B[0] + B[4] + B[8];
  /* H (symmetric): diagonal tr - B_ii, off-diagonal -(B_ij + B_ji) / 2 */
  const double h00 = tr - B[0], h11 = tr - B[4], h22 = tr - B[8];
  const double h01 = -0.5 * (B[1] + B[3]), h02 = -0.5 * (B[2] + B[6]), h12 = -0.5 * (B[5] + B[7]);
  const double tol = EL_ROT_PIVOT_TOL * (h00 + h11 + h22);
  /* the adjugate (cofactors) of H */
  const double a00 = h11 * h22 - h12 * h12, a01 = h02 * h12 - h01 * h22,
               a02 = h01 * h12 - h02 * h11, a11 = h00 * h22 - h02 * h02,
               a12 = h01 * h02 - h00 * h12, m2 = h00 * h11 - h01 * h01;
  const double det = h00 * a00 + h01 * a01 + h02 * a02;
  if (!(tol > 0.0) || !(h00 > tol) || !(m2 > tol * h00) || !(det > tol * m2)) {
    return 0;
  }
  const double inv = 1.0 / det;
  t[0] = (a00 * g[0] + a01 * g[1] + a02 * g[2]) * inv;
  t[1] = (a01 * g[0] + a11 * g[1] + a12 * g[2]) * inv;
  t[2] = (a02 * g[0] + a12 * g[1] + m2 * g[2]) * inv;
  return 1;
}

void el_best_rotation_near(const double M[9], const double R0[9], double R[9])
{
  double cur[9], next[9];
  memcpy(cur, R0, sizeof(cur));
  for (int step = 0; step < EL_ROT_NEWTON_STEPS; step++) {
    double t[3];
    if (!newton_step(M, cur, t)) {
      break;
    }
    /* C = cay(w), w = t / 2: I + 2 / (1 + |w|^2) ([w]x + [w]x^2) */
    const double w[3] = {0.5 * t[0], 0.5 * t[1], 0.5 * t[2]};
    const double ww = w[0] * w[0] + w[1] * w[1] + w[2] * w[2];
    if (!isfinite(ww)) {
      break;
    }
    const double c = 2.0 / (1.0 + ww);
    const double C[9] = {1.0 + c * (w[0] * w[0] - ww),
                         c * (w[0] * w[1] - w[2]),
                         c * (w[0] * w[2] + w[1]),
                         c * (w[1] * w[0] + w[2]),
                         1.0 + c * (w[1] * w[1] - ww),
                         c * (w[1] * w[2] - w[0]),
                         c * (w[2] * w[0] - w[1]),
                         c * (w[2] * w[1] + w[0]),
                         1.0 + c * (w[2] * w[2] - ww)};
    mat3_mul(cur, C, next);
    memcpy(cur, next, sizeof(cur));
    if (4.0 * ww <= EL_ROT_NEWTON_TOL * EL_ROT_NEWTON_TOL) {
      /* converged at a point where H was positive definite: the maximum */
      if (reorthonormalize(cur)) {
        memcpy(R, cur, sizeof(cur));
        return;
      }
      break;
    }
  }
  el_best_rotation(M, R);
}

/* Four rotations at once, one per lane of a vector of 4 doubles (GCC's vector extensions:
 * SSE2 pairs on any x86-64, one AVX register where the target_clones below picks AVX2). The
 * lanes are independent and every operation is the same IEEE operation in each lane, so a
 * vertex's rotation does not depend on which lane or batch it is in. */
typedef double ElDouble4 __attribute__((vector_size(32)));
typedef long long ElMask4 __attribute__((vector_size(32)));

/* newton_step on 4 lanes (SoA: M[a], R[a] hold entry a of each lane's matrix), applied
 * through the Cayley map: R <- R cay(t / 2). *r_ok &= the lanes where H was positive
 * definite; *r_ww = |t / 2|^2. Lanes that fail carry garbage, which the caller discards.
 * Inlined into its caller, so that the vectors never cross a call (whose ABI would differ
 * between the clones). */
static inline __attribute__((always_inline)) void newton_step4(const ElDouble4 M[9],
                                                               ElDouble4 R[9],
                                                               ElDouble4 *r_ww,
                                                               ElMask4 *r_ok)
{
  ElDouble4 B[9];
  for (int i = 0; i < 3; i++) {
    for (int j = 0; j < 3; j++) {
      B[3 * i + j] = R[i] * M[j] + R[3 + i] * M[3 + j] + R[6 + i] * M[6 + j];
    }
  }
  const ElDouble4 g0 = B[7] - B[5], g1 = B[2] - B[6], g2 = B[3] - B[1];
  const ElDouble4 tr = B[0] + B[4] + B[8];
  const ElDouble4 h00 = tr - B[0], h11 = tr - B[4], h22 = tr - B[8];
  const ElDouble4 h01 = -0.5 * (B[1] + B[3]), h02 = -0.5 * (B[2] + B[6]),
                  h12 = -0.5 * (B[5] + B[7]);
  const ElDouble4 tol = EL_ROT_PIVOT_TOL * (h00 + h11 + h22);
  const ElDouble4 a00 = h11 * h22 - h12 * h12, a01 = h02 * h12 - h01 * h22,
                  a02 = h01 * h12 - h02 * h11, a11 = h00 * h22 - h02 * h02,
                  a12 = h01 * h02 - h00 * h12, m2 = h00 * h11 - h01 * h01;
  const ElDouble4 det = h00 * a00 + h01 * a01 + h02 * a02;
  const ElMask4 ok = (tol > 0.0) & (h00 > tol) & (m2 > tol * h00) & (det > tol * m2);
  *r_ok &= ok;
  /* 1 in the lanes that failed, so that no lane divides by zero (a collapsed 1-ring has
   * M = 0): their results are discarded anyway, and a run with floating-point traps (Blender's
   * --debug-fpe) must not stop on them */
  const ElDouble4 one = {1.0, 1.0, 1.0, 1.0};
  const ElDouble4 det_safe = (ElDouble4)(((ElMask4)det & ok) | ((ElMask4)one & ~ok));
  const ElDouble4 inv = 1.0 / det_safe;
  /* w = t / 2 */
  const ElDouble4 w0 = 0.5 * ((a00 * g0 + a01 * g1 + a02 * g2) * inv),
                  w1 = 0.5 * ((a01 * g0 + a11 * g1 + a12 * g2) * inv),
                  w2 = 0.5 * ((a02 * g0 + a12 * g1 + m2 * g2) * inv);
  const ElDouble4 ww = w0 * w0 + w1 * w1 + w2 * w2;
  const ElDouble4 c = 2.0 / (1.0 + ww);
  const ElDouble4 C[9] = {1.0 + c * (w0 * w0 - ww),
                          c * (w0 * w1 - w2),
                          c * (w0 * w2 + w1),
                          c * (w1 * w0 + w2),
                          1.0 + c * (w1 * w1 - ww),
                          c * (w1 * w2 - w0),
                          c * (w2 * w0 - w1),
                          c * (w2 * w1 + w0),
                          1.0 + c * (w2 * w2 - ww)};
  ElDouble4 next[9];
  for (int i = 0; i < 3; i++) {
    for (int j = 0; j < 3; j++) {
      next[3 * i + j] = R[3 * i] * C[j] + R[3 * i + 1] * C[3 + j] + R[3 * i + 2] * C[6 + j];
    }
  }
  memcpy(R, next, sizeof(next));
  *r_ww = ww;
}

/* An AVX2 clone beside the default one, picked at load time (an ifunc), where the compiler
 * and the object format can do it: GCC or Clang on x86-64 ELF. Both clones do the same IEEE
 * operations (the engine builds with -ffp-contract=off, so neither fuses a multiply-add). */
#if defined(__x86_64__) && defined(__ELF__) && (defined(__GNUC__) || defined(__clang__))
#  define EL_ROT_CLONES __attribute__((target_clones("avx2", "default")))
#else
#  define EL_ROT_CLONES
#endif

EL_ROT_CLONES void el_best_rotation_near4(const double *const M[4],
                                          const double *const R0[4],
                                          double *const R[4])
{
  ElDouble4 m[9], r[9];
  for (int a = 0; a < 9; a++) {
    for (int l = 0; l < 4; l++) {
      m[a][l] = M[l][a];
      r[a][l] = R0[l][a];
    }
  }
  /* two steps, then converged where the second was below EL_ROT_NEWTON_TOL (as in
   * el_best_rotation_near, whose loop most vertices leave after its second step) */
  ElDouble4 ww;
  ElMask4 ok = {-1, -1, -1, -1};
  newton_step4(m, r, &ww, &ok);
  newton_step4(m, r, &ww, &ok);
  const ElMask4 pd = ok;
  ok &= 4.0 * ww <= EL_ROT_NEWTON_TOL * EL_ROT_NEWTON_TOL;
  /* round-off away from orthogonality, removed to second order by one Newton-Schulz step
   * R <- R + R (I - R^T R) / 2 (the Cayley steps are orthogonal but rounded; the rotations
   * are the next iteration's starts, so the error would otherwise build up) */
  ElDouble4 E[9];
  for (int i = 0; i < 3; i++) {
    for (int j = 0; j < 3; j++) {
      E[3 * i + j] = (i == j ? 1.0 : 0.0) -
                     (r[i] * r[j] + r[3 + i] * r[3 + j] + r[6 + i] * r[6 + j]);
    }
  }
  ElDouble4 out4[9];
  for (int i = 0; i < 3; i++) {
    for (int j = 0; j < 3; j++) {
      out4[3 * i + j] = r[3 * i + j] + 0.5 * (r[3 * i] * E[j] + r[3 * i + 1] * E[3 + j] +
                                              r[3 * i + 2] * E[6 + j]);
    }
  }
  for (int l = 0; l < 4; l++) {
    if (ok[l]) {
      for (int a = 0; a < 9; a++) {
        R[l][a] = out4[a][l];
      }
    }
    else {
      /* not converged: on from where the two steps got to if H stayed positive definite
       * (el_best_rotation_near's own steps, and its fallback), else from R0 */
      double from[9];
      for (int a = 0; a < 9; a++) {
        from[a] = pd[l] ? out4[a][l] : R0[l][a];
      }
      el_best_rotation_near(M[l], from, R[l]);
    }
  }
}

void el_rotation_axis_angle(const double n[3], double angle, double R[9])
{
  const double c = cos(angle), s = sin(angle), C = 1.0 - c;
  R[0] = c + n[0] * n[0] * C;
  R[1] = n[0] * n[1] * C - n[2] * s;
  R[2] = n[0] * n[2] * C + n[1] * s;
  R[3] = n[1] * n[0] * C + n[2] * s;
  R[4] = c + n[1] * n[1] * C;
  R[5] = n[1] * n[2] * C - n[0] * s;
  R[6] = n[2] * n[0] * C - n[1] * s;
  R[7] = n[2] * n[1] * C + n[0] * s;
  R[8] = c + n[2] * n[2] * C;
}
