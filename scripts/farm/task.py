"""One render-farm task, run inside the patched Blender by scripts/farm-render.sh (or by hand):

    blender --background --factory-startup -t T FILE.blend --python-exit-code 1 \
        --python task.py -- --first A --last B --out DIR --log DIR/logs/frames_A-B.jsonl

For every frame A..B it evaluates the scene (the view layer's depsgraph), and writes one JSON
line per frame to the log: for every Discrete Elastica modifier, what the evaluated modifier
reports (bound, error, evaluation path, bind/factorization, every read-only property it
exposes) and the SHA-256 of the evaluated positions of its object (float32, object space), so
that two workers can be compared by positions, not only by images. It then renders A..B as one
animation (one render depsgraph, so a bind the modifier has to build happens once in the
process, not once per frame) to DIR/frame_####.<ext>, in the file's own render settings.

Exit status 1 (through --python-exit-code) when the file has no bound Discrete Elastica
modifier, a modifier reports an error, the file's hash differs from --blend-sha256, or a frame
was not written.
"""
import argparse
import hashlib
import json
import os
import platform
import sys
import time

import bpy
import numpy as np

T0 = time.perf_counter()

# The names under which the evaluated modifier reports which path the last evaluation took
# ("FAST": the basis combination; "GENERAL": a solve), whether its system has been factorized
# in this process, and whether the file holds the fast path's basis.
PATH_PROPERTIES = ("last_evaluation_path",)
FACTORIZED_PROPERTIES = ("is_factorized",)
BASIS_PROPERTIES = ("has_saved_basis",)
# Identity properties, not reports.
SKIP_PROPERTIES = {"rna_type", "name", "type", "show_viewport", "show_render", "show_in_editmode",
                   "show_on_cage", "show_expanded", "is_active", "is_override_data",
                   "use_apply_on_spline", "execution_time", "persistent_uid"}


class Failure(Exception):
    pass


def parse_args():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    p = argparse.ArgumentParser(prog="task.py")
    p.add_argument("--first", type=int, required=True)
    p.add_argument("--last", type=int, required=True)
    p.add_argument("--out", required=True, help="folder of the numbered frames")
    p.add_argument("--log", required=True, help="JSON-lines log, one line per frame")
    p.add_argument("--blend-sha256", default="", help="refuse to render if the file changed")
    p.add_argument("--no-render", action="store_true", help="log the evaluations only")
    return p.parse_args(argv)


def file_sha256(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def plain(value):
    """An RNA value as JSON."""
    if isinstance(value, (bool, int, float, str)) or value is None:
        return value
    if hasattr(value, "name"):
        return value.name
    try:
        return [plain(v) for v in value]
    except TypeError:
        return str(value)


def modifier_report(md):
    """Every read-only property the evaluated modifier exposes, and the facts read from them."""
    props = {}
    for prop in md.bl_rna.properties:
        if prop.identifier in SKIP_PROPERTIES or not prop.is_readonly:
            continue
        if prop.type in {"POINTER", "COLLECTION"}:
            continue
        props[prop.identifier] = plain(getattr(md, prop.identifier))
    facts = {"is_bound": bool(md.is_bound), "error": md.error_message}

    def first(names):
        for n in names:
            if n in props:
                return n, props[n]
        return None, None

    name, value = first(PATH_PROPERTIES)
    if isinstance(value, bool):  # a flag such as "is_fast_path"
        value = "fast" if value else "general"
    facts["path"] = str(value).lower() if name else None
    facts["path_reported"] = name is not None
    name, value = first(FACTORIZED_PROPERTIES)
    facts["factorized"] = bool(value) if name else None
    name, value = first(BASIS_PROPERTIES)
    facts["basis"] = bool(value) if name else None
    return facts, props


def positions_sha256(ob_eval):
    me = ob_eval.to_mesh()
    try:
        co = np.empty(len(me.vertices) * 3, dtype=np.float32)
        me.vertices.foreach_get("co", co)
    finally:
        ob_eval.to_mesh_clear()
    return hashlib.sha256(co.tobytes()).hexdigest(), len(co) // 3


def summary(m):
    """One modifier's log entry, for the console."""
    return "%s path=%s factorized=%s positions=%s" % (
        m["object"], m["path"] or "unreported", m["factorized"], m["positions_sha256"][:16])


def elastica_objects(scene):
    found = []
    for ob in scene.objects:
        for md in ob.modifiers:
            if md.type == "DISCRETE_ELASTICA":
                found.append((ob, md.name))
    return found


def main():
    args = parse_args()
    if args.first > args.last:
        raise Failure("empty frame range %d-%d" % (args.first, args.last))
    blend = bpy.data.filepath
    if not blend:
        raise Failure("no .blend file was opened (give FILE.blend before --python)")
    sha = file_sha256(blend)
    if args.blend_sha256 and sha != args.blend_sha256:
        raise Failure("%s changed since the job was submitted (sha256 %s, expected %s)"
                      % (blend, sha, args.blend_sha256))
    scene = bpy.context.scene
    targets = elastica_objects(scene)
    if not targets:
        raise Failure("%s has no Discrete Elastica modifier in scene '%s'" % (blend, scene.name))
    for ob, name in targets:
        if not ob.modifiers[name].is_bound:
            raise Failure("%s: modifier '%s' of '%s' is not bound; press Bind and save"
                          % (blend, name, ob.name))

    os.makedirs(args.out, exist_ok=True)
    os.makedirs(os.path.dirname(os.path.abspath(args.log)), exist_ok=True)
    scene.render.filepath = os.path.join(os.path.abspath(args.out), "frame_####")
    env = {
        "host": platform.node(),
        "slurm_job": os.environ.get("SLURM_ARRAY_JOB_ID", os.environ.get("SLURM_JOB_ID")),
        "slurm_task": os.environ.get("SLURM_ARRAY_TASK_ID"),
        "threads": bpy.context.scene.render.threads,
        "omp_threads": os.environ.get("OMP_NUM_THREADS"),
        "blas_threads": os.environ.get("OPENBLAS_NUM_THREADS"),
        "cpus": os.cpu_count(),
        "blender": bpy.app.version_string,
        "blend": blend,
        "blend_sha256": sha,
    }
    dg = bpy.context.evaluated_depsgraph_get()
    errors = []
    with open(args.log, "w") as log:
        for frame in range(args.first, args.last + 1):
            t = time.perf_counter()
            scene.frame_set(frame)
            eval_ms = 1000.0 * (time.perf_counter() - t)
            mods = []
            for ob, name in targets:
                ob_eval = ob.evaluated_get(dg)
                facts, props = modifier_report(ob_eval.modifiers[name])
                digest, n = positions_sha256(ob_eval)
                mods.append(dict(object=ob.name, modifier=name, vertices=n,
                                 positions_sha256=digest, **facts, properties=props))
                if facts["error"]:
                    errors.append("frame %d, %s/%s: %s" % (frame, ob.name, name, facts["error"]))
            rec = dict(frame=frame, file=scene.render.frame_path(frame=frame),
                       eval_ms=round(eval_ms, 3), modifiers=mods, **env)
            log.write(json.dumps(rec, sort_keys=True) + "\n")
            log.flush()
            print("farm: frame %d evaluated in %.1f ms: %s"
                  % (frame, eval_ms, "; ".join(map(summary, mods))))
    if errors:
        raise Failure("; ".join(errors))
    if args.no_render:
        return
    scene.frame_start, scene.frame_end, scene.frame_step = args.first, args.last, 1
    t = time.perf_counter()
    bpy.ops.render.render(animation=True)
    render_s = time.perf_counter() - t
    missing = [f for f in range(args.first, args.last + 1)
               if not os.path.exists(scene.render.frame_path(frame=f))]
    if missing:
        raise Failure("frames not written: %s" % missing)
    print("farm: rendered frames %d-%d in %.2f s (%.2f s per frame); task total %.2f s"
          % (args.first, args.last, render_s, render_s / (args.last - args.first + 1),
             time.perf_counter() - T0))


try:
    main()
except Failure as e:
    print("farm: error: %s" % e, file=sys.stderr)
    sys.exit(1)
