"""Run on handles.blend (test_handles.py) in a new Blender process (issue 8 and 10):
- the two handles come back with their groups and objects;
- the saved basis is read back and every frame evaluates on the fast path without factoring,
  with positions identical (bitwise) to those of the process that saved the file;
- a fixed vertex moved in the input (nothing the basis covers) switches to the general path,
  which factorizes once and holds that vertex at its input; moved back, the fast path gives the
  saved positions again."""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from elastica_testlib import *  # noqa: E402,F401,F403

FRAMES = [1, 6, 12]


def eval_modifier(ob):
    dg = bpy.context.evaluated_depsgraph_get()
    return ob.evaluated_get(dg).modifiers[0]


def test_reloaded_handles_evaluate_fast_without_factoring():
    ob = bpy.data.objects["Bar"]
    md = ob.modifiers[0]
    check(md.is_bound and md.has_saved_basis, "bind or basis not saved (bound %s, basis %s)"
          % (md.is_bound, md.has_saved_basis))
    check([(h.vertex_group, h.object.name) for h in md.handles] ==
          [("Top", "DriverTop"), ("Middle", "DriverMiddle")], "handles not restored")
    expected = np.load(os.path.join(ARTIFACTS, "handles_frames.npy"))
    for k, f in enumerate(FRAMES):
        bpy.context.scene.frame_set(f)
        got = evaluated_coords(ob)
        mde = eval_modifier(ob)
        check(md.error_message == "", "frame %d: %r" % (f, md.error_message))
        check(mde.last_evaluation_path == "FAST", "frame %d: %s" % (f, mde.last_evaluation_path))
        check(not mde.is_factorized, "frame %d: factorized although on the fast path" % f)
        diff = float(np.abs(got - expected[k]).max())
        print("frame %d: fast path, not factorized, %.3g from the saving process" % (f, diff))
        check(diff == 0.0, "frame %d: reloaded positions differ by %.3g" % (f, diff))

    # A fixed vertex moved in the input: the general path, factorized once.
    fixed = [i for i, v in enumerate(ob.data.vertices) if v.co.z < -2.9]
    v = ob.data.vertices[fixed[0]]
    x0 = v.co.x
    v.co.x = x0 + 0.05
    moved_to = np.array(v.co)
    ob.data.update()
    got = evaluated_coords(ob)
    mde = eval_modifier(ob)
    check(md.error_message == "", md.error_message)
    check(mde.last_evaluation_path == "GENERAL", "path %s" % mde.last_evaluation_path)
    check(mde.is_factorized, "the general path did not factorize")
    check(np.abs(got[fixed[0]] - moved_to).max() == 0.0, "the moved fixed vertex is not held")
    check(np.abs(got - expected[-1]).max() > 1e-4, "moving a fixed vertex changed nothing")
    v.co.x = x0
    ob.data.update()
    got = evaluated_coords(ob)
    mde = eval_modifier(ob)
    check(mde.last_evaluation_path == "FAST" and mde.is_factorized, "back: %s, factorized %s"
          % (mde.last_evaluation_path, mde.is_factorized))
    diff = float(np.abs(got - expected[-1]).max())
    check(diff == 0.0, "back on the fast path the positions differ by %.3g" % diff)


run([test_reloaded_handles_evaluate_fast_without_factoring])
