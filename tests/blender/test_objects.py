"""Several objects with the modifier in one scene, evaluated together: the depsgraph evaluates
objects on several threads, and the engine keeps no state outside its handles, so each
object's result is the same bits as the same object evaluated alone. Three bars (ARAP, DEND,
linear bending), each with its own Fixed and Handle groups and its own empty turned about a
different axis, are bound and evaluated in one scene, for three frames of a keyframed turn;
then each is rebuilt alone in a fresh scene and evaluated for the same frames. Every frame of
every object must match to the bit, and move."""
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from elastica_testlib import *  # noqa: E402,F401,F403

CASES = (
    ("BarARAP", dict(detail_type="ARAP", detail_iterations=20), (1.0, 0.0, 0.0)),
    ("BarDEND", dict(detail_type="DEND", detail_iterations=12), (0.0, 1.0, 0.0)),
    ("BarLinear", dict(), (1.0, 1.0, 0.0)),
)
FRAMES = (2, 3, 4)


def build(case, offset):
    """One bar of `case` at `offset` along x, with its empty keyframed from rest (frame 1) to a
    90-degree turn (frame 4) about the case's axis; bound. Returns (bar, modifier)."""
    name, props, axis = case
    ob = grid_bar(name=name, nx=6, ny=6, nz=48, size=(1.0, 1.0, 6.0))
    ob.location.x = offset
    slab_group(ob, "Fixed", 2, "<", -2.8)
    slab_group(ob, "Handle", 2, ">", 2.8)
    empty = bpy.data.objects.new(name + "Driver", None)
    empty.location = (offset, 0.0, 3.0)
    bpy.context.scene.collection.objects.link(empty)
    empty.rotation_mode = "AXIS_ANGLE"
    n = math.sqrt(sum(a * a for a in axis))
    empty.rotation_axis_angle = (0.0, axis[0] / n, axis[1] / n, axis[2] / n)
    empty.keyframe_insert("rotation_axis_angle", frame=1)
    empty.rotation_axis_angle = (math.pi / 2, axis[0] / n, axis[1] / n, axis[2] / n)
    empty.keyframe_insert("rotation_axis_angle", frame=4)
    bpy.context.scene.frame_set(1)
    md = add_elastica(ob, handle_object=empty, **props)
    result = bind(ob, md)
    check(result == {"FINISHED"}, "%s: bind failed: %s" % (name, result))
    return ob, md


def frames_of(obs):
    """The evaluated coordinates of every object at each of FRAMES, in order."""
    out = {ob.name: [] for ob in obs}
    for f in FRAMES:
        bpy.context.scene.frame_set(f)
        for ob in obs:
            out[ob.name].append(evaluated_coords(ob))
    return out


def test_together_equals_alone():
    reset_scene()
    obs = [build(c, 3.0 * k)[0] for k, c in enumerate(CASES)]
    rest = {ob.name: coords(ob.data) for ob in obs}
    together = frames_of(obs)
    for k, case in enumerate(CASES):
        reset_scene()
        ob, _md = build(case, 3.0 * k)
        alone = frames_of([ob])[ob.name]
        for i, f in enumerate(FRAMES):
            got, want = together[ob.name][i], alone[i]
            moved = float(np.abs(want - rest[ob.name]).max())
            diff = float(np.abs(got - want).max())
            print("%s frame %d: moved %.3g, together vs alone %.3g" % (ob.name, f, moved, diff))
            check(moved > 1e-2, "%s frame %d did not move (%.3g)" % (ob.name, f, moved))
            check(np.array_equal(got, want),
                  "%s frame %d: together differs from alone by %.3g" % (ob.name, f, diff))


run([test_together_equals_alone])
