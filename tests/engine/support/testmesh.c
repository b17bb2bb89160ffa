/* testmesh.c - see testmesh.h. */
#include "testmesh.h"

#include <string.h>

static void *tm_alloc(size_t n)
{
  void *p = calloc(n > 0 ? n : 1, 1);
  if (p == NULL) {
    fprintf(stderr, "testmesh: out of memory (%zu bytes)\n", n);
    exit(1);
  }
  return p;
}

static TmMesh tm_new(int nv, int nt)
{
  TmMesh m;
  m.num_verts = nv;
  m.num_tris = nt;
  m.co = tm_alloc(3 * (size_t)nv * sizeof(double));
  m.tris = tm_alloc(3 * (size_t)nt * sizeof(int));
  m.roles = tm_alloc((size_t)nv);
  m.weights = NULL;
  return m;
}

void tm_free(TmMesh *m)
{
  if (m == NULL) {
    return;
  }
  free(m->co);
  free(m->tris);
  free(m->roles);
  free(m->weights);
  memset(m, 0, sizeof(*m));
}

TmMesh tm_concat(const TmMesh *a, const TmMesh *b, const double shift[3])
{
  TmMesh c = tm_new(a->num_verts + b->num_verts, a->num_tris + b->num_tris);
  memcpy(c.co, a->co, 3 * (size_t)a->num_verts * sizeof(double));
  for (int i = 0; i < 3 * b->num_verts; i++) {
    c.co[3 * a->num_verts + i] = b->co[i] + shift[i % 3];
  }
  memcpy(c.tris, a->tris, 3 * (size_t)a->num_tris * sizeof(int));
  for (int i = 0; i < 3 * b->num_tris; i++) {
    c.tris[3 * a->num_tris + i] = b->tris[i] + a->num_verts;
  }
  memcpy(c.roles, a->roles, (size_t)a->num_verts);
  memcpy(c.roles + a->num_verts, b->roles, (size_t)b->num_verts);
  return c;
}

TmMesh tm_copy(const TmMesh *m)
{
  TmMesh c = tm_new(m->num_verts, m->num_tris);
  memcpy(c.co, m->co, 3 * (size_t)m->num_verts * sizeof(double));
  memcpy(c.tris, m->tris, 3 * (size_t)m->num_tris * sizeof(int));
  memcpy(c.roles, m->roles, (size_t)m->num_verts);
  if (m->weights != NULL) {
    c.weights = tm_alloc((size_t)m->num_verts * sizeof(double));
    memcpy(c.weights, m->weights, (size_t)m->num_verts * sizeof(double));
  }
  return c;
}

ElMeshInput tm_input(const TmMesh *m)
{
  ElMeshInput in = {0};
  in.num_verts = m->num_verts;
  in.rest_co = m->co;
  in.num_tris = m->num_tris;
  in.tris = m->tris;
  in.roles = m->roles;
  in.weights = m->weights;
  return in;
}

TmMesh tm_grid(int nx, int ny, double size_x, double size_y, int bumps, double bump_height)
{
  if (nx < 2 || ny < 2) {
    fprintf(stderr, "tm_grid: nx and ny must be >= 2\n");
    exit(1);
  }
  TmMesh m = tm_new(nx * ny, 2 * (nx - 1) * (ny - 1));
  const double smin = size_x < size_y ? size_x : size_y;
  const double sigma = bumps > 0 ? 0.15 * smin / bumps : 1.0;
  for (int j = 0; j < ny; j++) {
    for (int i = 0; i < nx; i++) {
      double *p = m.co + 3 * (size_t)(j * nx + i);
      p[0] = size_x * i / (nx - 1);
      p[1] = size_y * j / (ny - 1);
      p[2] = 0.0;
      for (int by = 0; by < bumps; by++) {
        for (int bx = 0; bx < bumps; bx++) {
          const double cx = size_x * (bx + 0.5) / bumps, cy = size_y * (by + 0.5) / bumps;
          const double dx = p[0] - cx, dy = p[1] - cy;
          p[2] += bump_height * exp(-(dx * dx + dy * dy) / (2.0 * sigma * sigma));
        }
      }
    }
  }
  int t = 0;
  for (int j = 0; j + 1 < ny; j++) {
    for (int i = 0; i + 1 < nx; i++) {
      const int a = j * nx + i, b = a + 1, c = a + nx + 1, d = a + nx;
      int *tv = m.tris + 3 * (size_t)t;
      tv[0] = a;
      tv[1] = b;
      tv[2] = c;
      tv[3] = a;
      tv[4] = c;
      tv[5] = d;
      t += 2;
    }
  }
  return m;
}

/* ---- icosphere ---------------------------------------------------------------------- */

typedef struct EdgeMid {
  int a, b, mid;
} EdgeMid;

/* Midpoint vertex of edge (a, b), created once; linear probing hash table. */
static int ico_midpoint(EdgeMid *table, size_t cap, double *co, int *nv, int a, int b, double r)
{
  if (a > b) {
    const int t = a;
    a = b;
    b = t;
  }
  size_t h = ((size_t)a * 73856093u ^ (size_t)b * 19349663u) % cap;
  while (table[h].mid >= 0) {
    if (table[h].a == a && table[h].b == b) {
      return table[h].mid;
    }
    h = (h + 1) % cap;
  }
  const int v = (*nv)++;
  double *p = co + 3 * (size_t)v;
  const double *pa = co + 3 * (size_t)a, *pb = co + 3 * (size_t)b;
  double len = 0.0;
  for (int k = 0; k < 3; k++) {
    p[k] = 0.5 * (pa[k] + pb[k]);
    len += p[k] * p[k];
  }
  len = sqrt(len);
  for (int k = 0; k < 3; k++) {
    p[k] *= r / len;
  }
  table[h].a = a;
  table[h].b = b;
  table[h].mid = v;
  return v;
}

TmMesh tm_icosphere(int level, double r)
{
  int nv_final = 12, nt_final = 20;
  for (int l = 0; l < level; l++) {
    nv_final += 3 * nt_final / 2;
    nt_final *= 4;
  }
  TmMesh m = tm_new(nv_final, nt_final);
  const double g = (1.0 + sqrt(5.0)) / 2.0;
  const double base[12][3] = {{-1, g, 0},
                              {1, g, 0},
                              {-1, -g, 0},
                              {1, -g, 0},
                              {0, -1, g},
                              {0, 1, g},
                              {0, -1, -g},
                              {0, 1, -g},
                              {g, 0, -1},
                              {g, 0, 1},
                              {-g, 0, -1},
                              {-g, 0, 1}};
  const int faces[20][3] = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                            {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                            {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                            {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  const double blen = sqrt(1.0 + g * g);
  for (int v = 0; v < 12; v++) {
    for (int k = 0; k < 3; k++) {
      m.co[3 * v + k] = base[v][k] * r / blen;
    }
  }
  memcpy(m.tris, faces, sizeof(faces));
  int nv = 12, nt = 20;
  int *next = tm_alloc(3 * (size_t)nt_final * sizeof(int));
  for (int l = 0; l < level; l++) {
    const size_t cap = 4 * (size_t)nt + 7;
    EdgeMid *table = tm_alloc(cap * sizeof(EdgeMid));
    for (size_t i = 0; i < cap; i++) {
      table[i].mid = -1;
    }
    for (int t = 0; t < nt; t++) {
      const int a = m.tris[3 * t], b = m.tris[3 * t + 1], c = m.tris[3 * t + 2];
      const int ab = ico_midpoint(table, cap, m.co, &nv, a, b, r);
      const int bc = ico_midpoint(table, cap, m.co, &nv, b, c, r);
      const int ca = ico_midpoint(table, cap, m.co, &nv, c, a, r);
      const int quad[12] = {a, ab, ca, b, bc, ab, c, ca, bc, ab, bc, ca};
      memcpy(next + 12 * (size_t)t, quad, sizeof(quad));
    }
    free(table);
    nt *= 4;
    memcpy(m.tris, next, 3 * (size_t)nt * sizeof(int));
  }
  free(next);
  return m;
}

/* ---- torus -------------------------------------------------------------------------- */

TmMesh tm_torus(int nu, int nv, double R, double r)
{
  if (nu < 3 || nv < 3) {
    fprintf(stderr, "tm_torus: segment counts must be >= 3\n");
    exit(1);
  }
  TmMesh m = tm_new(nu * nv, 2 * nu * nv);
  for (int j = 0; j < nv; j++) {
    const double b = 2.0 * M_PI * j / nv;
    for (int i = 0; i < nu; i++) {
      const double a = 2.0 * M_PI * i / nu;
      double *p = m.co + 3 * ((size_t)j * nu + i);
      p[0] = (R + r * cos(b)) * cos(a);
      p[1] = (R + r * cos(b)) * sin(a);
      p[2] = r * sin(b);
      m.roles[j * nu + i] = EL_ROLE_FREE;
    }
  }
  int *t = m.tris;
  for (int j = 0; j < nv; j++) {
    for (int i = 0; i < nu; i++) {
      const int v00 = j * nu + i, v10 = j * nu + (i + 1) % nu;
      const int v01 = ((j + 1) % nv) * nu + i, v11 = ((j + 1) % nv) * nu + (i + 1) % nu;
      const int q[6] = {v00, v10, v11, v00, v11, v01};
      memcpy(t, q, sizeof(q));
      t += 6;
    }
  }
  return m;
}

/* ---- box bar ------------------------------------------------------------------------ */

TmMesh tm_box_bar(int nx, int ny, int nz, double sx, double sy, double sz)
{
  if (nx < 1 || ny < 1 || nz < 1) {
    fprintf(stderr, "tm_box_bar: segment counts must be >= 1\n");
    exit(1);
  }
  const int px = nx + 1, py = ny + 1, pz = nz + 1;
  const size_t nlattice = (size_t)px * py * pz;
  int *id = tm_alloc(nlattice * sizeof(int));
  for (size_t i = 0; i < nlattice; i++) {
    id[i] = -1;
  }
  int nv = 0;
  for (int k = 0; k < pz; k++) {
    for (int j = 0; j < py; j++) {
      for (int i = 0; i < px; i++) {
        if (i == 0 || i == nx || j == 0 || j == ny || k == 0 || k == nz) {
          id[((size_t)k * py + j) * px + i] = nv++;
        }
      }
    }
  }
  const int nt = 4 * (nx * ny + ny * nz + nx * nz);
  TmMesh m = tm_new(nv, nt);
  for (int k = 0; k < pz; k++) {
    for (int j = 0; j < py; j++) {
      for (int i = 0; i < px; i++) {
        const int v = id[((size_t)k * py + j) * px + i];
        if (v >= 0) {
          m.co[3 * (size_t)v + 0] = sx * i / nx;
          m.co[3 * (size_t)v + 1] = sy * j / ny;
          m.co[3 * (size_t)v + 2] = sz * k / nz;
        }
      }
    }
  }
  /* Each face: axis `n` fixed at lattice value `fixed`, (u, w) the two other axes such
   * that u x w points outward. */
  int t = 0;
  const int cnt[3] = {nx, ny, nz};
  for (int axis = 0; axis < 3; axis++) {
    for (int side = 0; side < 2; side++) {
      int u = (axis + 1) % 3, w = (axis + 2) % 3; /* u x w = +axis */
      if (side == 0) {
        const int tmp = u;
        u = w;
        w = tmp;
      }
      const int fixed = side == 0 ? 0 : cnt[axis];
      for (int b = 0; b < cnt[w]; b++) {
        for (int a = 0; a < cnt[u]; a++) {
          int q[4];
          const int du[4] = {0, 1, 1, 0}, dw[4] = {0, 0, 1, 1};
          for (int c = 0; c < 4; c++) {
            int ijk[3];
            ijk[axis] = fixed;
            ijk[u] = a + du[c];
            ijk[w] = b + dw[c];
            q[c] = id[((size_t)ijk[2] * py + ijk[1]) * px + ijk[0]];
          }
          int *tv = m.tris + 3 * (size_t)t;
          tv[0] = q[0];
          tv[1] = q[1];
          tv[2] = q[2];
          tv[3] = q[0];
          tv[4] = q[2];
          tv[5] = q[3];
          t += 2;
        }
      }
    }
  }
  free(id);
  return m;
}

TmMesh tm_two_tris_loose(void)
{
  TmMesh m = tm_new(5, 2);
  const double co[15] = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 2, 2, 0};
  const int tris[6] = {0, 1, 2, 0, 2, 3};
  memcpy(m.co, co, sizeof(co));
  memcpy(m.tris, tris, sizeof(tris));
  return m;
}

void tm_reverse_triangles(TmMesh *m, int every)
{
  for (int t = 0; t < m->num_tris; t += every) {
    const int tmp = m->tris[3 * t + 1];
    m->tris[3 * t + 1] = m->tris[3 * t + 2];
    m->tris[3 * t + 2] = tmp;
  }
}

void tm_jitter(TmMesh *m, double amount, unsigned stream)
{
  unsigned s = stream * 2654435761u + 1u;
  for (int i = 0; i < 3 * m->num_verts; i++) {
    s = s * 1664525u + 1013904223u;                         /* LCG */
    const double u = (double)(s >> 8) / (double)(1u << 24); /* [0, 1) */
    m->co[i] += amount * (2.0 * u - 1.0);
  }
}
