"""A Workbench render of the deformed bar (needs a GL context: run under Xvfb). Asserts the
image shows the bar (not empty) and that the deformed frame differs from the rest frame, and
that a detail mode renders a frame the same whatever was rendered before it (renders start
every frame cold: a render farm's chunks give the frames of one local render)."""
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


def test_detail_mode_render_does_not_depend_on_the_frames_before():
    """ARAP at 2 iterations depends on its start (tests/blender/test_reference.py): frame 40
    rendered as the last frame of an animation 30-40 (one render depsgraph evaluating 30..40 in
    turn) and rendered alone must be the same image, and the same as a second render alone."""
    reset_scene()
    bar, md, empty = demo_scene.build(bind=False)
    md.detail_type = "ARAP"
    md.detail_iterations = 2
    md.detail_tolerance = 1e-9
    with bpy.context.temp_override(object=bar, active_object=bar):
        bpy.ops.object.discrete_elastica_bind(modifier=md.name)
    check(md.is_bound, "ARAP bar not bound: %r" % md.error_message)
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 30, 40
    scene.render.filepath = os.path.join(ARTIFACTS, "render_arap_anim_####")
    bpy.ops.render.render(animation=True)
    anim_path = scene.render.frame_path(frame=40)
    check(os.path.exists(anim_path), "animation frame 40 not written: %s" % anim_path)
    img = bpy.data.images.load(anim_path)
    anim = np.array(img.pixels[:], dtype=np.float32)
    bpy.data.images.remove(img)
    alone = render_frame(40, os.path.join(ARTIFACTS, "render_arap_alone.png")).ravel()
    again = render_frame(40, os.path.join(ARTIFACTS, "render_arap_again.png")).ravel()
    check(md.error_message == "", md.error_message)
    print("ARAP frame 40: animation vs alone max pixel difference %.3g, alone vs again %.3g" %
          (float(np.abs(anim - alone).max()), float(np.abs(alone - again).max())))
    check(np.array_equal(alone, again), "two renders of frame 40 alone differ")
    check(np.array_equal(anim, alone),
          "frame 40 rendered after 30-39 differs from frame 40 rendered alone")


run([test_workbench_render_of_deformed_bar,
     test_detail_mode_render_does_not_depend_on_the_frames_before])
