"""Opens a real Blender window (under Xvfb), shows the Discrete Elastica panel in the
Properties editor's Modifier tab and writes a screenshot; asserts the PNG exists and is not
blank. Runs without --background."""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "demo"))
from elastica_testlib import *  # noqa: E402,F401,F403
import demo_scene  # noqa: E402

SHOT = os.path.join(ARTIFACTS, "ui_modifier_panel.png")
state = {"step": 0, "failed": None}


def setup():
    bpy.context.preferences.view.show_splash = False
    # Remove the default objects, build the demo, pose it at frame 40.
    for ob in list(bpy.data.objects):
        bpy.data.objects.remove(ob)
    bar, md, empty = demo_scene.build()
    check(md.is_bound, "not bound: %r" % md.error_message)
    bpy.context.scene.frame_set(40)
    for window in bpy.context.window_manager.windows:
        for area in window.screen.areas:
            if area.type == "PROPERTIES":
                for space in area.spaces:
                    if space.type == "PROPERTIES":
                        space.context = "MODIFIER"
            if area.type == "VIEW_3D":
                for space in area.spaces:
                    if space.type == "VIEW_3D":
                        space.shading.type = "SOLID"
                        space.shading.color_type = "VERTEX"
                        space.overlay.show_floor = True
        # A wider Properties editor so that the whole panel is readable.
        for area in window.screen.areas:
            if area.type == "OUTLINER":
                area.type = "PROPERTIES"
                area.spaces[0].context = "MODIFIER"


def tick():
    try:
        state["step"] += 1
        if state["step"] == 1:
            setup()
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
        print("PASS test_ui_window_screenshot (%dx%d, %s)" % (w, h, SHOT), flush=True)
    except Exception as e:  # noqa: BLE001
        state["failed"] = e
        print("FAIL test_ui_window_screenshot: %s" % e, flush=True)
    finally:
        if state["step"] >= 3 or state["failed"]:
            code = 1 if state["failed"] else 0
            bpy.ops.wm.quit_blender() if code == 0 else os._exit(1)
    return None


bpy.app.timers.register(tick, first_interval=1.0)
