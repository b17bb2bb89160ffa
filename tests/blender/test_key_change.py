"""After bind, an evaluation that only follows the handles' objects neither reads the vertex
groups nor hashes the rest mesh (the key check relies on the depsgraph's update tags, see
key_is_current in the modifier). These tests change what the bind depends on after several
such evaluations and check that the next evaluation sees it: a triangulation changed with the
same vertex, edge and face counts, a vertex moved out of the handle group, a soft weight
changed, Preserve Volume turned on, and the group changed while the modifier is switched off. Each result must equal that of a second object, identical after the change, bound
afresh (the same engine input, so the same positions)."""
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from elastica_testlib import *  # noqa: E402,F401,F403


def two_bars(**props):
    """The bar and its driver, and a twin bar (its own mesh, same groups) driven by the same
    empty; both with a modifier, the first one bound at the empty's rest transform."""
    # Cells of 0.25 x 0.33: on square cells the cotan weights do not depend on the diagonal.
    ob, empty, fixed, handle = bar_with_driver(nx=4, ny=4, nz=12, size=(1.0, 1.0, 4.0))
    twin = ob.copy()
    twin.data = ob.data.copy()
    twin.name = "Twin"
    bpy.context.scene.collection.objects.link(twin)
    md = add_elastica(ob, handle_object=empty, **props)
    md_twin = add_elastica(twin, handle_object=empty, **props)
    check(bind(ob, md) == {"FINISHED"} and md.is_bound, "bind failed: %r" % md.error_message)
    return ob, twin, md, md_twin, empty, fixed, handle


def animate(ob, empty, steps=3):
    """Moves the empty a few times, evaluating after each move: after the first evaluation the
    key is known and the following ones take the cheap check."""
    out = None
    for k in range(steps):
        empty.location = (0.0, 0.1 * (k + 1), 2.0)
        empty.rotation_euler = (math.radians(10.0 * (k + 1)), 0.0, 0.0)
        out = evaluated_coords(ob)
    return out


def compare_with_twin(what, ob, twin, md, md_twin, empty, before):
    """Evaluates the changed bar at a new pose, then binds the twin at the rest pose and
    evaluates it at the same pose: the two must agree (and differ from before the change)."""
    rest = (empty.location.copy(), empty.rotation_euler.copy())
    pose = ((0.0, 0.4, 2.2), (math.radians(35.0), 0.0, 0.0))
    empty.location, empty.rotation_euler = pose
    got = evaluated_coords(ob)
    check(md.error_message == "", "%s: %r" % (what, md.error_message))
    empty.location, empty.rotation_euler = (0.0, 0.0, 2.0), (0.0, 0.0, 0.0)
    bpy.context.view_layer.update()
    check(bind(twin, md_twin) == {"FINISHED"} and md_twin.is_bound,
          "%s: twin bind failed: %r" % (what, md_twin.error_message))
    empty.location, empty.rotation_euler = pose
    want = evaluated_coords(twin)
    empty.location, empty.rotation_euler = rest
    err = float(np.abs(got - want).max())
    old = float(np.abs(got - before).max())
    print("%s: max difference to the twin bound afresh %.3g; to the result before the change "
          "at the same pose %.3g" % (what, err, old))
    check(err < 1e-6, "%s: the change after bind was not seen (%.3g from the twin)" % (what, err))
    check(old > 1e-4, "%s: the change should change the result (%.3g)" % (what, old))


def pose_result(ob, empty):
    """The bar's result at the pose compare_with_twin uses, before the change."""
    rest = (empty.location.copy(), empty.rotation_euler.copy())
    empty.location, empty.rotation_euler = (0.0, 0.4, 2.2), (math.radians(35.0), 0.0, 0.0)
    out = evaluated_coords(ob)
    empty.location, empty.rotation_euler = rest
    return out


def test_triangulation_changed_same_counts():
    ob, twin, md, md_twin, empty, fixed, handle = two_bars()
    animate(ob, empty)
    before = pose_result(ob, empty)
    counts = (len(ob.data.vertices), len(ob.data.edges), len(ob.data.polygons))
    # Turn the diagonals of the free middle's triangles: other triangles, the same counts.
    for me in (ob.data, twin.data):
        bm = bmesh.new()
        bm.from_mesh(me)
        edges = [e for e in bm.edges
                 if all(abs(v.co.z) < 1.0 for v in e.verts) and e.is_manifold
                 and abs(e.verts[0].co.z - e.verts[1].co.z) > 1e-6
                 and (e.verts[0].co - e.verts[1].co).length > 0.26]
        check(len(edges) > 4, "no diagonal to turn")
        bmesh.ops.rotate_edges(bm, edges=edges[::3], use_ccw=False)
        bm.to_mesh(me)
        bm.free()
        me.update()
    check((len(ob.data.vertices), len(ob.data.edges), len(ob.data.polygons)) == counts,
          "the counts changed")
    compare_with_twin("triangulation", ob, twin, md, md_twin, empty, before)


def test_handle_group_changed():
    ob, twin, md, md_twin, empty, fixed, handle = two_bars()
    animate(ob, empty)
    before = pose_result(ob, empty)
    # Half the handle vertices leave the handle group (they become free).
    for o in (ob, twin):
        o.vertex_groups["Handle"].remove(handle[::2])
    compare_with_twin("handle group", ob, twin, md, md_twin, empty, before)


def test_soft_weight_changed():
    ob, twin, md, md_twin, empty, fixed, handle = two_bars(constraint_type="SOFT")
    animate(ob, empty)
    before = pose_result(ob, empty)
    for o in (ob, twin):
        o.vertex_groups["Handle"].add(handle, 0.05, "REPLACE")
    compare_with_twin("soft weight", ob, twin, md, md_twin, empty, before)


def test_preserve_volume_turned_on():
    """As Rigid As Possible, then Preserve Volume turned on after bind: the next evaluation
    rebuilds the handle with it (and starts cold, as the twin bound afresh does)."""
    ob, twin, md, md_twin, empty, fixed, handle = two_bars(detail_type="ARAP")
    animate(ob, empty)
    before = pose_result(ob, empty)
    md.use_preserve_volume = True
    md_twin.use_preserve_volume = True
    compare_with_twin("preserve volume", ob, twin, md, md_twin, empty, before)


def test_handle_group_changed_while_disabled():
    """The modifier off while the group changes (a weight-painting workflow): the change is
    consumed by an update that does not evaluate the modifier, and must still be seen when it
    is switched back on."""
    ob, twin, md, md_twin, empty, fixed, handle = two_bars()
    animate(ob, empty)
    before = pose_result(ob, empty)
    md.show_viewport = False
    evaluated_coords(ob)
    for o in (ob, twin):
        o.vertex_groups["Handle"].remove(handle[::2])
    evaluated_coords(ob)
    animate(ob, empty, steps=2)
    md.show_viewport = True
    compare_with_twin("handle group while disabled", ob, twin, md, md_twin, empty, before)


run([test_triangulation_changed_same_counts, test_handle_group_changed, test_soft_weight_changed,
     test_preserve_volume_turned_on, test_handle_group_changed_while_disabled])
