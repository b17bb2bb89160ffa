"""Discrete Elastica against Blender's own Laplacian Deform, in the same Blender binary.

Run by bench/blender_bench.sh inside the patched Blender (--background --factory-startup):

    blender --background --factory-startup --python bench/blender_bench.py -- \
        [--sizes 3762,25378,101714,399024,999192] [--frames 12] [--out FILE.md] \
        [--laplacian-max-verts N] [--detail [--detail-rounds R]]

For each bar (the CLI's `elastica generate bar --verts N`: the same 1 x 1 x 8.9 box surface
grid, refined, fixed z < 0.15, handle z > 8.65, as in bench/README.md) a fresh scene holds one
object with the stack [Hook (Handle group, driven by an empty) -> modifier]. The empty is
keyframed from rest to a 90 degree rotation about x (a bend), so every frame moves the handle.

- Discrete Elastica (bending energy, cotan Laplacian, hard constraints, direct solver: the
  defaults), bound once, then timed on both of its paths with the same motion:
  *general*: the Hook moves the handle (the handle has no object): a solve per frame;
  *fast*: the Hook at strength 0 (it moves nothing), the handle's object is the empty: the
  basis combination, no solve.
- Laplacian Deform: its anchors group = Fixed + Handle, Repeat 1 (its default), the Hook on.

Measured, in one run, for each: *bind* = the bind operator plus the first evaluation (Laplacian
Deform builds and factors its system on the first evaluation after Bind; Discrete Elastica
factors in the operator) and the process's peak resident memory during it (VmHWM, reset
before the bind; and its growth over the resident memory before); the median wall time of
`scene.frame_set(f)` over the frames, minus the same median with the modifier disabled (the
Hook left on, at strength 0 for the fast path: the depsgraph's and a deform stack's own
cost), the *net* time per frame (the fast path's two medians over 4 passes: it is small next
to that cost); and the modifier's own wall time per evaluation (its `last_evaluation_time`,
median over the same frames), which the frame-time difference measures too, with the noise of
Blender's own cost (tens to hundreds of ms at 400k-1M) in it. Also: a plain copy (numpy, so memcpy) of the
bytes the fast path streams (its basis, the input and output positions), median of 21, its
physical floor, right after the fast path's frames; and the engine's own deform of the same
bar and motion with float positions (`elastica deform --float --frames 8`, its median), the
general path's reference, right after Discrete Elastica's case (before Laplacian Deform's,
which takes minutes at 400k-1M: the load of a shared machine changes within minutes; the
1-minute load average at both is printed). Ratios are taken within the same run. The two modifiers are not the same mathematics (Laplacian Deform: a
least-squares membrane with rotated Laplacian coordinates; Discrete Elastica: the bending
energy, exact at the constraints): this compares what an artist pays per frame and per bind.
Sanity checks (they fail the run): no NaN, every case moves the free vertices, the handle and
fixed vertices of Discrete Elastica's general output equal its input exactly, each path is
the one asked for, and the fast path's last frame equals the general path's to 1e-5 of the
bounding-box diagonal.

With --detail a further case runs Discrete Elastica in its ARAP mode with exactly 10
iterations per evaluation (detail_tolerance at its floor, so the stop never comes earlier), on
the general path, and a second table gives the ratio of its net frame time to the linear
general path's: issue 7's "10 ARAP iterations take <= 10x one linear evaluation". With
--detail-rounds R (R > 1) the ratio is also measured in R rounds right after each other, each
binding both cases afresh and timing their general-path frames and their modifier-off frames
(linear first in even rounds, ARAP first in odd ones, so that a change of the machine's speed
within a round does not favour one side): the rounds' ratios and their median, which a drift
over the minutes of the whole run does not move as it moves the single ratio above.
"""
import math
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time

import bpy
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from blender_bar import bar_obj, make_mesh  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CLI = os.environ.get("ELASTICA_CLI", os.path.join(ROOT, "build", "elastica"))


def parse_args():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    opts = {"sizes": [3762, 25378, 101714, 399024, 999192], "frames": 12, "out": None,
            "detail": False, "laplacian_max_verts": 1 << 30, "detail_rounds": 1}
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
        elif a == "--laplacian-max-verts":
            opts["laplacian_max_verts"] = int(argv[i + 1])
            i += 2
        elif a == "--detail":
            opts["detail"] = True
            i += 1
        elif a == "--detail-rounds":
            opts["detail_rounds"] = int(argv[i + 1])
            if opts["detail_rounds"] < 1:
                raise SystemExit("blender_bench.py: --detail-rounds must be at least 1")
            i += 2
        else:
            raise SystemExit("blender_bench.py: unknown option %r" % a)
    return opts


def make_bar(nverts, tmp):
    return bar_obj(CLI, nverts, tmp)


def build_scene(verts, tris, kind, frames):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 1, frames
    me = make_mesh(verts, tris)
    ob = bpy.data.objects.new("Bar", me)
    scene.collection.objects.link(ob)
    bpy.context.view_layer.objects.active = ob
    ob.select_set(True)
    z = verts[:, 2]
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
    return ob, md, hook, empty, fixed, handle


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


def eval_path(ob, md):
    return ob.evaluated_get(bpy.context.evaluated_depsgraph_get()).modifiers[md.name] \
        .last_evaluation_path


def time_frames(scene, frames, passes=1, own=None):
    """The median time of frame_set over `passes` passes through the frames; with `own`
    (object, Discrete Elastica modifier) also the median of the modifier's own time per
    evaluation (its `last_evaluation_time`): (frame median, own median)."""
    times, owns = [], []
    for _ in range(passes):
        for f in list(range(2, frames + 1)) + [1]:
            t0 = time.perf_counter()
            scene.frame_set(f)
            times.append(time.perf_counter() - t0)
            if own is not None:
                ob, md = own
                owns.append(ob.evaluated_get(bpy.context.evaluated_depsgraph_get())
                            .modifiers[md.name].last_evaluation_time)
    if own is None:
        return statistics.median(times)
    return statistics.median(times), statistics.median(owns)


def rss_kib(field):
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith(field + ":"):
                return int(line.split()[1])
    return 0


def timed_bind(ob, md, kind):
    """Bind plus the first evaluation: seconds, peak RSS during it and its growth (GiB)."""
    scene = bpy.context.scene
    rss0 = rss_kib("VmRSS")
    try:
        with open("/proc/self/clear_refs", "w") as f:
            f.write("5")  # resets VmHWM to the current RSS
    except OSError:
        pass
    t0 = time.perf_counter()
    res = press_bind(ob, md, kind)
    scene.frame_set(1)
    _ = eval_coords(ob)
    bind_s = time.perf_counter() - t0
    if res != {"FINISHED"}:
        raise SystemExit("%s: bind did not finish: %r" % (kind, res))
    if kind.startswith("elastica") and (not md.is_bound or md.error_message):
        raise SystemExit("elastica: bind failed: %r" % md.error_message)
    peak = rss_kib("VmHWM")
    return bind_s, peak / 2**20, (peak - rss0) / 2**20


def check_moved(kind, out, inp):
    if not np.all(np.isfinite(out)):
        raise SystemExit("%s: non-finite output" % kind)
    moved = float(np.abs(out - inp).max())
    if moved < 0.5:
        raise SystemExit("%s: the free vertices did not follow the handle (%.3g)" % (kind, moved))
    return moved


def modifier_off_frames(scene, md, frames, last, passes=1):
    """The Hook-only frames: (median, the input at the last frame)."""
    md.show_viewport = False
    base = time_frames(scene, frames, passes)
    scene.frame_set(last)
    inp = eval_coords(bpy.context.view_layer.objects.active)
    md.show_viewport = True
    return base, inp


def run_elastica(verts, tris, frames, kind="elastica"):
    ob, md, hook, empty, fixed, handle = build_scene(verts, tris, kind, frames)
    scene = bpy.context.scene
    r = {}
    r["bind"], r["peak_gib"], r["grow_gib"] = timed_bind(ob, md, kind)
    # General path: the Hook moves the handle.
    r["frame"], r["own"] = time_frames(scene, frames, own=(ob, md))
    scene.frame_set(frames)
    general = eval_coords(ob)
    path = eval_path(ob, md)
    if path != "GENERAL":
        raise SystemExit("%s: the Hook case took the %s path" % (kind, path))
    r["base"], inp = modifier_off_frames(scene, md, frames, frames)
    r["moved"] = check_moved(kind, general, inp)
    con = fixed + handle
    if not np.array_equal(general[con], inp[con]):
        raise SystemExit("%s: constrained vertices differ from the input" % kind)
    r["net"] = max(r["frame"] - r["base"], 0.0)
    if kind != "elastica":
        return r
    # Fast path: the same motion by the handle's object. The Hook stays, at strength 0 (it
    # moves nothing), so that both the timed stack and the one it is measured against deform
    # (Blender's own cost of a deform stack: the coordinate array, the evaluated mesh's copy).
    scene.frame_set(1)
    md.handles[0].object = empty
    hook.strength = 0.0
    # The fast path is small next to the stack's own cost: 4 passes for its two medians.
    r["fast_frame"], r["fast_own"] = time_frames(scene, frames, 4, own=(ob, md))
    scene.frame_set(frames)
    fast = eval_coords(ob)
    path = eval_path(ob, md)
    if path != "FAST":
        raise SystemExit("elastica: the Handle Object case took the %s path" % path)
    diag = float(np.linalg.norm(verts.max(axis=0) - verts.min(axis=0)))
    r["fast_vs_general"] = float(np.abs(fast.astype(np.float64) - general).max()) / diag
    if r["fast_vs_general"] > 1e-5:
        raise SystemExit("elastica: fast and general paths differ by %.3g of the diagonal"
                         % r["fast_vs_general"])
    r["fast_base"], _ = modifier_off_frames(scene, md, frames, frames, 4)
    r["fast_net"] = max(r["fast_frame"] - r["fast_base"], 0.0)
    # The copy floor right after the fast path's frames, under the same load.
    r["copy_bytes"] = copy_bytes(len(verts))
    r["memcpy"] = memcpy_floor(r["copy_bytes"])
    r["load"] = load_average()
    return r


def general_net(verts, tris, frames, kind):
    """One round's measure of a Discrete Elastica case: a fresh scene and bind, then the net
    time of a general-path frame (the median of its frames less the median with the modifier
    off), in seconds."""
    ob, md, hook, empty, fixed, handle = build_scene(verts, tris, kind, frames)
    scene = bpy.context.scene
    timed_bind(ob, md, kind)
    frame, _ = time_frames(scene, frames, own=(ob, md))
    scene.frame_set(frames)
    path = eval_path(ob, md)
    if path != "GENERAL":
        raise SystemExit("%s: the Hook case took the %s path" % (kind, path))
    base, _ = modifier_off_frames(scene, md, frames, frames)
    return max(frame - base, 0.0)


def detail_rounds(verts, tris, frames, rounds):
    """ARAP / linear, net, in `rounds` rounds (see the module docstring)."""
    ratios = []
    for k in range(rounds):
        order = ["elastica", "elastica-arap"] if k % 2 == 0 else ["elastica-arap", "elastica"]
        net = {kind: general_net(verts, tris, frames, kind) for kind in order}
        ratios.append(ratio(net["elastica-arap"], net["elastica"]))
        print("blender_bench: %d vertices, round %d: ARAP %.2f ms, linear %.2f ms net, ratio %.2f"
              % (len(verts), k + 1, 1e3 * net["elastica-arap"], 1e3 * net["elastica"],
                 ratios[-1]), file=sys.stderr, flush=True)
    return ratios


def run_laplacian(verts, tris, frames):
    ob, md, hook, empty, fixed, handle = build_scene(verts, tris, "laplacian", frames)
    scene = bpy.context.scene
    r = {}
    r["bind"], r["peak_gib"], r["grow_gib"] = timed_bind(ob, md, "laplacian")
    r["frame"] = time_frames(scene, frames)
    scene.frame_set(frames)
    out = eval_coords(ob)
    r["base"], inp = modifier_off_frames(scene, md, frames, frames)
    r["moved"] = check_moved("laplacian", out, inp)
    r["net"] = max(r["frame"] - r["base"], 0.0)
    return r


def copy_bytes(nverts):
    """The bytes the fast path streams with one handle: its basis (header and 4 floats a
    vertex), the input and output positions."""
    return 4 * (8 + 4 * nverts) + 2 * 12 * nverts


def load_average():
    with open("/proc/loadavg") as f:
        return float(f.read().split()[0])


def memcpy_floor(nbytes, reps=21):
    src = np.ones(max(nbytes // 8, 1), dtype=np.float64)
    dst = np.empty_like(src)
    times = []
    for _ in range(reps):
        t0 = time.perf_counter()
        np.copyto(dst, src)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def engine_deform(path):
    """The engine's own general deform (float positions, as Blender's) of the same bar and a
    90 degree bend of the handle: the CLI's median over 8 frames, in seconds."""
    p = subprocess.run([CLI, "deform", "--in", path, "--fixed-slab", "z<0.15",
                        "--handle-slab", "z>8.65", "--rotate", "90", "--axis", "x",
                        "--frames", "8", "--float", "--out", path + ".out.obj"],
                       capture_output=True, text=True)
    if p.returncode != 0:
        raise SystemExit("elastica deform failed: %s" % p.stderr[-500:])
    m = re.search(r"median ([0-9.eE+-]+) s", p.stderr)
    if not m:
        raise SystemExit("elastica deform: no median in its report")
    return float(m.group(1))


def ratio(a, b):
    return a / b if b > 0 else float("inf")


def main():
    opts = parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for n in opts["sizes"]:
            path, (verts, tris) = make_bar(n, tmp)
            r = {}
            kinds = ["elastica"]
            if len(verts) <= opts["laplacian_max_verts"]:
                kinds.append("laplacian")
            if opts["detail"]:
                kinds.append("elastica-arap")
            for kind in kinds:
                print("blender_bench: %d vertices, %s" % (len(verts), kind), file=sys.stderr,
                      flush=True)
                r[kind] = (run_laplacian(verts, tris, opts["frames"]) if kind == "laplacian" else
                           run_elastica(verts, tris, opts["frames"], kind))
                print("blender_bench: %d vertices, %s: %r" % (len(verts), kind, r[kind]),
                      file=sys.stderr, flush=True)
                if kind == "elastica":
                    # The engine's own deform next, close in time to the general path's frames
                    # (the machine's load can change within minutes).
                    r["engine"] = engine_deform(path)
                    r["engine_load"] = load_average()
                    print("blender_bench: %d vertices, engine deform %.6f s"
                          % (len(verts), r["engine"]), file=sys.stderr, flush=True)
            if opts["detail"] and opts["detail_rounds"] > 1:
                r["rounds"] = detail_rounds(verts, tris, opts["frames"], opts["detail_rounds"])
            r["copy_bytes"] = r["elastica"]["copy_bytes"]
            r["memcpy"] = r["elastica"]["memcpy"]
            rows.append((len(verts), r))
            print(format_rows(rows, opts), file=sys.stderr, flush=True)
    text = format_rows(rows, opts)
    print(text)
    if opts["out"]:
        with open(opts["out"], "w") as f:
            f.write(text)


def format_rows(rows, opts):
    lines = [
        "Blender %s, `--background`; the bar of N vertices, %d frames; times in ms per frame "
        "(own: the modifier's `last_evaluation_time`; net: the median of `frame_set` less the "
        "same with the modifier off), bind in s, "
        "memory in GiB (peak: the process's VmHWM during the bind; +: its growth over the "
        "resident memory before)." % (bpy.app.version_string, opts["frames"]),
        "",
        "| vertices | E bind (s) | E bind peak / + (GiB) | LD bind (s) | LD bind peak / + (GiB) "
        "| E fast: own (net) | memcpy | fast own / memcpy | E general: own (net) "
        "| engine deform | general own / engine | LD net | LD / fast own | LD / general own "
        "| fast vs general / diag |",
        "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for n, r in rows:
        e = r["elastica"]
        l = r.get("laplacian")
        ld = lambda key, fmt: (fmt % l[key]) if l else "-"
        lines.append(
            "| %d | %.2f | %.2f / %.2f | %s | %s | %.3f (%.3f) | %.3f | %.2f | %.2f (%.2f) "
            "| %.2f | %.2f | %s | %s | %s | %.1e |" % (
                n, e["bind"], e["peak_gib"], e["grow_gib"], ld("bind", "%.2f"),
                ("%.2f / %.2f" % (l["peak_gib"], l["grow_gib"])) if l else "-",
                1e3 * e["fast_own"], 1e3 * e["fast_net"], 1e3 * r["memcpy"],
                ratio(e["fast_own"], r["memcpy"]),
                1e3 * e["own"], 1e3 * e["net"], 1e3 * r["engine"], ratio(e["own"], r["engine"]),
                ("%.1f" % (1e3 * l["net"])) if l else "-",
                ("%.0f" % ratio(l["net"], e["fast_own"])) if l else "-",
                ("%.2f" % ratio(l["net"], e["own"])) if l else "-",
                e["fast_vs_general"]))
    lines += ["", "Gross frame times (ms; modifier on / off): " + "; ".join(
        "%d: fast %.3f / %.3f, general %.2f / %.2f%s" % (
            n, 1e3 * r["elastica"]["fast_frame"], 1e3 * r["elastica"]["fast_base"],
            1e3 * r["elastica"]["frame"], 1e3 * r["elastica"]["base"],
            (", LD %.1f / %.1f" % (1e3 * r["laplacian"]["frame"], 1e3 * r["laplacian"]["base"]))
            if "laplacian" in r else "") for n, r in rows) + "."]
    lines += ["", "Load average (1 min) after Discrete Elastica's frames and the copy / after "
              "the engine's deform: " + "; ".join(
                  "%d: %.2f / %.2f" % (n, r["elastica"]["load"], r["engine_load"])
                  for n, r in rows) + "."]
    if opts["detail"]:
        lines += ["", "| vertices | ARAP bind | ARAP frame, 10 iterations (net) | linear frame (net) "
                  "| ARAP / linear (net) |", "|---:|---:|---:|---:|---:|"]
        for n, r in rows:
            a, e = r["elastica-arap"], r["elastica"]
            lines.append("| %d | %.4f | %.5f (%.5f) | %.5f (%.5f) | %.2f |" % (
                n, a["bind"], a["frame"], a["net"], e["frame"], e["net"],
                ratio(a["net"], e["net"])))
        for n, r in rows:
            if "rounds" in r:
                lines += ["", "%d vertices, ARAP / linear (net) in %d alternating rounds, each "
                          "binding both afresh: %s; median %.2f." % (
                              n, len(r["rounds"]), ", ".join("%.2f" % x for x in r["rounds"]),
                              statistics.median(r["rounds"]))]
    return "\n".join(lines) + "\n"


main()
