"""A Workbench render of the deformed bar (needs a GL context: run under Xvfb). Asserts the
image shows the bar (not empty) and that the deformed frame differs from the rest frame."""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "demo"))
from elastica_testlib import *  # noqa: E402,F401,F403
import demo_scene  # noqa: E402


def render_frame(frame, path):
    scene = bpy.context.scene
    scene.frame_set(frame)
    scene.render.filepath = path
    bpy.ops.render.render(write_still=True)
    check(os.path.exists(path), "render not written: %s" % path)
    img = bpy.data.images.load(path)
    px = np.array(img.pixels[:], dtype=np.float32).reshape(img.size[1], img.size[0], 4)
    bpy.data.images.remove(img)
    return px


def test_workbench_render_of_deformed_bar():
    reset_scene()
    bar, md, empty = demo_scene.build()
    check(md.is_bound, "demo bar not bound: %r" % md.error_message)
    rest = render_frame(1, os.path.join(ARTIFACTS, "render_rest.png"))
    bent = render_frame(40, os.path.join(ARTIFACTS, "render_deformed.png"))
    check(md.error_message == "", md.error_message)
    bg = rest[0, 0, :3]
    covered = np.mean(np.any(np.abs(bent[:, :, :3] - bg) > 0.05, axis=2))
    print("bar covers %.1f%% of the deformed frame" % (100 * covered))
    check(covered > 0.03, "the deformed render looks empty")
    # Handle green pixels present (the handle end is visible).
    green = np.mean((bent[:, :, 1] > bent[:, :, 0] + 0.15) & (bent[:, :, 1] > bent[:, :, 2] + 0.15))
    check(green > 1e-4, "no handle (green) pixels in the render")
    diff = float(np.mean(np.abs(bent - rest)))
    check(diff > 0.005, "deformed frame looks like the rest frame (%.4f)" % diff)


run([test_workbench_render_of_deformed_bar])
