"""Discrete Elastica against Blender's own Laplacian Deform, in the same Blender binary.

Run by bench/blender_bench.sh inside the patched Blender (--background --factory-startup):

    blender --background --factory-startup --python bench/blender_bench.py -- \
        [--sizes 3762,9602,101714] [--frames 12] [--out FILE.md]

For each bar (the CLI's `elastica generate bar --verts N`, a 1 x 1 x 8.9 box surface grid,
fixed z < 0.15, handle z > 8.65, as in bench/README.md) and for each modifier, a fresh scene
holds one object with the stack [Hook (Handle group, driven by an empty) -> modifier]. The
empty is keyframed from rest to a 90 degree rotation about x (a bend), so every frame moves
the handle. Both modifiers read the handle from their input (the Hook's output):

- Discrete Elastica: bending energy, cotan Laplacian, hard constraints, direct solver
  (the defaults), Fixed and Handle groups;
- Laplacian Deform: its anchors group = Fixed + Handle, Repeat 1 (its default).

Measured, in one run, for each: *bind* = the bind operator plus the first evaluation (Laplacian
Deform builds and factors its system on the first evaluation after Bind; Discrete Elastica
factors in the operator), and the median wall time of `scene.frame_set(f)` over the frames,
minus the same median with the modifier disabled (the Hook and depsgraph cost). Ratios are
taken between the two modifiers of the same run. The two methods are not the same
mathematics (Laplacian Deform: a least-squares membrane with rotated Laplacian coordinates;
Discrete Elastica: the bending energy, exact at the constraints): this compares what an
artist pays per frame and per bind. Sanity checks (they fail the run): no NaN, both move the
free vertices (the last column: the largest displacement from the modifier's input at the last
frame), and the handle and fixed vertices of Discrete Elastica's output equal its input
exactly.

With --detail a third case runs Discrete Elastica in its ARAP mode with exactly 10 iterations
per evaluation (detail_tolerance at its floor, so the stop never comes earlier), and the table
gets the ratio of its net frame time to the linear one's, both on the general path (the Hook
moves the handle): issue 7's "10 ARAP iterations take <= 10x one linear evaluation".
"""
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time

import bpy
import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CLI = os.environ.get("ELASTICA_CLI", os.path.join(ROOT, "build", "elastica"))


def parse_args():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    opts = {"sizes": [3762, 9602, 101714], "frames": 12, "out": None, "detail": False}
    i = 0
    while i < len(argv):
        a = argv[i]
        if a == "--sizes":
            opts["sizes"] = [int(s) for s in argv[i + 1].split(",")]
            i += 2
        elif a == "--frames":
            opts["frames"] = int(argv[i + 1])
            i += 2
        elif a == "--out":
            opts["out"] = argv[i + 1]
            i += 2
        elif a == "--detail":
            opts["detail"] = True
            i += 1
        else:
            raise SystemExit("blender_bench.py: unknown option %r" % a)
    return opts


def read_obj(path):
    verts, faces = [], []
    with open(path) as f:
        for line in f:
            if line.startswith("v "):
                verts.append(tuple(float(x) for x in line.split()[1:4]))
            elif line.startswith("f "):
                faces.append(tuple(int(t.split("/")[0]) - 1 for t in line.split()[1:]))
    return verts, faces


def make_bar(nverts, tmp):
    path = os.path.join(tmp, "bar_%d.obj" % nverts)
    if not os.path.exists(path):
        subprocess.run([CLI, "generate", "bar", "--verts", str(nverts), "--out", path],
                       check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return read_obj(path)


def build_scene(verts, faces, kind, frames):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 1, frames
    me = bpy.data.meshes.new("Bar")
    me.from_pydata(verts, [], faces)
    me.update()
    ob = bpy.data.objects.new("Bar", me)
    scene.collection.objects.link(ob)
    bpy.context.view_layer.objects.active = ob
    ob.select_set(True)
    z = np.array([v[2] for v in verts])
    fixed = np.nonzero(z < 0.15)[0].tolist()
    handle = np.nonzero(z > 8.65)[0].tolist()
    ob.vertex_groups.new(name="Fixed").add(fixed, 1.0, "REPLACE")
    ob.vertex_groups.new(name="Handle").add(handle, 1.0, "REPLACE")
    ob.vertex_groups.new(name="Anchors").add(fixed + handle, 1.0, "REPLACE")

    empty = bpy.data.objects.new("Driver", None)
    empty.location = (0.0, 0.0, 8.8)
    scene.collection.objects.link(empty)
    bpy.context.view_layer.update()
    hook = ob.modifiers.new("Hook", "HOOK")
    hook.object = empty
    hook.vertex_group = "Handle"
    hook.matrix_inverse = empty.matrix_world.inverted()
    empty.keyframe_insert("rotation_euler", frame=1)
    empty.rotation_euler = (math.radians(90.0), 0.0, 0.0)
    empty.keyframe_insert("rotation_euler", frame=frames)

    if kind.startswith("elastica"):
        md = ob.modifiers.new("Elastica", "DISCRETE_ELASTICA")
        md.fixed_vertex_group = "Fixed"
        md.handles.new().vertex_group = "Handle"
        if kind == "elastica-arap":
            md.detail_type = "ARAP"
            md.detail_iterations = 10
            md.detail_tolerance = 1e-9
    else:
        md = ob.modifiers.new("Laplacian", "LAPLACIANDEFORM")
        md.vertex_group = "Anchors"
    scene.frame_set(1)
    return ob, md, fixed, handle


def press_bind(ob, md, kind):
    with bpy.context.temp_override(object=ob, active_object=ob):
        if kind.startswith("elastica"):
            return bpy.ops.object.discrete_elastica_bind(modifier=md.name)
        return bpy.ops.object.laplaciandeform_bind(modifier=md.name)


def eval_coords(ob):
    dg = bpy.context.evaluated_depsgraph_get()
    me = ob.evaluated_get(dg).data
    a = np.empty(len(me.vertices) * 3, dtype=np.float32)
    me.vertices.foreach_get("co", a)
    return a.reshape(-1, 3)


def time_frames(scene, frames):
    times = []
    for f in list(range(2, frames + 1)) + [1]:
        t0 = time.perf_counter()
        scene.frame_set(f)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def run_case(verts, faces, kind, frames):
    ob, md, fixed, handle = build_scene(verts, faces, kind, frames)
    scene = bpy.context.scene
    t0 = time.perf_counter()
    res = press_bind(ob, md, kind)
    scene.frame_set(1)
    _ = eval_coords(ob)
    bind_s = time.perf_counter() - t0
    if res != {"FINISHED"}:
        raise SystemExit("%s: bind did not finish: %r" % (kind, res))
    if kind.startswith("elastica") and (not md.is_bound or md.error_message):
        raise SystemExit("elastica: bind failed: %r" % md.error_message)
    frame_s = time_frames(scene, frames)
    # Sanity at the last frame: finite, and (elastica) exact at the constraints.
    scene.frame_set(frames)
    out = eval_coords(ob)
    md.show_viewport = False
    scene.frame_set(frames)
    inp = eval_coords(ob)
    md.show_viewport = True
    if not np.all(np.isfinite(out)):
        raise SystemExit("%s: non-finite output" % kind)
    moved = float(np.abs(out - inp).max())
    if moved < 0.5:
        raise SystemExit("%s: the free vertices did not follow the handle (%.3g)" % (kind, moved))
    if kind.startswith("elastica"):
        con = fixed + handle
        if not np.array_equal(out[con], inp[con]):
            raise SystemExit("elastica: constrained vertices differ from the input")
    md.show_viewport = False
    base_s = time_frames(scene, frames)
    md.show_viewport = True
    return {"bind": bind_s, "frame": frame_s, "base": base_s, "net": max(frame_s - base_s, 0.0),
            "moved": moved}


def main():
    opts = parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for n in opts["sizes"]:
            verts, faces = make_bar(n, tmp)
            r = {}
            kinds = ("elastica", "laplacian") + (("elastica-arap",) if opts["detail"] else ())
            for kind in kinds:
                print("blender_bench: %d vertices, %s" % (len(verts), kind), file=sys.stderr,
                      flush=True)
                r[kind] = run_case(verts, faces, kind, opts["frames"])
            rows.append((len(verts), r))
    lines = [
        "Blender %s, `--background`; bar of N vertices, Hook -> modifier, %d frames; "
        "times in seconds (frame: median of `frame_set`, net: minus the Hook-only median)."
        % (bpy.app.version_string, opts["frames"]),
        "",
        "| vertices | Elastica bind | Laplacian Deform bind | bind ratio (LD / E) "
        "| Elastica frame (net) | Laplacian Deform frame (net) | frame ratio (LD / E, net) "
        "| Hook-only frame | max move E / LD |",
        "|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for n, r in rows:
        e, l = r["elastica"], r["laplacian"]
        ratio = (l["net"] / e["net"]) if e["net"] > 0 else float("inf")
        lines.append("| %d | %.4f | %.4f | %.2f | %.5f (%.5f) | %.5f (%.5f) | %.2f | %.5f "
                     "| %.2f / %.2f |" % (
                         n, e["bind"], l["bind"], l["bind"] / e["bind"], e["frame"], e["net"],
                         l["frame"], l["net"], ratio, e["base"], e["moved"], l["moved"]))
    if opts["detail"]:
        lines += ["", "| vertices | ARAP bind | ARAP frame, 10 iterations (net) | linear frame (net) "
                  "| ARAP / linear (net) |", "|---:|---:|---:|---:|---:|"]
        for n, r in rows:
            a, e = r["elastica-arap"], r["elastica"]
            lines.append("| %d | %.4f | %.5f (%.5f) | %.5f (%.5f) | %.2f |" % (
                n, a["bind"], a["frame"], a["net"], e["frame"], e["net"],
                a["net"] / e["net"] if e["net"] > 0 else float("inf")))
    text = "\n".join(lines) + "\n"
    print(text)
    if opts["out"]:
        with open(opts["out"], "w") as f:
            f.write(text)


main()
