"""Draws the middle cross-section of the bent bar, rest and deformed, as an SVG (no Blender,
no numpy): what Preserve Volume does to a bent tube.

    python3 demo/volume_sections.py BAR.off OUT.svg LABEL=DIR/arap.pos... [--title TEXT]

BAR.off is the rest bar (along z); each LABEL=FILE is one result, FILE the positions that
elastica_detail_bench --write-positions writes (3 doubles a vertex, this machine's byte order,
checked against the vertex count). The section is the ring of rest vertices nearest the middle
height. Each deformed ring is drawn in its own plane (Newell's normal), its first axis towards
the ring's vertices that lay on the rest bar's +x side, its second the normal times the first,
about its own centroid, so rings of different results line up. The legend gives each ring's
area over the rest ring's (the shoelace formula in that plane).
"""
import math
import os
import struct
import sys


def read_off_vertices(path):
    with open(path) as f:
        words = []
        for line in f:
            line = line.split("#", 1)[0].strip()
            if line:
                words.extend(line.split())
    if not words or words[0] != "OFF":
        raise SystemExit("%s: not an OFF file" % path)
    nv = int(words[1])
    co = [float(w) for w in words[4:4 + 3 * nv]]
    if len(co) != 3 * nv:
        raise SystemExit("%s: %d coordinates for %d vertices" % (path, len(co), nv))
    return [tuple(co[3 * i:3 * i + 3]) for i in range(nv)]


def read_positions(path, nv):
    size = os.path.getsize(path)
    if size != 24 * nv:
        raise SystemExit("%s: %d bytes, expected %d (3 doubles for each of %d vertices)"
                         % (path, size, 24 * nv, nv))
    with open(path, "rb") as f:
        data = struct.unpack("=%dd" % (3 * nv), f.read())
    if not all(math.isfinite(x) for x in data):
        raise SystemExit("%s: non-finite positions" % path)
    return [tuple(data[3 * i:3 * i + 3]) for i in range(nv)]


def sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def unit(a):
    n = math.sqrt(dot(a, a))
    return (a[0] / n, a[1] / n, a[2] / n)


def centroid(points):
    n = float(len(points))
    return tuple(sum(p[k] for p in points) / n for k in range(3))


def middle_ring(rest):
    """The rest vertices of the grid plane nearest the middle height, in angular order."""
    zs = sorted(set(round(p[2], 9) for p in rest))
    mid = 0.5 * (zs[0] + zs[-1])
    z = min(zs, key=lambda v: abs(v - mid))
    ring = [i for i, p in enumerate(rest) if abs(p[2] - z) < 1e-7]
    c = centroid([rest[i] for i in ring])
    ring.sort(key=lambda i: math.atan2(rest[i][1] - c[1], rest[i][0] - c[0]))
    return ring, c


def section(points, plus_x):
    """2D coordinates of a closed ring of 3D points in its own plane (see the docstring)."""
    c = centroid(points)
    n = (0.0, 0.0, 0.0)
    for k in range(len(points)):
        a, b = sub(points[k], c), sub(points[(k + 1) % len(points)], c)
        n = tuple(n[j] + cross(a, b)[j] for j in range(3))
    n = unit(n)
    d = centroid([points[k] for k in plus_x])
    e1 = sub(d, c)
    e1 = unit(sub(e1, tuple(dot(e1, n) * n[j] for j in range(3))))
    e2 = cross(n, e1)
    return [(dot(sub(p, c), e1), dot(sub(p, c), e2)) for p in points]


def area(poly):
    return 0.5 * abs(sum(poly[k][0] * poly[(k + 1) % len(poly)][1] -
                         poly[(k + 1) % len(poly)][0] * poly[k][1] for k in range(len(poly))))


def main(argv):
    if len(argv) < 3:
        raise SystemExit(__doc__)
    title = ""
    if "--title" in argv:
        k = argv.index("--title")
        title = argv[k + 1]
        argv = argv[:k] + argv[k + 2:]
    rest = read_off_vertices(argv[0])
    ring, c = middle_ring(rest)
    half = max(abs(rest[i][0] - c[0]) for i in ring)
    plus_x = [k for k, i in enumerate(ring) if rest[i][0] - c[0] > 0.4 * half]
    rings = [("rest", section([rest[i] for i in ring], plus_x), "#888888", "6,4")]
    colors = ["#c0392b", "#2471a3", "#1e8449", "#7d3c98"]
    for k, spec in enumerate(argv[2:]):
        label, path = spec.split("=", 1)
        pos = read_positions(path, len(rest))
        rings.append((label, section([pos[i] for i in ring], plus_x), colors[k % len(colors)], ""))
    a0 = area(rings[0][1])
    extent = max(max(abs(x), abs(y)) for _, poly, _, _ in rings for x, y in poly) * 1.1
    size, margin, legend, width = 420, 20, 22 * len(rings) + 40, 560
    scale = (size - 2 * margin) / (2 * extent)
    out = ['<svg xmlns="http://www.w3.org/2000/svg" width="%d" height="%d" '
           'font-family="sans-serif" font-size="13">' % (width, size + legend),
           '<rect width="100%" height="100%" fill="white"/>']
    if title:
        out.append('<text x="%d" y="16" font-weight="bold">%s</text>' % (margin, title))
    for label, poly, color, dash in rings:
        pts = " ".join("%.2f,%.2f" % (width / 2 + scale * x, size / 2 + 10 - scale * y)
                       for x, y in poly)
        out.append('<polygon points="%s" fill="none" stroke="%s" stroke-width="2"%s/>'
                   % (pts, color, ' stroke-dasharray="%s"' % dash if dash else ""))
    for k, (label, poly, color, dash) in enumerate(rings):
        y = size + 20 + 22 * k
        out.append('<line x1="%d" y1="%d" x2="%d" y2="%d" stroke="%s" stroke-width="2"%s/>'
                   % (margin, y - 4, margin + 30, y - 4, color,
                      ' stroke-dasharray="%s"' % dash if dash else ""))
        out.append('<text x="%d" y="%d">%s: section area %.3f of the rest</text>'
                   % (margin + 40, y, label, area(poly) / a0))
    out.append("</svg>")
    with open(argv[1], "w") as f:
        f.write("\n".join(out) + "\n")
    for label, poly, _, _ in rings:
        print("%s: middle section area %.4f of the rest" % (label, area(poly) / a0))


if __name__ == "__main__":
    main(sys.argv[1:])
