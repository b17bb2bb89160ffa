"""Every error shows its message in the modifier and passes the mesh through unchanged."""
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from elastica_testlib import *  # noqa: E402,F401,F403


def small_bar():
    return bar_with_driver(nx=3, ny=3, nz=12, size=(1.0, 1.0, 4.0))


def expect_error(ob, md, fragment, input_co=None):
    got = evaluated_coords(ob)
    msg = md.error_message
    check(fragment.lower() in msg.lower(), "expected an error containing %r, got %r" % (fragment, msg))
    inp = coords(ob.data) if input_co is None else input_co
    check(np.array_equal(got, inp, equal_nan=True),
          "mesh not passed through unchanged on error %r" % msg)
    print("error shown: %r" % msg)


def test_no_group():
    ob, empty, fixed, handle = small_bar()
    md = add_elastica(ob, fixed=None, handle=None)
    res = bind(ob, md)
    check(isinstance(res, str) and "vertex group" in res, "Bind should report an error: %r" % (res,))
    check(not md.is_bound, "bound without any vertex group")
    expect_error(ob, md, "Set a Fixed vertex group or add a handle")


def test_empty_group():
    ob, empty, fixed, handle = small_bar()
    ob.vertex_groups.new(name="Nothing")
    md = add_elastica(ob, fixed="Fixed", handle="Nothing")
    res = bind(ob, md)
    check(isinstance(res, str) and "empty" in res, "Bind should report an error: %r" % (res,))
    check(not md.is_bound, "bound with an empty handle group")
    expect_error(ob, md, "'Nothing' is empty")


def test_missing_group_after_bind():
    ob, empty, fixed, handle = small_bar()
    md = add_elastica(ob, handle_object=empty)
    check(bind(ob, md) == {"FINISHED"} and md.is_bound, "bind failed")
    empty.location = (0.0, 0.5, 2.0)
    check(np.abs(evaluated_coords(ob) - coords(ob.data)).max() > 0.1, "the bar did not deform")
    ob.vertex_groups.remove(ob.vertex_groups["Handle"])
    ob.data.update()
    # Blender keeps the modifier's group name: the group is reported missing.
    check(md.handles[0].vertex_group == "Handle", "the modifier's group name was cleared")
    expect_error(ob, md, "Handle vertex group 'Handle' not found")


def test_vertex_count_changed():
    ob, empty, fixed, handle = small_bar()
    md = add_elastica(ob, handle_object=empty)
    check(bind(ob, md) == {"FINISHED"} and md.is_bound, "bind failed")
    n = len(ob.data.vertices)
    bm = bmesh.new()
    bm.from_mesh(ob.data)
    bm.verts.new((5.0, 5.0, 5.0))
    bm.to_mesh(ob.data)
    bm.free()
    ob.data.update()
    expect_error(ob, md, "Vertices changed from %d to %d, bind again" % (n, n + 1))


def test_nan_handle_coordinate():
    ob, empty, fixed, handle = small_bar()
    md = add_elastica(ob, handle_object=empty)
    check(bind(ob, md) == {"FINISHED"} and md.is_bound, "bind failed")
    empty.rotation_euler = (0.3, 0.0, 0.0)
    ob.data.vertices[handle[0]].co = (float("nan"), 0.0, 0.0)
    ob.data.update()
    expect_error(ob, md, "vertex %d" % handle[0])


def test_unconstrained_component_is_singular():
    reset_scene()
    ob = grid_bar(nx=2, ny=2, nz=6, size=(1.0, 1.0, 3.0))
    # A second, separate island with no fixed or handle vertex.
    bm = bmesh.new()
    bm.from_mesh(ob.data)
    bmesh.ops.create_icosphere(bm, subdivisions=2, radius=0.5,
                               matrix=Matrix.Translation((5.0, 0.0, 0.0)))
    bm.to_mesh(ob.data)
    bm.free()
    slab_group(ob, "Fixed", 2, "<", -1.4)
    slab_group(ob, "Handle", 2, ">", 1.4)
    md = add_elastica(ob)
    res = bind(ob, md)
    check(isinstance(res, str) and "component" in res, "Bind should report an error: %r" % (res,))
    check(not md.is_bound, "bound although a component has no constraint")
    expect_error(ob, md, "component")


def test_faces_changed_same_vertex_count():
    ob, empty, fixed, handle = small_bar()
    md = add_elastica(ob, handle_object=empty)
    check(bind(ob, md) == {"FINISHED"} and md.is_bound, "bind failed")
    # Re-triangulate one quad's diagonal: the same vertices, other triangles.
    bm = bmesh.new()
    bm.from_mesh(ob.data)
    bm.faces.ensure_lookup_table()
    n_before = len(bm.faces)
    bmesh.ops.delete(bm, geom=[bm.faces[0]], context="FACES_ONLY")
    bm.to_mesh(ob.data)
    bm.free()
    ob.data.update()
    check(len(ob.data.polygons) == n_before - 1, "a face should be gone")
    expect_error(ob, md, "bind again")


def test_points_only_mesh():
    reset_scene()
    me = bpy.data.meshes.new("Cloud")
    me.from_pydata([(0, 0, 0), (1, 0, 0), (0, 1, 0), (1, 1, 1)], [], [])
    ob = bpy.data.objects.new("Cloud", me)
    bpy.context.scene.collection.objects.link(ob)
    ob.vertex_groups.new(name="Fixed").add([0], 1.0, "REPLACE")
    ob.vertex_groups.new(name="Handle").add([3], 1.0, "REPLACE")
    md = add_elastica(ob)
    res = bind(ob, md)
    check(isinstance(res, str), "binding a mesh without faces should report an error")
    check(not md.is_bound, "bound a mesh without faces")
    expect_error(ob, md, "no faces to deform")


def test_nonmanifold_and_degenerate_faces_bind():
    """Three faces on one edge (a fin), a bow-tie vertex, and a zero-area face of two doubles
    on a grid vertex (unmerged duplicates): the modifier binds and deforms, exact at the
    constraints, all finite, and the doubles move exactly with the vertex they sit on."""
    reset_scene()
    ob = grid_plane(nx=8, ny=8, size=2.0, quads=True)
    bm = bmesh.new()
    bm.from_mesh(ob.data)
    bm.verts.ensure_lookup_table()
    # A fin: a third face on an interior edge.
    e = next(e for e in bm.edges if not e.is_boundary and abs(e.verts[0].co.x) < 0.3
             and abs(e.verts[1].co.x) < 0.3)
    a, b = e.verts
    top = bm.verts.new(((a.co.x + b.co.x) / 2, (a.co.y + b.co.y) / 2, 0.4))
    bm.faces.new((a, b, top))
    # A bow-tie: a triangle touching the corner vertex only.
    corner = min(bm.verts, key=lambda v: v.co.x + v.co.y)
    p = bm.verts.new((corner.co.x - 0.3, corner.co.y - 0.1, 0.0))
    q = bm.verts.new((corner.co.x - 0.1, corner.co.y - 0.3, 0.0))
    bm.faces.new((corner, p, q))
    # A zero-area face: three distinct vertices at one point, glued to the grid.
    far = max(bm.verts, key=lambda v: v.co.y - abs(v.co.x))
    z1 = bm.verts.new(far.co)
    z2 = bm.verts.new(far.co)
    bm.faces.new((far, z1, z2))
    bm.verts.index_update()
    doubles = (far.index, z1.index, z2.index)
    bm.to_mesh(ob.data)
    bm.free()
    fixed = slab_group(ob, "Fixed", 0, "<", -0.95)
    handle = slab_group(ob, "Handle", 0, ">", 0.95)
    empty = bpy.data.objects.new("Driver", None)
    empty.location = (1.0, 0.0, 0.0)
    bpy.context.scene.collection.objects.link(empty)
    md = add_elastica(ob, handle_object=empty)
    res = bind(ob, md)
    check(res == {"FINISHED"} and md.is_bound, "bind failed: %r %r" % (res, md.error_message))
    empty.location = (1.0, 0.0, 0.5)
    got = evaluated_coords(ob)
    check(md.error_message == "", "error: %r" % md.error_message)
    check(np.all(np.isfinite(got)), "non-finite positions")
    rest = coords(ob.data)
    check(np.array_equal(got[fixed], rest[fixed]), "fixed vertices moved")
    check(np.abs(got[handle] - (rest[handle] + np.array([0, 0, 0.5], np.float32))).max() < 1e-6,
          "handle vertices not at their targets")
    check(np.abs(got - rest).max() > 0.1, "nothing moved")
    f, a, b = doubles
    check(np.abs(got[f] - rest[f]).max() > 1e-3, "the doubled vertex should move")
    check(np.array_equal(got[a], got[f]) and np.array_equal(got[b], got[f]),
          "the doubles do not follow the vertex they sit on")


def test_preserve_volume_needs_a_closed_mesh():
    """Preserve Volume on an open mesh (a grid): Bind reports that it needs a closed mesh, the
    panel shows it and the mesh passes through unchanged; turned off, the same mesh binds."""
    reset_scene()
    ob = grid_plane(nx=8, ny=8, size=2.0, quads=False)
    slab_group(ob, "Fixed", 0, "<", -0.95)
    slab_group(ob, "Handle", 0, ">", 0.95)
    md = add_elastica(ob, detail_type="ARAP", use_preserve_volume=True)
    res = bind(ob, md)
    check(isinstance(res, str) and "closed" in res, "Bind should report an error: %r" % (res,))
    check(not md.is_bound, "bound an open mesh with preserve volume")
    expect_error(ob, md, "closed mesh")
    md.use_preserve_volume = False
    res = bind(ob, md)
    check(res == {"FINISHED"} and md.is_bound, "bind failed: %r %r" % (res, md.error_message))


def test_unbind_restores_input():
    ob, empty, fixed, handle = small_bar()
    md = add_elastica(ob, handle_object=empty)
    check(bind(ob, md) == {"FINISHED"} and md.is_bound, "bind failed")
    empty.rotation_euler = (0.5, 0.0, 0.0)
    moved = evaluated_coords(ob)
    check(np.abs(moved - coords(ob.data)).max() > 0.05, "handle rotation did not deform")
    bind(ob, md)  # toggles: unbind
    check(not md.is_bound, "still bound after Unbind")
    check(np.array_equal(evaluated_coords(ob), coords(ob.data)), "unbound mesh differs from input")


run([test_faces_changed_same_vertex_count, test_points_only_mesh,
     test_nonmanifold_and_degenerate_faces_bind, test_no_group, test_empty_group, test_missing_group_after_bind, test_vertex_count_changed,
     test_nan_handle_coordinate, test_unconstrained_component_is_singular,
     test_preserve_volume_needs_a_closed_mesh, test_unbind_restores_input])
