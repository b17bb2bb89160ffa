/*
 * testmesh.h - tiny shared support for the engine tests: test meshes and assert macros.
 *
 * Meshes are returned in a TmMesh that owns its arrays (free with tm_free). roles are
 * allocated and set to EL_ROLE_FREE for every vertex; weights are NULL (= 1). Triangles
 * are wound counter-clockwise seen from outside (closed meshes) or from +z (grids).
 * tm_input() gives an ElMeshInput view of a TmMesh (borrowed pointers, no copy).
 *
 * Assert macros print "file:line: message" to stderr and exit(1) on failure:
 *   TM_CHECK(cond, fmt, ...)       cond must hold; printf-style explanation
 *   TM_NEAR(a, b, tol)             |a - b| <= tol
 *   TM_STATUS(expr, status)        the ElStatus expression equals status
 */
#ifndef TESTMESH_H
#define TESTMESH_H

#include "elastica.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

typedef struct TmMesh {
  int num_verts, num_tris;
  double *co;           /* 3 * num_verts */
  int *tris;            /* 3 * num_tris */
  unsigned char *roles; /* num_verts, all EL_ROLE_FREE initially */
  double *weights;      /* NULL unless the test sets it (tm_free frees it) */
} TmMesh;

/* Grid plane of nx by ny vertices (nx, ny >= 2) covering [0, size_x] x [0, size_y] at
 * z = 0; every quad is split by its diagonal (i,j)-(i+1,j+1). With bumps > 0 and
 * bump_height != 0, z gets bumps x bumps Gaussian bumps of that height, centred on a
 * regular lattice, width (std dev) 0.15 * min(size) / bumps. Vertex (i, j) has index
 * j * nx + i. */
TmMesh tm_grid(int nx, int ny, double size_x, double size_y, int bumps, double bump_height);

/* Icosahedron centred at the origin subdivided `level` times (each triangle into 4, new
 * vertices projected to the sphere) of radius r: 10 * 4^level + 2 vertices. */
TmMesh tm_icosphere(int level, double r);

/* Closed box surface ("bar") [0, sx] x [0, sy] x [0, sz] with nx, ny, nz segments along
 * each axis (>= 1); shared edge and corner vertices are merged. */
TmMesh tm_box_bar(int nx, int ny, int nz, double sx, double sy, double sz);

/* Torus of nu x nv vertices (>= 3 each) about the z axis, radii R (tube centre) and r
 * (tube); vertex (i, j) at angle 2 pi i / nu around z and 2 pi j / nv around the tube has
 * index j * nu + i, and every quad is split by its diagonal (i, j)-(i+1, j+1), so every
 * vertex has exactly 6 neighbours. */
TmMesh tm_torus(int nu, int nv, double R, double r);

/* Two triangles forming the unit square in z = 0 (vertices 0..3: (0,0), (1,0), (1,1),
 * (0,1); triangles 0 1 2 and 0 2 3) plus vertex 4 at (2, 2, 0) in no triangle (loose). */
TmMesh tm_two_tris_loose(void);

/* View of m as engine input (roles and weights included). */
ElMeshInput tm_input(const TmMesh *m);

/* Frees the arrays of m and zeroes it. */
void tm_free(TmMesh *m);

/* Deep copy (exits on out-of-memory). */
TmMesh tm_copy(const TmMesh *m);

/* a's vertices and triangles, then b's moved by shift (its indices after a's), roles of both,
 * no weights: a mesh of two unconnected parts (exits on out-of-memory). */
TmMesh tm_concat(const TmMesh *a, const TmMesh *b, const double shift[3]);

/* Fills every vertex with a deterministic pseudo-random displacement of up to `amount`
 * in each coordinate (a fixed pseudo-random sequence chosen by `stream`, so tests are
 * reproducible). */
void tm_jitter(TmMesh *m, double amount, unsigned stream);
/* Reverses the corner order of every `every`-th triangle (from triangle 0). */
void tm_reverse_triangles(TmMesh *m, int every);

#define TM_CHECK(cond, ...) \
  do { \
    if (!(cond)) { \
      fprintf(stderr, "%s:%d: check failed: %s: ", __FILE__, __LINE__, #cond); \
      fprintf(stderr, __VA_ARGS__); \
      fprintf(stderr, "\n"); \
      exit(1); \
    } \
  } while (0)

#define TM_NEAR(a, b, tol) \
  do { \
    const double tm_a_ = (a), tm_b_ = (b), tm_t_ = (tol); \
    if (!(fabs(tm_a_ - tm_b_) <= tm_t_)) { \
      fprintf(stderr, \
              "%s:%d: %s = %.17g, %s = %.17g, differ by %.3g > %.3g\n", \
              __FILE__, \
              __LINE__, \
              #a, \
              tm_a_, \
              #b, \
              tm_b_, \
              fabs(tm_a_ - tm_b_), \
              tm_t_); \
      exit(1); \
    } \
  } while (0)

#define TM_STATUS(expr, status) \
  do { \
    const ElStatus tm_s_ = (expr), tm_e_ = (status); \
    if (tm_s_ != tm_e_) { \
      fprintf(stderr, \
              "%s:%d: %s returned %s, expected %s\n", \
              __FILE__, \
              __LINE__, \
              #expr, \
              el_status_name(tm_s_), \
              el_status_name(tm_e_)); \
      exit(1); \
    } \
  } while (0)

#endif /* TESTMESH_H */
