"""A bind of a large mesh as a job (issue 8), in a real Blender window under Xvfb:
- Bind on a 360k-vertex plane returns at once; while the job runs the modifier is unbound and
  says it is binding, the window keeps handling its timers (the longest gap between two 50 ms
  timer ticks is measured and must stay under 1 s: a bind in the foreground blocks for the
  whole bind; no 3D view draws the plane, whose drawing by Xvfb's software rasterizer alone
  takes seconds), and the status bar shows the job's progress (a screenshot is kept);
- Esc, pressed as a real key (XTest, what a user's key press sends), cancels it: the modifier
  is unbound and its panel says the bind was cancelled, naming the stage it stopped in;
- Bind again, left to finish: the modifier is bound, evaluates without error and the handle
  follows its object.
tests/blender/run.sh runs it with a window (no --background); docs/images/bind_job_progress.png is
such a screenshot."""
import os
import re
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from elastica_testlib import *  # noqa: E402,F401,F403

SHOT = os.path.join(ARTIFACTS, "bind_job_progress.png")
state = {"step": "start", "t": 0.0, "ticks": [], "failed": None, "log": []}


def build():
    # What is measured is the window's own responsiveness, not the software rasterizer of Xvfb
    # drawing 360k vertices (a second or more per redraw there): no 3D view draws the plane.
    for area in bpy.context.window_manager.windows[0].screen.areas:
        if area.type == "VIEW_3D":
            area.type = "TEXT_EDITOR"
    for ob in list(bpy.data.objects):
        bpy.data.objects.remove(ob)
    ob = grid_plane(nx=600, ny=600, size=2.0)
    co = coords(ob.data)
    fixed = np.nonzero(co[:, 0] < -0.95)[0].tolist()
    handle = np.nonzero(co[:, 0] > 0.95)[0].tolist()
    ob.vertex_groups.new(name="Fixed").add(fixed, 1.0, "REPLACE")
    ob.vertex_groups.new(name="Handle").add(handle, 1.0, "REPLACE")
    empty = bpy.data.objects.new("Driver", None)
    empty.location = (1.0, 0.0, 0.0)
    bpy.context.scene.collection.objects.link(empty)
    md = add_elastica(ob, handle_object=empty)
    return ob, md, empty


def press_bind(ob, md):
    win = bpy.context.window_manager.windows[0]
    with bpy.context.temp_override(window=win, screen=win.screen, object=ob, active_object=ob):
        return bpy.ops.object.discrete_elastica_bind(modifier=md.name)


def max_gap(ticks):
    return max((b - a for a, b in zip(ticks, ticks[1:])), default=0.0)


def gaps_report(ticks):
    gaps = sorted(((b - a, a - ticks[0]) for a, b in zip(ticks, ticks[1:])), reverse=True)[:4]
    return ", ".join("%.2f s at +%.2f s" % g for g in gaps)


def tick():
    now = time.perf_counter()
    try:
        s = state["step"]
        if s == "start":
            ob, md, empty = build()
            check(len(ob.data.vertices) >= 300000, "mesh too small: %d" % len(ob.data.vertices))
            state.update(ob=ob.name)
            t0 = time.perf_counter()
            res = press_bind(ob, md)
            state["log"].append("Bind returned after %.3f s: %s" % (time.perf_counter() - t0,
                                                                   res))
            check(res == {"FINISHED"}, "bind operator: %s" % res)
            check(time.perf_counter() - t0 < 1.0, "Bind blocked (%.2f s): not a job"
                  % (time.perf_counter() - t0))
            state.update(step="first", t=now, ticks=[])
            return 0.05
        ob = bpy.data.objects[state["ob"]]
        md = ob.modifiers[0]
        if s == "first":
            # The operator's return costs what any operator on this mesh costs (its undo step,
            # the depsgraph update): reported, the measure starts after it.
            state["log"].append("first timer tick %.2f s after Bind returned (undo step and "
                                "depsgraph update of the 360k-vertex mesh follow it; not split further)" % (now - state["t"]))
            state.update(step="running", t=now, ticks=[now])
            return 0.05
        if s == "running":
            state["ticks"].append(now)
            if now - state["t"] > 1.5:
                bpy.context.view_layer.update()
                check(not md.is_bound, "bound already: the job cannot be cancelled here")
                check("Binding" in md.error_message, "panel says %r" % md.error_message)
                win = bpy.context.window_manager.windows[0]
                with bpy.context.temp_override(window=win, screen=win.screen):
                    bpy.ops.screen.screenshot(filepath=SHOT)
                press_escape()
                state.update(step="cancelling", t=now)
            return 0.05
        if s == "cancelling":
            state["ticks"].append(now)
            bpy.context.view_layer.update()
            if "cancelled" in md.error_message:
                state["log"].append("cancelled %.2f s after Esc; longest timer gaps while "
                                    "binding: %s" % (now - state["t"], gaps_report(state["ticks"])))
                check(not md.is_bound, "bound after cancel")
                check(re.match(r"Bind cancelled \(in its (topology|operators|ordering|"
                               r"factorization|basis) stage\)", md.error_message),
                      "the message does not name the stage: %r" % md.error_message)
                check(now - state["t"] < 5.0, "cancel took %.1f s" % (now - state["t"]))
                check(max_gap(state["ticks"]) < 1.0,
                      "the window stopped for %.2f s during the bind" % max_gap(state["ticks"]))
                check(os.path.exists(SHOT), "no screenshot of the progress")
                res = press_bind(ob, md)
                check(res == {"FINISHED"}, "bind again: %s" % res)
                state.update(step="binding", t=now, ticks=[now])
            elif now - state["t"] > 60.0:
                raise TestFailure("Esc did not cancel the bind (panel: %r)" % md.error_message)
            return 0.05
        if s == "binding":
            state["ticks"].append(now)
            bpy.context.view_layer.update()
            if md.is_bound:
                bpy.data.objects["Driver"].location = (1.0, 0.0, 0.3)
                got = evaluated_coords(ob)
                check(md.error_message == "", "after the job: %r" % md.error_message)
                rest = coords(ob.data)
                handle = rest[:, 0] > 0.95
                check(np.abs(got[handle, 2] - (rest[handle, 2] + 0.3)).max() < 1e-4,
                      "the handle does not follow its object after a job bind")
                state["log"].append("bound by the job in %.1f s; longest timer gap %.3f s"
                                    % (now - state["t"], max_gap(state["ticks"])))
                state["step"] = "done"
            elif now - state["t"] > 120.0:
                raise TestFailure("the bind job did not finish (%r)" % md.error_message)
            else:
                return 0.05
        for line in state["log"]:
            print("bind job: %s" % line, flush=True)
        print("PASS test_bind_job", flush=True)
    except Exception as e:  # noqa: BLE001
        state["failed"] = e
        import traceback
        traceback.print_exc()
        print("FAIL test_bind_job: %s" % e, flush=True)
        for line in state["log"]:
            print("bind job: %s" % line, flush=True)
        os._exit(1)
    bpy.ops.wm.quit_blender()
    return None


bpy.app.timers.register(tick, first_interval=1.0)
