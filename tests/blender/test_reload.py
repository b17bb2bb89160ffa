"""Run on reference.blend in a new Blender process: the saved bind gives the same
deformation, without pressing Bind again."""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from elastica_testlib import *  # noqa: E402,F401,F403

FRAMES = [1, 8, 16, 24]


def test_reloaded_file_deforms_identically():
    ob = bpy.data.objects["Bar"]
    md = ob.modifiers[0]
    check(md.type == "DISCRETE_ELASTICA", "modifier missing after reload")
    check(md.is_bound, "bind not saved in the file")
    check(md.bind_vertex_count == len(ob.data.vertices), "bind vertex count not saved")
    expected = np.load(os.path.join(ARTIFACTS, "reference_frames.npy"))
    for k, f in enumerate(FRAMES):
        bpy.context.scene.frame_set(f)
        got = evaluated_coords(ob)
        check(md.error_message == "", "frame %d: error %r" % (f, md.error_message))
        diff = float(np.abs(got - expected[k]).max())
        print("frame %d: max difference to the first process %.3g" % (f, diff))
        check(diff == 0.0, "frame %d: reloaded deformation differs by %.3g" % (f, diff))


run([test_reloaded_file_deforms_identically])
