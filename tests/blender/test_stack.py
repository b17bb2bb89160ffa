"""The modifier in a real stack: quads and n-gons; Hook, shape keys and Armature before it
(each drives the handle: the result equals the engine's for the same motion); Subdivision
Surface before it (binds the subdivided mesh); Displace after it, Subdivision Surface
(OpenSubdiv) on top; Edit Mode."""
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from elastica_testlib import *  # noqa: E402,F401,F403


def plane_with_ngon():
    """A quad grid whose central 4x4 quads are dissolved into one n-gon."""
    reset_scene()
    ob = grid_plane(nx=16, ny=16, size=2.0, quads=True)
    bm = bmesh.new()
    bm.from_mesh(ob.data)
    inner = [f for f in bm.faces if all(abs(v.co.x) < 0.26 and abs(v.co.y) < 0.26 for v in f.verts)]
    bmesh.ops.dissolve_faces(bm, faces=inner)
    bm.to_mesh(ob.data)
    bm.free()
    check(max(len(p.vertices) for p in ob.data.polygons) > 4, "no n-gon was made")
    fixed = slab_group(ob, "Fixed", 0, "<", -0.95)
    handle = slab_group(ob, "Handle", 0, ">", 0.95)
    return ob, fixed, handle


def check_matches_cli(what, got, ob, fixed, handle, matrix, path):
    """The evaluated positions equal the engine's (the CLI's) for the same handle matrix,
    within 1e-5 relative, and the evaluation took `path`: FAST when only the Handle Object
    moved the handle, GENERAL (a solve) when a modifier before this one moved it."""
    err = rel_err(got, cli_deform(ob, fixed, handle, matrix))
    md = ob.evaluated_get(bpy.context.evaluated_depsgraph_get()).modifiers["DiscreteElastica"]
    print("%s: max relative difference to the CLI %.3g, %s path" % (what, err,
                                                                   md.last_evaluation_path))
    check(err < 1e-5, "%s: differs from the engine by %.3g" % (what, err))
    check(md.last_evaluation_path == path, "%s: %s path, expected %s"
          % (what, md.last_evaluation_path, path))
    check(path == "FAST" or md.is_factorized, "%s: the general path without a factor" % what)
    check(0.0 < md.last_evaluation_time < 60.0,
          "%s: last evaluation time %r s" % (what, md.last_evaluation_time))


def test_quads_and_ngons_match_engine():
    ob, fixed, handle = plane_with_ngon()
    empty = bpy.data.objects.new("Driver", None)
    empty.location = (1.0, 0.0, 0.0)
    bpy.context.scene.collection.objects.link(empty)
    md = add_elastica(ob, handle_object=empty)
    check(bind(ob, md) == {"FINISHED"} and md.is_bound, "bind failed: %r" % md.error_message)
    bind_world = empty.matrix_world.copy()
    empty.location = (1.0, 0.0, 0.6)
    empty.rotation_euler = (0.0, math.radians(-30.0), 0.0)
    got = evaluated_coords(ob)
    check(md.error_message == "", md.error_message)
    T = empty.matrix_world @ bind_world.inverted()
    check_matches_cli("quads + n-gon", got, ob, fixed, handle, T, "FAST")


def test_hook_before_drives_handle():
    ob, fixed, handle = plane_with_ngon()
    hook_ob = bpy.data.objects.new("HookTarget", None)
    bpy.context.scene.collection.objects.link(hook_ob)
    hook = ob.modifiers.new("Hook", "HOOK")
    hook.object = hook_ob
    hook.vertex_indices_set(handle)
    md = add_elastica(ob)
    check(bind(ob, md) == {"FINISHED"} and md.is_bound, "bind failed: %r" % md.error_message)
    t = Vector((0.0, 0.0, 0.7))
    hook_ob.location = t
    got = evaluated_coords(ob)
    check(md.error_message == "", md.error_message)
    check_matches_cli("hook before", got, ob, fixed, handle, Matrix.Translation(t), "GENERAL")


def test_shape_key_before_drives_handle():
    ob, fixed, handle = plane_with_ngon()
    ob.shape_key_add(name="Basis")
    key = ob.shape_key_add(name="Lift")
    t = Vector((0.1, 0.0, 0.5))
    for i in handle:
        key.data[i].co = ob.data.vertices[i].co + t
    key.value = 0.0
    md = add_elastica(ob)
    check(bind(ob, md) == {"FINISHED"} and md.is_bound, "bind failed: %r" % md.error_message)
    check(np.array_equal(evaluated_coords(ob), coords(ob.data)), "at value 0 the mesh must rest")
    key.keyframe_insert("value", frame=1)
    key.value = 1.0
    key.keyframe_insert("value", frame=10)
    bpy.context.scene.frame_set(10)
    got = evaluated_coords(ob)
    check(md.error_message == "", md.error_message)
    check_matches_cli("shape key before", got, ob, fixed, handle, Matrix.Translation(t),
                      "GENERAL")
    bpy.context.scene.frame_set(1)
    check(np.abs(evaluated_coords(ob) - coords(ob.data)).max() < 1e-6,
          "back at frame 1 the mesh must rest again")


def test_armature_before_drives_handle():
    ob, fixed, handle = plane_with_ngon()
    arm_data = bpy.data.armatures.new("Rig")
    rig = bpy.data.objects.new("Rig", arm_data)
    bpy.context.scene.collection.objects.link(rig)
    bpy.context.view_layer.objects.active = rig
    bpy.ops.object.mode_set(mode="EDIT")
    bone = arm_data.edit_bones.new("Handle")  # deforms the vertex group of the same name
    bone.head = (1.0, 0.0, 0.0)
    bone.tail = (1.0, 0.0, 0.5)
    bpy.ops.object.mode_set(mode="OBJECT")
    arm = ob.modifiers.new("Armature", "ARMATURE")
    arm.object = rig
    md = add_elastica(ob)
    check(ob.modifiers[0] == arm and ob.modifiers[1] == md, "stack order")
    check(bind(ob, md) == {"FINISHED"} and md.is_bound, "bind failed: %r" % md.error_message)
    pb = rig.pose.bones["Handle"]
    pb.rotation_mode = "XYZ"
    pb.rotation_euler = (math.radians(25.0), 0.0, 0.0)
    pb.location = (0.0, 0.2, 0.0)
    bpy.context.view_layer.update()
    got = evaluated_coords(ob)
    check(md.error_message == "", md.error_message)
    # The armature moves the handle rigidly by the bone's pose relative to its rest pose.
    M = pb.matrix @ pb.bone.matrix_local.inverted()
    check_matches_cli("armature before", got, ob, fixed, handle, M, "GENERAL")


def test_subsurf_before_binds_the_subdivided_mesh():
    """A Subdivision Surface before the modifier: it binds and deforms the subdivided mesh
    (vertex groups are interpolated by OpenSubdiv); vertices of weight 1 keep their exact
    targets, and changing the subdivision level asks for a new bind."""
    ob, empty, _, _ = bar_with_driver(nx=3, ny=3, nz=12, size=(1.0, 1.0, 4.0),
                                      triangulate=False)
    sub = ob.modifiers.new("Subdivision", "SUBSURF")
    sub.levels = 1
    md = add_elastica(ob, handle_object=empty)
    check(bind(ob, md) == {"FINISHED"} and md.is_bound, "bind failed: %r" % md.error_message)
    n_sub = md.bind_vertex_count
    check(n_sub > len(ob.data.vertices), "bound %d vertices, not the subdivided mesh" % n_sub)
    md.show_viewport = False
    inp = evaluated_coords(ob)
    md.show_viewport = True
    check(np.array_equal(evaluated_coords(ob), inp), "bound at rest must not move")
    empty.location = (0.0, 0.6, 2.2)
    got = evaluated_coords(ob)
    check(md.error_message == "", md.error_message)
    check(np.all(np.isfinite(got)), "non-finite positions")
    # Weight-1 vertices of the subdivided mesh: the evaluated groups tell which.
    dg = bpy.context.evaluated_depsgraph_get()
    ob_eval = ob.evaluated_get(dg)
    me = ob_eval.to_mesh()
    gi = {g.name: g.index for g in ob.vertex_groups}
    w = {name: np.zeros(len(me.vertices)) for name in gi}
    for v in me.vertices:
        for g in v.groups:
            for name, idx in gi.items():
                if g.group == idx:
                    w[name][v.index] = g.weight
    ob_eval.to_mesh_clear()
    fixed = np.nonzero(w["Fixed"] >= 1.0)[0]
    handle = np.nonzero(w["Handle"] >= 1.0)[0]
    check(len(fixed) > 0 and len(handle) > 0, "no full-weight vertices after subdivision")
    check(np.array_equal(got[fixed], inp[fixed]), "fixed vertices moved")
    shift = np.array([0.0, 0.6, 0.2], dtype=np.float32)
    check(np.abs(got[handle] - (inp[handle] + shift)).max() < 1e-5, "handle off its target")
    check(np.abs(got - inp).max() > 0.1, "nothing moved")
    sub.levels = 2
    after = evaluated_coords(ob)
    check("bind again" in md.error_message,
          "a new subdivision level should ask for a new bind, got %r" % md.error_message)
    md.show_viewport = False
    check(np.array_equal(after, evaluated_coords(ob)), "on error the mesh must pass through")
    md.show_viewport = True


def test_displace_after_and_subsurf_on_top():
    ob, fixed, handle = plane_with_ngon()
    empty = bpy.data.objects.new("Driver", None)
    bpy.context.scene.collection.objects.link(empty)
    md = add_elastica(ob, handle_object=empty)
    check(bind(ob, md) == {"FINISHED"} and md.is_bound, "bind failed: %r" % md.error_message)
    empty.location = (0.0, 0.0, 0.5)
    alone = evaluated_coords(ob)
    rest = coords(ob.data)
    check(md.error_message == "", md.error_message)
    check(np.abs(alone[handle] - (rest[handle] + np.array([0.0, 0.0, 0.5]))).max() < 1e-5,
          "the handle does not follow the empty")
    check(np.array_equal(alone[fixed], rest[fixed]), "fixed vertices moved")
    free = np.setdiff1d(np.arange(len(rest)), np.concatenate([fixed, handle]))
    check(np.abs(alone[free] - rest[free]).max() > 0.1, "the free vertices did not deform")
    disp = ob.modifiers.new("Displace", "DISPLACE")
    disp.direction = "Z"
    disp.strength = 0.4  # no texture: offset (1 - mid_level) * strength = 0.2
    with_disp = evaluated_coords(ob)
    check(np.allclose(with_disp, alone + np.array([0.0, 0.0, 0.2]), atol=1e-6),
          "Displace after Discrete Elastica did not act on its result")
    sub = ob.modifiers.new("Subdivision", "SUBSURF")
    sub.levels = 2
    got = evaluated_coords(ob)
    # Reference: Subdivision Surface alone on a copy whose base mesh is the deformed result.
    ref_ob = ob.copy()
    ref_ob.data = ob.data.copy()
    bpy.context.scene.collection.objects.link(ref_ob)
    ref_ob.data.vertices.foreach_set("co", with_disp.astype(np.float32).ravel())
    ref_ob.data.update()
    ref_ob.modifiers.clear()
    s2 = ref_ob.modifiers.new("Subdivision", "SUBSURF")
    s2.levels = 2
    ref = evaluated_coords(ref_ob)
    check(got.shape == ref.shape and got.shape[0] > len(ob.data.vertices),
          "subdivision did not subdivide (%s)" % (got.shape,))
    err = float(np.abs(got - ref).max())
    print("under Subdivision Surface: %d vertices, max difference %.3g" % (got.shape[0], err))
    check(err < 1e-5, "subdivided result differs by %.3g" % err)


def test_edit_mode_evaluates_like_object_mode():
    ob, fixed, handle = plane_with_ngon()
    empty = bpy.data.objects.new("Driver", None)
    bpy.context.scene.collection.objects.link(empty)
    md = add_elastica(ob, handle_object=empty)
    check(bind(ob, md) == {"FINISHED"} and md.is_bound, "bind failed: %r" % md.error_message)
    empty.location = (0.0, 0.0, 0.5)
    obj_mode = evaluated_coords(ob)
    check(md.show_in_editmode, "modifier should be shown in Edit Mode by default")
    bpy.ops.object.mode_set(mode="EDIT")
    edit_mode = evaluated_coords(ob)
    bpy.ops.object.mode_set(mode="OBJECT")
    err = float(np.abs(obj_mode - edit_mode).max())
    print("edit mode vs object mode: %.3g" % err)
    check(err < 1e-6, "edit mode result differs by %.3g" % err)
    check(np.abs(edit_mode - coords(ob.data)).max() > 0.1, "edit mode result not deformed")


run([test_quads_and_ngons_match_engine, test_hook_before_drives_handle,
     test_shape_key_before_drives_handle, test_armature_before_drives_handle,
     test_subsurf_before_binds_the_subdivided_mesh,
     test_displace_after_and_subsurf_on_top, test_edit_mode_evaluates_like_object_mode])
