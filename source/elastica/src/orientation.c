/*
 * orientation.c - a consistent orientation of the triangles: the sign each used triangle's
 * corner order gets so that, across every manifold edge (exactly two used triangles), the two
 * triangles run through the edge in opposite directions. Found by a breadth-first walk over
 * the manifold edges from the lowest-numbered triangle of each part; then the part is turned
 * over if fewer than half of its triangles kept their own order, so that a part keeps the
 * order most of its faces have (a few reversed faces are repaired, an inner shell ordered
 * inwards on purpose stays so). A consistently ordered mesh gets +1 everywhere. On a
 * non-orientable part (a Moebius strip) the walk keeps the first sign it gives a triangle.
 * Boundary and non-manifold edges join nothing. DEND's corner normals (dend.c) and
 * el_measure's enclosed volume (measure.c) use it.
 */
#include "internal.h"

#include <stdlib.h>
#include <string.h>

/* The triangle across the edge from a to b of triangle t and whether it runs a to b as well
 * (*r_same); -1 unless exactly one other used triangle holds the edge. */
static int across(const ElTopology *topo, int t, int a, int b, int *r_same)
{
  const int *tris = topo->tris;
  int found = -1, count = 0;
  for (int q = topo->vert_corner_start[a]; q < topo->vert_corner_start[a + 1]; q++) {
    const int c = topo->vert_corners[q], u = c / 3, p = c % 3;
    if (u == t || !topo->tri_ok[u]) {
      continue;
    }
    if (tris[3 * u + (p + 1) % 3] == b) {
      found = u;
      *r_same = 1;
      count++;
    }
    else if (tris[3 * u + (p + 2) % 3] == b) {
      found = u;
      *r_same = 0;
      count++;
    }
  }
  return count == 1 ? found : -1;
}

ElStatus el_orient_triangles(const ElTopology *topo, signed char *r_sign, ElError *err)
{
  if (topo->num_tris <= 0) {
    return EL_OK;
  }
  const int nt = topo->num_tris;
  const size_t count = (size_t)nt;
  int *queue = malloc(sizeof(int) * count);
  if (queue == NULL) {
    return el_error_set(err, EL_ERR_NO_MEMORY, "out of memory orienting %d triangles", nt);
  }
  memset(r_sign, 0, count);
  for (int t0 = 0; t0 < nt; t0++) {
    if (r_sign[t0] != 0) {
      continue;
    }
    r_sign[t0] = 1;
    if (!topo->tri_ok[t0]) {
      continue;
    }
    /* the part's triangles are queue[0 .. tail) */
    int head = 0, tail = 0;
    queue[tail++] = t0;
    while (head < tail) {
      const int t = queue[head++];
      for (int k = 0; k < 3; k++) {
        const int a = topo->tris[3 * t + k], b = topo->tris[3 * t + (k + 1) % 3];
        int same = 0;
        const int u = across(topo, t, a, b, &same);
        if (u >= 0 && r_sign[u] == 0) {
          /* the same direction through the edge: u's order is the opposite of t's */
          r_sign[u] = (signed char)(same ? -r_sign[t] : r_sign[t]);
          queue[tail++] = u;
        }
      }
    }
    long kept = 0;
    for (int q = 0; q < tail; q++) {
      kept += r_sign[queue[q]];
    }
    if (kept < 0) {
      for (int q = 0; q < tail; q++) {
        r_sign[queue[q]] = (signed char)-r_sign[queue[q]];
      }
    }
  }
  free(queue);
  return EL_OK;
}
