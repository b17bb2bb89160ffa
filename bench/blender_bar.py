"""The bar mesh the Blender benchmarks share (bench/blender_bench.py, bench/blender_bind_ui.py).

bar_obj(cli, nverts, folder) writes `elastica generate bar --verts N` as an OBJ in folder
(once) and reads it; make_mesh(verts, tris) makes a Blender mesh of the triangles, filled
with foreach_set (from_pydata takes minutes at 1M vertices).
"""
import os
import subprocess

import bpy
import numpy as np


def read_obj(path):
    """The vertices (n x 3) and triangles (m x 3, 0-based) of the CLI's OBJ of triangles,
    with numpy (1M vertices in a few seconds)."""
    with open(path) as f:
        lines = f.read().split("\n")
    v = np.array([ln.split()[1:4] for ln in lines if ln.startswith("v ")], dtype=np.float64)
    t = np.array([[p.split("/")[0] for p in ln.split()[1:]] for ln in lines
                  if ln.startswith("f ")], dtype=np.int64) - 1
    if t.ndim != 2 or t.shape[1] != 3:
        raise SystemExit("blender_bar.py: expected triangles in %s" % path)
    return v, t


def make_mesh(verts, tris, name="Bar", validate=True):
    """A mesh of triangles, filled with foreach_set."""
    me = bpy.data.meshes.new(name)
    me.vertices.add(len(verts))
    me.vertices.foreach_set("co", verts.astype(np.float32).ravel())
    me.loops.add(3 * len(tris))
    me.loops.foreach_set("vertex_index", tris.astype(np.int32).ravel())
    me.polygons.add(len(tris))
    me.polygons.foreach_set("loop_start", np.arange(0, 3 * len(tris), 3, dtype=np.int32))
    me.polygons.foreach_set("loop_total", np.full(len(tris), 3, dtype=np.int32))
    me.update(calc_edges=True)
    if validate:
        me.validate()
    return me


def bar_obj(cli, nverts, folder):
    """The path of the bar's OBJ (generated once) and its (vertices, triangles)."""
    path = os.path.join(folder, "bar_%d.obj" % nverts)
    if not os.path.exists(path):
        subprocess.run([cli, "generate", "bar", "--verts", str(nverts), "--out", path],
                       check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return path, read_obj(path)
