"""An older file (issue 8): tests/blender/data/legacy_one_handle.blend was written by a Blender
from before the handle list (tests/blender/make_legacy_file.py says how), with one Handle group
(given inverted), Handle Object and bind matrix in the modifier, and Smoothed Rotations without
a rotation smoothing setting. Loaded from the command line, it must come back as one handle with
that group, invert flag, object and bind matrix, with the default rotation smoothing, and
evaluate the posed frame as the old Blender did."""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from elastica_testlib import *  # noqa: E402,F401,F403


def test_legacy_file_loads_as_one_handle():
    check(os.path.basename(bpy.data.filepath) == "legacy_one_handle.blend",
          "file not loaded (%r)" % bpy.data.filepath)
    scene = bpy.context.scene
    for name in ("Bar", "Driver"):
        check(name in bpy.data.objects, "object %s missing" % name)
        if name not in scene.objects:
            scene.collection.objects.link(bpy.data.objects[name])
    ob = bpy.data.objects["Bar"]
    md = ob.modifiers[0]
    check("handle_vertex_group" not in md.bl_rna.properties, "the old single-handle RNA is back")
    check(md.is_bound, "the old bind was not kept")
    check(len(md.handles) == 1, "%d handles, expected 1" % len(md.handles))
    h = md.handles[0]
    check(h.vertex_group == "NotHandle", "group %r" % h.vertex_group)
    check(h.invert_vertex_group, "the invert flag was lost")
    check(h.object == bpy.data.objects["Driver"], "Handle Object %r" % h.object)
    stored = np.array(ob["bind_matrix"]).reshape(4, 4)
    got_mat = np.array([list(r) for r in h.matrix_bind])
    check(np.abs(got_mat - stored).max() < 1e-6 and np.abs(stored - np.eye(4)).max() > 0.1,
          "bind matrix %s, expected %s" % (got_mat.tolist(), stored.tolist()))
    check(md.detail_type == "SR_ARAP", "detail %r" % md.detail_type)
    default = md.bl_rna.properties["rotation_smoothing"].default
    check(md.rotation_smoothing == default == 1.0,
          "rotation smoothing %g (default %g)" % (md.rotation_smoothing, default))
    check(not md.has_saved_basis, "an old file has no basis")
    got = evaluated_coords(ob)
    check(md.error_message == "", md.error_message)
    expected = np.array(ob["expected_positions"]).reshape(-1, 3)
    rest = coords(ob.data)
    diag = float(np.linalg.norm(rest.max(axis=0) - rest.min(axis=0)))
    err = float(np.abs(got - expected).max()) / diag
    print("legacy file: one handle; posed frame %.3g of the bbox diagonal from the old Blender"
          % err)
    check(np.abs(got - rest).max() > 0.1, "the posed frame does not deform")
    check(err < 1e-6, "the posed frame differs from the old Blender's by %.3g" % err)


run([test_legacy_file_loads_as_one_handle])
