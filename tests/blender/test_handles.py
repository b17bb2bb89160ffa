"""Several handles (issue 8): two vertex groups, each moved by its own keyframed empty.
- Every handle vertex reaches its own empty's motion exactly (hard constraints), the fixed
  vertices keep their input, and the evaluation takes the fast path (basis combination).
- The displacement is the sum of the displacements of each handle moved alone (the solution
  is linear in each handle's affine map): the fast path combines the handles correctly.
- Both handles moved by one motion give the engine's (the CLI's) result for one handle made of
  both groups.
- The handle list is edited through RNA (new, remove, active index) and the UI list's operators.
The keyframed scene is saved for test_handles_reload.py, which evaluates it in a second
process."""
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from elastica_testlib import *  # noqa: E402,F401,F403

FRAMES = [1, 6, 12]
BLEND = os.path.join(ARTIFACTS, "handles.blend")


def ring_group(ob, name, z, tol=1e-4):
    idx = [v.index for v in ob.data.vertices if abs(v.co.z - z) < tol]
    ob.vertex_groups.new(name=name).add(idx, 1.0, "REPLACE")
    return idx


def two_handle_bar(keyframes=True):
    reset_scene()
    ob = grid_bar(nx=3, ny=3, nz=24, size=(1.0, 1.0, 6.0))
    fixed = slab_group(ob, "Fixed", 2, "<", -2.9)
    top = slab_group(ob, "Top", 2, ">", 2.9)
    middle = ring_group(ob, "Middle", 0.0)
    check(len(middle) > 4 and len(top) > 4, "groups not made")
    scene = bpy.context.scene
    empties = []
    for name, loc in (("DriverTop", (0.0, 0.0, 3.0)), ("DriverMiddle", (0.0, 0.0, 0.0))):
        e = bpy.data.objects.new(name, None)
        e.location = loc
        scene.collection.objects.link(e)
        empties.append(e)
    bpy.context.view_layer.update()
    md = add_elastica(ob, handle="Top", handle_object=empties[0])
    add_handle(md, "Middle", empties[1])
    check(len(md.handles) == 2 and md.active_handle_index == 1, "second handle not active")
    check(bind(ob, md) == {"FINISHED"} and md.is_bound, "bind failed: %r" % md.error_message)
    if keyframes:
        scene.frame_start, scene.frame_end = 1, 12
        a, b = empties
        for e in empties:
            e.keyframe_insert("location", frame=1)
            e.keyframe_insert("rotation_euler", frame=1)
        a.location = (0.8, 0.0, 2.6)
        a.rotation_euler = (math.radians(40.0), 0.0, 0.0)
        b.location = (-0.4, 0.3, 0.0)
        b.rotation_euler = (0.0, 0.0, math.radians(30.0))
        for e in empties:
            e.keyframe_insert("location", frame=12)
            e.keyframe_insert("rotation_euler", frame=12)
    return ob, md, empties, fixed, top, middle


def eval_modifier(ob):
    dg = bpy.context.evaluated_depsgraph_get()
    return ob.evaluated_get(dg).modifiers[0]


def moved(rest, idx, m):
    return np.array([tuple(m @ Vector(rest[i])) for i in idx])


def test_two_keyframed_handles():
    ob, md, empties, fixed, top, middle = two_handle_bar()
    rest = coords(ob.data)
    at_bind = [e.matrix_world.copy() for e in empties]  # frame 1: their bind transforms
    frames = []
    for f in FRAMES:
        bpy.context.scene.frame_set(f)
        got = evaluated_coords(ob)
        check(md.error_message == "", "frame %d: %r" % (f, md.error_message))
        mde = eval_modifier(ob)
        check(mde.last_evaluation_path == "FAST", "frame %d: path %s" % (f, mde.last_evaluation_path))
        check(md.last_evaluation_path == "FAST", "the original modifier does not show the path")
        check(mde.is_factorized, "a fresh bind should have factorized")
        check(np.array_equal(got[fixed], rest[fixed]), "frame %d: fixed vertices moved" % f)
        for e, b, idx in zip(empties, at_bind, (top, middle)):
            err = np.abs(got[idx] - moved(rest, idx, e.matrix_world @ b.inverted())).max()
            check(err < 1e-5, "frame %d: handle %s is %.3g off its empty" % (f, e.name, err))
        frames.append(got)
    check(np.abs(frames[-1] - rest).max() > 0.5, "the bar barely moved")
    check(np.abs(frames[0] - rest).max() < 1e-5, "frame 1 should be the rest shape")
    np.save(os.path.join(ARTIFACTS, "handles_frames.npy"), np.stack(frames))
    bpy.ops.wm.save_as_mainfile(filepath=BLEND)
    check(os.path.exists(BLEND), "file not saved")


def test_handles_superpose():
    ob, md, (a, b), fixed, top, middle = two_handle_bar(keyframes=False)
    rest = coords(ob.data)
    a0, b0 = a.matrix_world.copy(), b.matrix_world.copy()
    ma = Matrix.Translation((0.7, 0.0, -0.3)) @ Matrix.Rotation(math.radians(35.0), 4, "X")
    mb = Matrix.Translation((-0.3, 0.4, 0.0)) @ Matrix.Rotation(math.radians(25.0), 4, "Z")

    def pose(ta, tb):
        a.matrix_world = ta @ a0
        b.matrix_world = tb @ b0
        bpy.context.view_layer.update()
        return evaluated_coords(ob) - rest

    both = pose(ma, mb)
    only_a = pose(ma, Matrix.Identity(4))
    only_b = pose(Matrix.Identity(4), mb)
    err = np.abs(both - (only_a + only_b)).max() / np.abs(both).max()
    print("two handles: displacement minus the sum of each alone: %.3g (relative)" % err)
    check(err < 1e-5, "the handles do not superpose (%.3g)" % err)
    check(np.abs(only_a[middle]).max() < 1e-6, "moving the top handle moved the middle one")


def test_one_motion_equals_one_handle_of_both_groups():
    ob, md, (a, b), fixed, top, middle = two_handle_bar(keyframes=False)
    t = Matrix.Translation((0.5, -0.2, 0.3)) @ Matrix.Rotation(math.radians(30.0), 4, "Y")
    a.matrix_world = t @ a.matrix_world
    b.matrix_world = t @ b.matrix_world
    bpy.context.view_layer.update()
    got = evaluated_coords(ob)
    ref = cli_deform(ob, fixed, sorted(top + middle), t)
    err = rel_err(got, ref)
    print("one motion for both handles: %.3g relative to the CLI with one handle" % err)
    check(err < 1e-5, "two handles moved alike differ from one handle by %.3g" % err)


def test_list_editing():
    ob, md, (a, b), fixed, top, middle = two_handle_bar(keyframes=False)
    check([h.vertex_group for h in md.handles] == ["Top", "Middle"], "handle order")
    # Move up/down (the panel's arrows): the handles keep their groups and objects, and with
    # disjoint groups the result does not depend on the order.
    a.location.z += 0.3
    before = evaluated_coords(ob)
    with bpy.context.temp_override(object=ob, active_object=ob):
        check(bpy.ops.object.discrete_elastica_handle_move(modifier=md.name, direction="UP")
              == {"FINISHED"}, "move up failed")
        check(bpy.ops.object.discrete_elastica_handle_move(modifier=md.name, direction="UP")
              == {"CANCELLED"}, "moved the first handle up")
    check([(h.vertex_group, h.object) for h in md.handles] == [("Middle", b), ("Top", a)]
          and md.active_handle_index == 0, "move up: %s" % [h.vertex_group for h in md.handles])
    after = evaluated_coords(ob)
    check(md.error_message == "", md.error_message)
    check(np.abs(after - before).max() < 1e-6, "reordering changed the result by %.3g"
          % np.abs(after - before).max())
    with bpy.context.temp_override(object=ob, active_object=ob):
        bpy.ops.object.discrete_elastica_handle_move(modifier=md.name, direction="DOWN")
    check([h.vertex_group for h in md.handles] == ["Top", "Middle"], "move down")
    check(md.handles[1].path_from_id() == 'modifiers["%s"].handles[1]' % md.name,
          "handle path %r" % md.handles[1].path_from_id())
    md.handles.remove(md.handles[0])
    check([h.vertex_group for h in md.handles] == ["Middle"], "remove removed the wrong one")
    check(md.active_handle_index == 0, "active index %d" % md.active_handle_index)
    check(md.handles[0].object == b, "the remaining handle lost its object")
    # The panel's buttons: the UI list's operators add and remove the active handle.
    with bpy.context.temp_override(object=ob, active_object=ob):
        check(bpy.ops.object.discrete_elastica_handle_add(modifier=md.name) == {"FINISHED"},
              "add operator failed")
        check(len(md.handles) == 2 and md.active_handle_index == 1, "operator add")
        got = evaluated_coords(ob)
        check("no vertex group" in md.error_message, "empty handle: %r" % md.error_message)
        check(np.array_equal(got, coords(ob.data)), "not passed through on error")
        md.active_handle_index = 1
        check(bpy.ops.object.discrete_elastica_handle_remove(modifier=md.name) == {"FINISHED"},
              "remove operator failed")
    check(len(md.handles) == 1, "operator remove")
    evaluated_coords(ob)
    check(md.error_message == "", "after removing the empty handle: %r" % md.error_message)
    # Keyframing a handle's setting goes through its RNA path.
    md.handles[0].keyframe_insert("invert_vertex_group", frame=1)
    fc = ob.animation_data.action.fcurves[0]
    check(fc.data_path == 'modifiers["%s"].handles[0].invert_vertex_group' % md.name,
          "keyframe path %r" % fc.data_path)


run([test_two_keyframed_handles, test_handles_superpose,
     test_one_motion_equals_one_handle_of_both_groups, test_list_editing])
