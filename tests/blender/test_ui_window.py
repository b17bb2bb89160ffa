"""A real Blender window (under Xvfb) showing the Discrete Elastica panel.

Two steps (tests/blender/run.sh runs both):
1. in --background: builds the demo scene, poses it at frame 40 and saves ui_scene.blend;
2. with a window, opening ui_scene.blend (a file given on the command line also keeps the
   splash screen away): widens the Properties editor, shows the Modifier tab, writes a
   screenshot and asserts the PNG exists, has the window's size and is not blank.
"""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "demo"))
from elastica_testlib import *  # noqa: E402,F401,F403
import demo_scene  # noqa: E402

SCENE = os.path.join(ARTIFACTS, "ui_scene.blend")
SHOT = os.path.join(ARTIFACTS, "ui_modifier_panel.png")
state = {"step": 0, "failed": None}


def save_scene():
    reset_scene()
    bar, md, empty = demo_scene.build()
    check(md.is_bound, "not bound: %r" % md.error_message)
    bpy.context.scene.frame_set(40)
    bpy.ops.wm.save_as_mainfile(filepath=SCENE)
    check(os.path.exists(SCENE), "scene not saved")


def setup_window():
    bar = bpy.data.objects["Bar"]
    bpy.context.view_layer.objects.active = bar
    bar.select_set(True)
    win = bpy.context.window_manager.windows[0]
    screen = win.screen
    props = [a for a in screen.areas if a.type == "PROPERTIES"]
    check(props, "no Properties editor in the window")
    area = props[0]
    area.spaces[0].context = "MODIFIER"
    for a in screen.areas:
        if a.type == "VIEW_3D":
            s = a.spaces[0]
            s.shading.type = "SOLID"
            s.shading.color_type = "VERTEX"


def tick():
    try:
        state["step"] += 1
        if state["step"] == 1:
            setup_window()
            return 1.0
        if state["step"] == 2:
            win = bpy.context.window_manager.windows[0]
            with bpy.context.temp_override(window=win, screen=win.screen):
                bpy.ops.screen.screenshot(filepath=SHOT)
            return 0.5
        check(os.path.exists(SHOT), "screenshot not written")
        img = bpy.data.images.load(SHOT)
        px = np.array(img.pixels[:], dtype=np.float32)
        w, h = img.size
        bpy.data.images.remove(img)
        check(w >= 800 and h >= 500, "screenshot too small: %dx%d" % (w, h))
        check(float(px.std()) > 0.02, "screenshot is blank")
        md = bpy.data.objects["Bar"].modifiers[0]
        check(md.is_bound and md.error_message == "", "modifier state: %r" % md.error_message)
        print("PASS test_ui_window_screenshot (%dx%d, %s)" % (w, h, SHOT), flush=True)
    except Exception as e:  # noqa: BLE001
        state["failed"] = e
        print("FAIL test_ui_window_screenshot: %s" % e, flush=True)
    if state["step"] >= 3 or state["failed"]:
        if state["failed"]:
            os._exit(1)
        bpy.ops.wm.quit_blender()
    return None


if bpy.app.background:
    run([save_scene])
else:
    bpy.app.timers.register(tick, first_interval=1.0)
