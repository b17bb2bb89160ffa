"""Shared helpers for the Blender regression tests (run inside the patched Blender).

Every test script calls `run(tests)`: each test is a function; a failing assertion prints the
test's name and message and the script exits with status 1 (Blender's --python-exit-code).
"""
import ctypes
import math
import os
import subprocess
import sys
import tempfile
import traceback

import bpy
import bmesh
import numpy as np
from mathutils import Matrix, Vector

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CLI = os.environ.get("ELASTICA_CLI", os.path.join(ROOT, "build", "elastica"))
ARTIFACTS = os.environ.get("ELASTICA_ARTIFACTS", os.path.join(ROOT, "out", "tests"))
os.makedirs(ARTIFACTS, exist_ok=True)


class TestFailure(AssertionError):
    pass


def check(cond, msg):
    if not cond:
        raise TestFailure(msg)


def press_escape():
    """A real Esc key press and release on the X server (XTest), with the pointer over the
    window so that Blender's window receives it (the bind-job test and
    bench/blender_bind_ui.py)."""
    x11 = ctypes.CDLL("libX11.so.6")
    xtst = ctypes.CDLL("libXtst.so.6")
    x11.XOpenDisplay.restype = ctypes.c_void_p
    dpy = x11.XOpenDisplay(None)
    check(dpy, "cannot open the X display")
    dpy = ctypes.c_void_p(dpy)
    xtst.XTestFakeMotionEvent(dpy, -1, 400, 300, 0)
    code = x11.XKeysymToKeycode(dpy, ctypes.c_ulong(0xFF1B))  # XK_Escape
    xtst.XTestFakeKeyEvent(dpy, code, True, 0)
    xtst.XTestFakeKeyEvent(dpy, code, False, 0)
    x11.XFlush(dpy)
    x11.XCloseDisplay(dpy)


def reset_scene():
    bpy.ops.wm.read_factory_settings(use_empty=True)


def grid_bar(name="Bar", nx=10, ny=10, nz=89, size=(1.0, 1.0, 8.9), triangulate=True):
    """A box bar made of a surface grid (by default the thesis's 10x10x89 bar: 3762 vertices)."""
    bm = bmesh.new()
    bmesh.ops.create_cube(bm, size=1.0)
    bmesh.ops.scale(bm, vec=Vector(size), verts=bm.verts)
    # Subdivide each axis by slicing planes (keeps a regular grid on every side).
    for axis, n, length in ((0, nx, size[0]), (1, ny, size[1]), (2, nz, size[2])):
        for k in range(1, n):
            co = Vector((0.0, 0.0, 0.0))
            co[axis] = -length / 2 + length * k / n
            no = Vector((0.0, 0.0, 0.0))
            no[axis] = 1.0
            geom = bm.verts[:] + bm.edges[:] + bm.faces[:]
            bmesh.ops.bisect_plane(bm, geom=geom, plane_co=co, plane_no=no)
    if triangulate:
        bmesh.ops.triangulate(bm, faces=bm.faces[:])
    me = bpy.data.meshes.new(name)
    bm.to_mesh(me)
    bm.free()
    ob = bpy.data.objects.new(name, me)
    bpy.context.scene.collection.objects.link(ob)
    bpy.context.view_layer.objects.active = ob
    ob.select_set(True)
    return ob


def bar_with_driver(nx=3, ny=3, nz=12, size=(1.0, 1.0, 4.0), slab=0.1, triangulate=True):
    """A new scene with a bar along z: group "Fixed" holds the vertices within `slab` of its
    bottom end, group "Handle" those within `slab` of its top end, and an empty "Driver" sits
    at the centre of the top end. Returns (bar, empty, fixed indices, handle indices)."""
    reset_scene()
    ob = grid_bar(nx=nx, ny=ny, nz=nz, size=size, triangulate=triangulate)
    end = size[2] / 2
    fixed = slab_group(ob, "Fixed", 2, "<", -(end - slab))
    handle = slab_group(ob, "Handle", 2, ">", end - slab)
    empty = bpy.data.objects.new("Driver", None)
    empty.location = (0.0, 0.0, end)
    bpy.context.scene.collection.objects.link(empty)
    return ob, empty, fixed, handle


def grid_plane(name="Plane", nx=20, ny=20, size=2.0, quads=True):
    bm = bmesh.new()
    bmesh.ops.create_grid(bm, x_segments=nx, y_segments=ny, size=size / 2)
    if not quads:
        bmesh.ops.triangulate(bm, faces=bm.faces[:])
    me = bpy.data.meshes.new(name)
    bm.to_mesh(me)
    bm.free()
    ob = bpy.data.objects.new(name, me)
    bpy.context.scene.collection.objects.link(ob)
    bpy.context.view_layer.objects.active = ob
    ob.select_set(True)
    return ob


def coords(me):
    a = np.empty(len(me.vertices) * 3, dtype=np.float32)
    me.vertices.foreach_get("co", a)
    return a.reshape(-1, 3).astype(np.float64)


def evaluated_coords(ob):
    dg = bpy.context.evaluated_depsgraph_get()
    ob_eval = ob.evaluated_get(dg)
    me = ob_eval.to_mesh()
    try:
        return coords(me)
    finally:
        ob_eval.to_mesh_clear()


def slab_group(ob, name, axis, op, value):
    """Vertex group of the vertices whose coordinate `axis` satisfies `op value`."""
    idx = []
    for v in ob.data.vertices:
        c = v.co[axis]
        if (op == "<" and c < value) or (op == ">" and c > value):
            idx.append(v.index)
    vg = ob.vertex_groups.new(name=name)
    vg.add(idx, 1.0, "REPLACE")
    return idx


def add_elastica(ob, fixed="Fixed", handle="Handle", handle_object=None, **props):
    """Adds a Discrete Elastica modifier with the Fixed group `fixed` and, when `handle` is
    given, one handle: the group `handle` moved by `handle_object`."""
    bpy.context.view_layer.objects.active = ob
    bpy.ops.object.modifier_add(type="DISCRETE_ELASTICA")
    md = ob.modifiers[-1]
    check(md.type == "DISCRETE_ELASTICA", "modifier_add did not add a Discrete Elastica")
    check(len(md.handles) == 0, "a new modifier has handles: %d" % len(md.handles))
    if fixed:
        md.fixed_vertex_group = fixed
    if handle:
        add_handle(md, handle, handle_object)
    for k, v in props.items():
        setattr(md, k, v)
    return md


def add_handle(md, group, obj=None):
    """Appends a handle (vertex group `group`, moved by `obj`) to the modifier's list."""
    h = md.handles.new()
    h.vertex_group = group
    check(h.vertex_group == group, "handle group %r not set (%r)" % (group, h.vertex_group))
    if obj is not None:
        h.object = obj
    return h


def bind(ob, md):
    """Presses Bind (or Unbind). Returns the operator's result set, or the error message it
    reported (a failed bind reports an error, which bpy raises as RuntimeError)."""
    bpy.context.view_layer.objects.active = ob
    with bpy.context.temp_override(object=ob, active_object=ob):
        try:
            return bpy.ops.object.discrete_elastica_bind(modifier=md.name)
        except RuntimeError as e:
            return str(e)


def write_obj(path, ob):
    """Writes the object's base mesh as triangles (its loop triangles), coordinates exact."""
    me = ob.data
    me.calc_loop_triangles()
    with open(path, "w") as f:
        for v in me.vertices:
            f.write("v %.9g %.9g %.9g\n" % tuple(v.co))
        for t in me.loop_triangles:
            f.write("f %d %d %d\n" % (t.vertices[0] + 1, t.vertices[1] + 1, t.vertices[2] + 1))


def read_obj_vertices(path):
    out = []
    with open(path) as f:
        for line in f:
            if line.startswith("v "):
                out.append([float(x) for x in line.split()[1:4]])
    return np.array(out, dtype=np.float64)


def write_indices(path, idx):
    with open(path, "w") as f:
        f.write("\n".join(str(i) for i in idx) + "\n")


def cli_deform(ob, fixed_idx, handle_idx, matrix, extra=()):
    """Runs the engine's CLI on the object's base mesh with the given handle matrix (object
    space, applied to the handle rest positions); returns the deformed positions."""
    check(os.path.exists(CLI), "CLI not found at %s (build the engine first)" % CLI)
    with tempfile.TemporaryDirectory() as d:
        rest = os.path.join(d, "rest.obj")
        out = os.path.join(d, "out.obj")
        fi = os.path.join(d, "fixed.txt")
        hi = os.path.join(d, "handle.txt")
        write_obj(rest, ob)
        write_indices(fi, fixed_idx)
        write_indices(hi, handle_idx)
        m = " ".join("%.9g" % matrix[r][c] for r in range(4) for c in range(4))
        cmd = [CLI, "deform", "--in", rest, "--out", out, "--fixed-indices", fi,
               "--handle-indices", hi, "--handle-matrix", m] + list(extra)
        p = subprocess.run(cmd, capture_output=True, text=True)
        check(p.returncode == 0, "CLI failed (%d): %s\n%s" % (p.returncode, " ".join(cmd), p.stderr))
        return read_obj_vertices(out)


def rel_err(a, b):
    scale = max(np.abs(b).max(), 1e-30)
    return float(np.abs(a - b).max() / scale)


def disp_err(a, b, rest):
    """Largest difference of `a` and `b`, relative to the largest displacement of `b` from
    `rest` (so a bound says how well the motion, not the coordinates, agrees)."""
    scale = max(np.abs(b - rest).max(), 1e-30)
    return float(np.abs(a - b).max() / scale)


def run(tests):
    failed = 0
    for t in tests:
        name = t.__name__
        try:
            t()
            print("PASS %s" % name, flush=True)
        except Exception as e:  # noqa: BLE001 - report every failure, keep going
            failed += 1
            print("FAIL %s: %s" % (name, e), flush=True)
            traceback.print_exc()
    print("%d passed, %d failed" % (len(tests) - failed, failed), flush=True)
    if failed:
        sys.exit(1)
