"""What artists do with a bound modifier besides animating it: duplicate the object (its
modifier's bind is copied), copy the modifier to another object, apply it, and delete the
copies. Each copy deforms exactly like the original; applying bakes the evaluated shape into
the mesh; nothing crashes and (run.sh checks) nothing leaks."""
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from elastica_testlib import *  # noqa: E402,F401,F403


def bound_bar():
    ob, empty, fixed, handle = bar_with_driver(nx=4, ny=4, nz=24, size=(1.0, 1.0, 6.0))
    md = add_elastica(ob, handle_object=empty)
    check(bind(ob, md) == {"FINISHED"} and md.is_bound, "bind failed: %r" % md.error_message)
    empty.rotation_euler = (math.radians(60.0), 0.0, 0.0)
    empty.location = (0.0, -1.0, 2.6)
    bpy.context.view_layer.update()
    return ob, md, empty, fixed, handle


def select_only(ob):
    for o in bpy.context.view_layer.objects:
        o.select_set(False)
    ob.select_set(True)
    bpy.context.view_layer.objects.active = ob


def test_duplicate_object_copies_the_bind():
    ob, md, empty, fixed, handle = bound_bar()
    ref = evaluated_coords(ob)
    check(np.abs(ref - coords(ob.data)).max() > 0.3, "the bar did not deform")
    for linked in (False, True):
        select_only(ob)
        check(bpy.ops.object.duplicate(linked=linked) == {"FINISHED"}, "duplicate failed")
        dup = bpy.context.view_layer.objects.active
        check(dup is not ob and dup.modifiers[0].type == "DISCRETE_ELASTICA", "no copy")
        dmd = dup.modifiers[0]
        check(dmd.is_bound and dmd.bind_vertex_count == md.bind_vertex_count,
              "the copy lost its bind")
        check(dmd.handles[0].object == empty, "the copy lost its Handle Object")
        got = evaluated_coords(dup)
        check(dmd.error_message == "", "copy: %r" % dmd.error_message)
        check(np.array_equal(got, ref), "linked=%s: the copy deforms differently (%.3g)"
              % (linked, np.abs(got - ref).max()))
        # Unbinding the copy leaves the original bound and deforming.
        check(bind(dup, dmd) == {"FINISHED"} and not dmd.is_bound, "unbind of the copy")
        check(md.is_bound and np.array_equal(evaluated_coords(ob), ref),
              "unbinding the copy changed the original")
        check(np.array_equal(evaluated_coords(dup), coords(dup.data)),
              "the unbound copy should pass its mesh through")
        bpy.data.objects.remove(dup)
    check(np.array_equal(evaluated_coords(ob), ref), "original changed after deleting copies")


def test_copy_modifier_to_selected():
    ob, md, empty, fixed, handle = bound_bar()
    ref = evaluated_coords(ob)
    check(np.abs(ref - coords(ob.data)).max() > 0.3, "the bar did not deform")
    other = grid_bar(name="Other", nx=4, ny=4, nz=24, size=(1.0, 1.0, 6.0))
    slab_group(other, "Fixed", 2, "<", -2.9)
    slab_group(other, "Handle", 2, ">", 2.9)
    select_only(other)
    ob.select_set(True)
    bpy.context.view_layer.objects.active = ob
    with bpy.context.temp_override(object=ob, active_object=ob,
                                   selected_objects=[ob, other],
                                   selected_editable_objects=[ob, other]):
        res = bpy.ops.object.modifier_copy_to_selected(modifier=md.name)
    check(res == {"FINISHED"}, "copy to selected: %r" % res)
    check(len(other.modifiers) == 1, "modifier not copied")
    omd = other.modifiers[0]
    check(omd.is_bound, "the copied modifier lost its bind")
    got = evaluated_coords(other)
    check(omd.error_message == "", "copied: %r" % omd.error_message)
    # Same mesh, same bind, same handle: the same deformation.
    check(np.array_equal(got, ref), "the copied modifier deforms differently")


def test_apply_bakes_the_deformation():
    ob, md, empty, fixed, handle = bound_bar()
    ref = evaluated_coords(ob)
    rest = coords(ob.data)
    check(np.abs(ref - rest).max() > 0.3, "the bar did not deform before apply")
    select_only(ob)
    with bpy.context.temp_override(object=ob, active_object=ob):
        check(bpy.ops.object.modifier_apply(modifier=md.name) == {"FINISHED"}, "apply failed")
    check(len(ob.modifiers) == 0, "modifier still there after apply")
    check(np.array_equal(coords(ob.data), ref), "applied mesh differs from the evaluated one")
    check(np.abs(coords(ob.data) - rest).max() > 0.3, "apply kept the rest shape")
    # Moving the empty no longer changes anything.
    empty.location = (0.0, 0.0, 3.0)
    bpy.context.view_layer.update()
    check(np.array_equal(evaluated_coords(ob), ref), "applied mesh still follows the handle")


def test_delete_handle_object():
    ob, md, empty, fixed, handle = bound_bar()
    rest = coords(ob.data)
    check(np.abs(evaluated_coords(ob) - rest).max() > 0.3, "the Handle Object did not deform")
    bpy.data.objects.remove(empty)
    bpy.context.view_layer.update()
    check(md.handles[0].object is None, "Handle Object not cleared")
    got = evaluated_coords(ob)
    # Without a Handle Object the handle keeps its input (rest) position: the rest shape.
    check(md.error_message == "", "after deleting the Handle Object: %r" % md.error_message)
    check(np.abs(got - rest).max() < 1e-5, "without a driver the bar should rest")
    # The modifier still works: handle vertices moved in the input drive the bar.
    moved = rest.copy()
    moved[handle] += np.array([0.0, 0.8, 0.0])
    ob.data.vertices.foreach_set("co", moved.astype(np.float32).ravel())
    ob.data.update()
    got = evaluated_coords(ob)
    check(md.error_message == "", "after moving the handle: %r" % md.error_message)
    check(np.abs(got[handle] - moved[handle]).max() < 1e-5, "handle vertices off their input")
    check(np.array_equal(got[fixed], rest[fixed]), "fixed vertices moved")
    free = np.setdiff1d(np.arange(len(rest)), np.concatenate([fixed, handle]))
    mid = free[np.abs(rest[free, 2]) < 0.3]
    shift = got[mid, 1] - rest[mid, 1]
    check(len(mid) > 0 and shift.min() > 0.1,
          "the middle of the bar did not follow the handle (%.3g)" % shift.min())


run([test_duplicate_object_copies_the_bind, test_copy_modifier_to_selected,
     test_apply_bakes_the_deformation, test_delete_handle_object])
