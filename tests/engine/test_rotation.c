/*
 * test_rotation.c - el_best_rotation (rotation.c), the Kabsch step of the ARAP detail mode.
 *
 * Asserted: for random rotations Q and random edge sets (3-D spread, coplanar as in a flat
 * 1-ring, and with noise), R = Q to 1e-12 when e'_k = Q e_k exactly; R is always a proper
 * rotation (R R^T = I, det R = +1 to 1e-12), also when M = sum e' e^T has det < 0 (a
 * reflected edge set: the best proper rotation is then not the reflection); with noise, R
 * is no worse than Q at fitting the edges; M of rank < 2 (collinear or no edges) gives I.
 * el_best_rotation_near (Newton from a start, el_best_rotation as its fallback) gives
 * el_best_rotation's R to 1e-10 from every start: the answer itself, a start 0.1 or 1 radian
 * away, a random rotation, the answer turned by 180 degrees (a saddle of the fit) and the
 * identity, also for the reflected and rank-deficient cases; el_best_rotation_near4 (four at
 * once, the ARAP local step's) gives the same from the same starts, the same bits in any lane,
 * also with a different fit in every lane; neither stops at a saddle with tr(H) < 0.
 */
#include "internal.h"
#include "testmesh.h"

#include <stdio.h>
#include <string.h>

static unsigned g_rng_state = 12345u;
static double rnd(void)
{
  g_rng_state = g_rng_state * 1664525u + 1013904223u;
  return (double)(g_rng_state >> 8) / (double)(1u << 24) * 2.0 - 1.0;
}

static void random_rotation(double Q[9])
{
  double q[4] = {rnd(), rnd(), rnd(), rnd()};
  const double n = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  for (int k = 0; k < 4; k++) {
    q[k] /= n;
  }
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  const double R[9] = {1 - 2 * (y * y + z * z),
                       2 * (x * y - w * z),
                       2 * (x * z + w * y),
                       2 * (x * y + w * z),
                       1 - 2 * (x * x + z * z),
                       2 * (y * z - w * x),
                       2 * (x * z - w * y),
                       2 * (y * z + w * x),
                       1 - 2 * (x * x + y * y)};
  memcpy(Q, R, sizeof(R));
}

static void mat_vec(const double A[9], const double x[3], double y[3])
{
  for (int i = 0; i < 3; i++) {
    y[i] = A[3 * i] * x[0] + A[3 * i + 1] * x[1] + A[3 * i + 2] * x[2];
  }
}

static void accumulate(double M[9], const double ep[3], const double e[3])
{
  for (int i = 0; i < 3; i++) {
    for (int j = 0; j < 3; j++) {
      M[3 * i + j] += ep[i] * e[j];
    }
  }
}

static void check_proper(const double R[9], const char *what)
{
  for (int i = 0; i < 3; i++) {
    for (int j = 0; j < 3; j++) {
      const double d = R[3 * i] * R[3 * j] + R[3 * i + 1] * R[3 * j + 1] +
                       R[3 * i + 2] * R[3 * j + 2];
      TM_NEAR(d, i == j ? 1.0 : 0.0, 1e-12);
    }
  }
  const double det = R[0] * (R[4] * R[8] - R[5] * R[7]) - R[1] * (R[3] * R[8] - R[5] * R[6]) +
                     R[2] * (R[3] * R[7] - R[4] * R[6]);
  TM_CHECK(fabs(det - 1.0) < 1e-12, "%s: det %g", what, det);
}

static double fit_error(const double R[9], double e[][3], double ep[][3], int n)
{
  double s = 0.0;
  for (int k = 0; k < n; k++) {
    double r[3];
    mat_vec(R, e[k], r);
    for (int c = 0; c < 3; c++) {
      s += (ep[k][c] - r[c]) * (ep[k][c] - r[c]);
    }
  }
  return s;
}

static void mat_mul(const double A[9], const double B[9], double C[9])
{
  for (int i = 0; i < 3; i++) {
    for (int j = 0; j < 3; j++) {
      C[3 * i + j] = A[3 * i] * B[j] + A[3 * i + 1] * B[3 + j] + A[3 * i + 2] * B[6 + j];
    }
  }
}

/* el_best_rotation_near(M, start) == el_best_rotation(M) for the starts listed in the file
 * comment. */
static void check_near(const double M[9], const char *what)
{
  double best[9];
  el_best_rotation(M, best);
  double axis[3] = {rnd(), rnd(), rnd()};
  const double an = sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
  for (int c = 0; c < 3; c++) {
    axis[c] /= an;
  }
  double starts[6][9], T[9];
  memcpy(starts[0], best, sizeof(best));
  el_rotation_axis_angle(axis, 0.1, T);
  mat_mul(best, T, starts[1]);
  el_rotation_axis_angle(axis, 1.0, T);
  mat_mul(best, T, starts[2]);
  random_rotation(starts[3]);
  el_rotation_axis_angle(axis, M_PI, T);
  mat_mul(best, T, starts[4]);
  const double I3[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  memcpy(starts[5], I3, sizeof(I3));
  for (int s = 0; s < 6; s++) {
    double R[9];
    el_best_rotation_near(M, starts[s], R);
    check_proper(R, what);
    for (int i = 0; i < 9; i++) {
      TM_CHECK(fabs(R[i] - best[i]) < 1e-10,
               "%s, start %d: el_best_rotation_near differs by %g",
               what,
               s,
               fabs(R[i] - best[i]));
    }
  }
  /* four at once (el_best_rotation_near4, SIMD lanes): the same rotation from every start,
   * and a lane's result does not depend on its lane or on the other lanes (starts 2 and 3 are
   * in lanes 2, 3 of the first batch and 0, 1 of the second) */
  double R4[2][4][9];
  for (int batch = 0; batch < 2; batch++) {
    const double *Mp[4] = {M, M, M, M}, *R0p[4];
    double *Rp[4];
    for (int l = 0; l < 4; l++) {
      R0p[l] = starts[2 * batch + l];
      Rp[l] = R4[batch][l];
    }
    el_best_rotation_near4(Mp, R0p, Rp);
    for (int l = 0; l < 4; l++) {
      check_proper(R4[batch][l], what);
      for (int i = 0; i < 9; i++) {
        TM_CHECK(fabs(R4[batch][l][i] - best[i]) < 1e-10,
                 "%s, start %d: el_best_rotation_near4 differs by %g",
                 what,
                 2 * batch + l,
                 fabs(R4[batch][l][i] - best[i]));
      }
    }
  }
  TM_CHECK(memcmp(R4[0][2], R4[1][0], sizeof(R4[0][2])) == 0 &&
               memcmp(R4[0][3], R4[1][1], sizeof(R4[0][3])) == 0,
           "%s: el_best_rotation_near4's result depends on the lane",
           what);
  /* in place: R may alias the start */
  double R[9];
  memcpy(R, starts[1], sizeof(R));
  el_best_rotation_near(M, R, R);
  for (int i = 0; i < 9; i++) {
    TM_NEAR(R[i], best[i], 1e-10);
  }
}

int main(void)
{
  for (int trial = 0; trial < 200; trial++) {
    double Q[9];
    random_rotation(Q);
    const int n = 3 + trial % 6;
    const int planar = trial % 3 == 1, noisy = trial % 3 == 2;
    double e[8][3], ep[8][3], M[9] = {0};
    for (int k = 0; k < n; k++) {
      e[k][0] = rnd();
      e[k][1] = rnd();
      e[k][2] = planar ? 0.0 : rnd();
      mat_vec(Q, e[k], ep[k]);
      if (noisy) {
        for (int c = 0; c < 3; c++) {
          ep[k][c] += 0.05 * rnd();
        }
      }
      accumulate(M, ep[k], e[k]);
    }
    double R[9];
    el_best_rotation(M, R);
    check_proper(R, "random");
    if (!noisy) {
      for (int i = 0; i < 9; i++) {
        TM_CHECK(fabs(R[i] - Q[i]) < 1e-12,
                 "trial %d (planar %d): R != Q by %g",
                 trial,
                 planar,
                 fabs(R[i] - Q[i]));
      }
    }
    else {
      TM_CHECK(fit_error(R, e, ep, n) <= fit_error(Q, e, ep, n) + 1e-14,
               "trial %d: R fits worse than Q",
               trial);
    }
    check_near(M, "random");
  }
  /* a reflection: e' = -e (det M < 0); R must be proper and fit at least as well as I */
  {
    double e[4][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 1, 0.5}}, ep[4][3], M[9] = {0};
    for (int k = 0; k < 4; k++) {
      for (int c = 0; c < 3; c++) {
        ep[k][c] = c == 2 ? -e[k][c] : e[k][c]; /* mirror in z */
      }
      accumulate(M, ep[k], e[k]);
    }
    double R[9];
    el_best_rotation(M, R);
    check_proper(R, "reflection");
    const double I3[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    TM_CHECK(fit_error(R, e, ep, 4) <= fit_error(I3, e, ep, 4) + 1e-12, "reflection fit");
    check_near(M, "reflection");
  }
  /* rank < 2: collinear edges and no edges give the identity */
  {
    double M[9] = {0}, R[9];
    const double e[3] = {1, 2, 3}, ep[3] = {-2, 1, 3};
    accumulate(M, ep, e);
    el_best_rotation(M, R);
    for (int i = 0; i < 9; i++) {
      TM_NEAR(R[i], i % 4 == 0 ? 1.0 : 0.0, 0.0);
    }
    check_near(M, "collinear");
    double Z[9] = {0};
    el_best_rotation(Z, R);
    for (int i = 0; i < 9; i++) {
      TM_NEAR(R[i], i % 4 == 0 ? 1.0 : 0.0, 0.0);
    }
    check_near(Z, "no edges");
  }
  /* a saddle with tr(H) < 0 at the start: H = diag(-1e-9, -1, 0.5) at R0 = I, which the
   * division-free pivot tests pass unless tr(H) > 0 is required too; Newton must not stop
   * there (tr(R^T M) = -0.25 at I, 1.75 at the maximum diag(-1, 1, -1)) */
  {
    const double M[9] = {-0.25, 0, 0, 0, 0.75, 0, 0, 0, -0.750000001};
    const double I3[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    double best[9], near[9], four[4][9];
    el_best_rotation(M, best);
    el_best_rotation_near(M, I3, near);
    const double *Mp[4] = {M, M, M, M}, *R0p[4] = {I3, I3, I3, I3};
    double *Rp[4] = {four[0], four[1], four[2], four[3]};
    el_best_rotation_near4(Mp, R0p, Rp);
    for (int i = 0; i < 9; i++) {
      TM_CHECK(fabs(near[i] - best[i]) < 1e-10 && fabs(four[0][i] - best[i]) < 1e-10,
               "saddle start: Newton stopped at a saddle (entry %d: %g, %g against %g)",
               i,
               near[i],
               four[0][i],
               best[i]);
    }
  }
  /* four different fits in the four lanes, then the same fits in the reverse order: each is
   * el_best_rotation's, with the same bits in either lane (a mixed-up lane would show) */
  {
    double Ms[4][9], starts[4][9], R4[4][9], R4r[4][9];
    for (int l = 0; l < 4; l++) {
      double Q[9], T[9], axis[3] = {rnd(), rnd(), rnd()};
      random_rotation(Q);
      memset(Ms[l], 0, sizeof(Ms[l]));
      for (int k = 0; k < 3 + l; k++) {
        double e[3] = {rnd(), rnd(), l == 1 ? 0.0 : rnd()}, ep[3];
        mat_vec(Q, e, ep);
        for (int c = 0; c < 3; c++) {
          ep[c] += 0.05 * rnd();
        }
        accumulate(Ms[l], ep, e);
      }
      const double an = sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
      for (int c = 0; c < 3; c++) {
        axis[c] /= an;
      }
      el_rotation_axis_angle(axis, 0.05 + 0.5 * l, T);
      mat_mul(Q, T, starts[l]);
    }
    const double *Mp[4], *R0p[4], *Mr[4], *R0r[4];
    double *Rp[4], *Rr[4];
    for (int l = 0; l < 4; l++) {
      Mp[l] = Ms[l];
      R0p[l] = starts[l];
      Rp[l] = R4[l];
      Mr[l] = Ms[3 - l];
      R0r[l] = starts[3 - l];
      Rr[l] = R4r[3 - l];
    }
    el_best_rotation_near4(Mp, R0p, Rp);
    el_best_rotation_near4(Mr, R0r, Rr);
    for (int l = 0; l < 4; l++) {
      double best[9];
      el_best_rotation(Ms[l], best);
      for (int i = 0; i < 9; i++) {
        TM_CHECK(fabs(R4[l][i] - best[i]) < 1e-10,
                 "lane %d: el_best_rotation_near4 differs from el_best_rotation by %g",
                 l,
                 fabs(R4[l][i] - best[i]));
      }
      TM_CHECK(memcmp(R4[l], R4r[l], sizeof(R4[l])) == 0,
               "fit %d: a different lane gave different bits",
               l);
    }
  }
  printf("test_rotation: all checks passed\n");
  return 0;
}
