"""A 1M-vertex bind as a job in a real Blender window under Xvfb (issue 8): bind time, how
long the window's event loop stops, whether the progress bar moves, and how long Esc takes
to cancel in each stage of the bind.

Run by bench/blender_bind_ui.sh (a window, not --background; about 4 minutes at 1M):

    blender --factory-startup EMPTY.blend --python bench/blender_bind_ui.py -- \
        [--verts 999192] [--out FILE.md] [--cancels topology,operators,ordering,...]

The mesh is the bar of bench/blender_bench.py (`elastica generate bar --verts N`, fixed
z < 0.15, handle z > 8.65 moved by an empty: the fast path's basis is built too). As in
tests/blender/test_bind_job.py no 3D view draws the mesh (Xvfb's software rasterizer takes
seconds per redraw of 1M vertices, which would measure the rasterizer): the areas become
text editors, the status bar stays.

- A 50 ms timer records when it runs. The longest gap between two of its runs while the job
  binds is how long the window's main loop stopped (redraws happen in the same loop: the
  job's own timer asks for a status-bar redraw every 0.1 s).
- bench/statusbar_progress.py, a separate process, reads the progress bar's fill from the X
  server every 0.1 s: the fractions seen (the bar moves), the longest time the drawn bar did
  not change, and, at each Esc, the stage the bar was in (the engine's fixed shares,
  source/elastica/src/progress.c: topology < 3 %, operators < 13 %, ordering < 55 %,
  factorization < 95 %, basis).
- The bind is run once to the end, then again for each cancel case: Esc (a real key press,
  XTest) once the bar is inside the stage named, and the time until the modifier says the
  bind was cancelled (the job's end runs on the main thread's next job timer, <= 0.1 s);
  its message names the stage the bind stopped in (the one whose progress call saw the
  cancel).
"""
import os
import re
import subprocess
import sys
import time

import bpy
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(
    0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "tests", "blender"))
from blender_bar import bar_obj, make_mesh  # noqa: E402
from elastica_testlib import press_escape  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CLI = os.environ.get("ELASTICA_CLI", os.path.join(ROOT, "build", "elastica"))
TICK = 0.05
# Stage shares of the progress fraction (source/elastica/src/progress.c).
STAGES = [("topology", 0.0, 0.03), ("operators", 0.03, 0.13), ("ordering", 0.13, 0.55),
          ("factorization", 0.55, 0.95), ("basis", 0.95, 1.0)]
# When to press Esc for each case: (the bar's fill to wait for, as read from the screen, or
# None; seconds to wait after the Bind or after that fill was first seen). The reading is a
# little below the fraction drawn: 0.54 at the factorization's start (55 %), 0.90 at the end
# of its numeric factorization (91 %, then the condition estimate and a warm-up solve), 0.94
# at the basis's start (95 %); nothing is reported during the numeric factorization.
CANCELS = {"topology": (None, 0.3), "operators": (0.05, 0.0), "ordering-early": (0.15, 0.0),
           "ordering-mid": (0.30, 0.0), "ordering-late": (0.45, 0.0),
           "factorization": (0.53, 2.0), "factorization-end": (0.88, 0.0),
           "basis": (0.93, 0.0)}


def parse_args():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    opts = {"verts": 999192, "out": None, "cancels": list(CANCELS)}
    i = 0
    while i < len(argv):
        if argv[i] == "--verts":
            opts["verts"] = int(argv[i + 1])
        elif argv[i] == "--out":
            opts["out"] = argv[i + 1]
        elif argv[i] == "--cancels":
            opts["cancels"] = [c for c in argv[i + 1].split(",") if c]
            for c in opts["cancels"]:
                if c not in CANCELS:
                    raise SystemExit("blender_bind_ui.py: unknown cancel case %r" % c)
        else:
            raise SystemExit("blender_bind_ui.py: unknown option %r" % argv[i])
        i += 2
    return opts


OPTS = parse_args()
OUT_DIR = os.path.dirname(OPTS["out"]) if OPTS["out"] else os.path.join(ROOT, "out", "bench")
PROGRESS_LOG = os.path.join(OUT_DIR, "blender_bind_ui_progress.txt")


def stage_of(f):
    """The stage of a fill read from the screen (between the factorization's 55 % and the
    basis's 95 % only its end's 91 % is drawn)."""
    if f is None:
        return "topology (no fill drawn)"
    if f > 0.75:
        return "basis" if f >= 0.925 else "factorization (its end)"
    for name, lo, hi in STAGES:
        if f < hi - 0.01:
            return name
    return "factorization"


def build(nverts):
    for area in bpy.context.window_manager.windows[0].screen.areas:
        if area.type == "VIEW_3D":
            area.type = "TEXT_EDITOR"
    for ob in list(bpy.data.objects):
        bpy.data.objects.remove(ob)
    os.makedirs(OUT_DIR, exist_ok=True)
    _, (verts, tris) = bar_obj(CLI, nverts, OUT_DIR)
    me = make_mesh(verts, tris, validate=False)
    ob = bpy.data.objects.new("Bar", me)
    bpy.context.scene.collection.objects.link(ob)
    bpy.context.view_layer.objects.active = ob
    z = verts[:, 2]
    ob.vertex_groups.new(name="Fixed").add(np.nonzero(z < 0.15)[0].tolist(), 1.0, "REPLACE")
    ob.vertex_groups.new(name="Handle").add(np.nonzero(z > 8.65)[0].tolist(), 1.0, "REPLACE")
    empty = bpy.data.objects.new("Driver", None)
    empty.location = (0.0, 0.0, 8.8)
    bpy.context.scene.collection.objects.link(empty)
    md = ob.modifiers.new("Elastica", "DISCRETE_ELASTICA")
    md.fixed_vertex_group = "Fixed"
    h = md.handles.new()
    h.vertex_group = "Handle"
    h.object = empty
    bpy.context.view_layer.update()
    return ob, md


def press_bind(ob, md):
    win = bpy.context.window_manager.windows[0]
    with bpy.context.temp_override(window=win, screen=win.screen, object=ob, active_object=ob):
        return bpy.ops.object.discrete_elastica_bind(modifier=md.name)


def progress_samples(t0=None, t1=None):
    """(t, fraction or None, changed) from the reader's log, within [t0, t1]."""
    out = []
    try:
        with open(PROGRESS_LOG) as f:
            for line in f:
                p = line.split()
                if len(p) != 3:
                    continue
                t = float(p[0])
                if (t0 is None or t >= t0) and (t1 is None or t <= t1):
                    out.append((t, None if p[1] == "-" else float(p[1]), p[2] == "1"))
    except OSError:
        pass
    return out


def last_fraction():
    s = progress_samples()
    return s[-1][1] if s else None


def gaps(ticks):
    return sorted(((b - a, a - ticks[0]) for a, b in zip(ticks, ticks[1:])), reverse=True)


class Run:
    def __init__(self):
        self.state = "start"
        self.t = 0.0
        self.ticks = []
        self.results = {"cancels": []}
        self.cases = list(OPTS["cancels"])
        self.case = None
        self.reader = None
        self.esc_t = None
        self.esc_f = None
        self.reached = None
        self.gap = 0.0


R = Run()


def finish(text):
    print(text, flush=True)
    if OPTS["out"]:
        with open(OPTS["out"], "w") as f:
            f.write(text)


def report():
    r = R.results
    lines = ["Blender %s, a window under Xvfb; the bar of %d vertices, bind as a job; %s; "
             "load average before / after: %s / %s."
             % (bpy.app.version_string, r["verts"], time.strftime("%Y-%m-%d %H:%M UTC",
                                                                   time.gmtime()),
                r["load0"], open("/proc/loadavg").read().split()[0]), ""]
    g = r["full_gaps"]
    lines.append("- Bind to the end: %.1f s from Bind to bound (the operator returned after "
                 "%.2f s: it collects the input and pushes an undo step; the timer's first run "
                 "came %.2f s after that: the depsgraph update the operator asked for); "
                 "longest gaps between the 50 ms timer's runs after that while the job ran: "
                 "%s; %d timer runs."
                 % (r["full_s"], r["op_s"], r["first_tick"],
                    ", ".join("%.3f s at +%.1f s" % x for x in g[:4]), r["full_ticks"]))
    lines.append("- Progress bar (read from the screen every 0.1 s): %d samples, %d distinct "
                 "fill fractions, from %s to %s, non-decreasing: %s; the drawn strip changed "
                 "%d times, longest time without a change %.2f s (at %s)."
                 % (r["samples"], r["distinct"], r["fmin"], r["fmax"], r["monotone"],
                    r["changes"], r["still_s"], r["still_at"]))
    lines.append("")
    lines.append("| case | bar at Esc (read) | stage at Esc (from the bar) | stopped in (message) "
                 "| Esc after Bind (s) | cancelled after Esc (s) | longest timer gap before Esc (s) |")
    lines.append("|---|---:|---|---|---:|---:|---:|")
    for c in r["cancels"]:
        lines.append("| %s | %s | %s | %s | %.2f | %.2f | %.3f |"
                     % (c["case"], "-" if c["f"] is None else "%.0f %%" % (100 * c["f"]),
                        c["stage"], c["stopped"], c["esc_after"], c["latency"], c["gap"]))
    return "\n".join(lines) + "\n"


def tick():
    now = time.perf_counter()
    try:
        s = R.state
        if s == "start":
            R.results["load0"] = open("/proc/loadavg").read().split()[0]
            ob, md = build(OPTS["verts"])
            R.results["verts"] = len(ob.data.vertices)
            R.ob = ob.name
            R.reader = subprocess.Popen(["/usr/bin/python3",
                                         os.path.join(ROOT, "bench", "statusbar_progress.py"),
                                         PROGRESS_LOG, "0.1"])
            time.sleep(0.5)
            R.state = "bind"
            return TICK
        ob = bpy.data.objects[R.ob]
        md = ob.modifiers[0]
        if s == "bind":
            t0 = time.perf_counter()
            res = press_bind(ob, md)
            if res != {"FINISHED"}:
                raise RuntimeError("bind operator: %s" % res)
            R.results["op_s"] = time.perf_counter() - t0
            R.t = t0
            R.ticks = [time.perf_counter()]
            R.state = "full"
            return TICK
        if s == "full":
            R.ticks.append(now)
            bpy.context.view_layer.update()
            if md.is_bound:
                r = R.results
                r["full_s"] = now - R.t
                r["first_tick"] = R.ticks[1] - R.ticks[0] if len(R.ticks) > 1 else 0.0
                r["full_gaps"] = gaps(R.ticks[1:])
                r["full_ticks"] = len(R.ticks)
                smp = progress_samples(R.t, now)
                fr = [f for _, f, _ in smp if f is not None]
                r["samples"] = len(smp)
                r["distinct"] = len(set(round(f, 3) for f in fr))
                r["fmin"] = "%.0f %%" % (100 * min(fr)) if fr else "-"
                r["fmax"] = "%.0f %%" % (100 * max(fr)) if fr else "-"
                r["monotone"] = "yes" if all(b >= a - 0.02 for a, b in zip(fr, fr[1:])) else "no"
                ch = [t for t, _, c in smp if c]
                r["changes"] = len(ch)
                still = sorted(((b - a, a - R.t) for a, b in zip([R.t] + ch, ch + [now])),
                               reverse=True)
                r["still_s"], r["still_at"] = (still[0][0], "+%.1f s" % still[0][1]) if still \
                    else (0.0, "-")
                print("blender_bind_ui: bound in %.1f s, longest gap %.3f s"
                      % (r["full_s"], r["full_gaps"][0][0] if r["full_gaps"] else 0.0),
                      flush=True)
                R.state = "next_case"
            elif now - R.t > 600.0:
                raise RuntimeError("the bind did not finish in 600 s (%r)" % md.error_message)
            return TICK
        if s == "next_case":
            if md.is_bound:
                press_bind(ob, md)  # unbind
                bpy.context.view_layer.update()
            if not R.cases:
                R.state = "done"
                return TICK
            R.case = R.cases.pop(0)
            R.state = "bind_case"
            return 0.5
        if s == "bind_case":
            res = press_bind(ob, md)
            if res != {"FINISHED"}:
                raise RuntimeError("bind operator: %s" % res)
            R.t = time.perf_counter()
            R.ticks = [R.t]
            R.reached = None
            R.state = "wait_stage"
            return TICK
        if s == "wait_stage":
            R.ticks.append(now)
            want, extra = CANCELS[R.case]
            f = last_fraction() if progress_samples(R.t) else None
            if want is not None and f is not None and f >= want and R.reached is None:
                R.reached = now
            since = now - (R.t if want is None else (R.reached or now))
            if md.is_bound:  # the stage came and went between two samples
                R.results["cancels"].append({"case": R.case, "stage": "bound before Esc",
                                             "f": None, "stopped": "-", "esc_after": now - R.t,
                                             "latency": float("nan"),
                                             "gap": gaps(R.ticks[1:])[0][0]})
                R.state = "next_case"
                return TICK
            if (want is None or R.reached is not None) and since >= extra:
                R.esc_f = f
                R.esc_t = time.perf_counter()
                # The window's gaps while the job ran, before Esc (after it, this timer's own
                # view_layer.update() evaluates the unbound 1M mesh once the job has ended).
                R.gap = gaps(R.ticks[1:])[0][0] if len(R.ticks) > 2 else 0.0
                press_escape()
                R.state = "cancelling"
            elif now - R.t > 600.0:
                raise RuntimeError("%s: the bar never reached %s" % (R.case, want))
            return TICK
        if s == "cancelling":
            R.ticks.append(now)
            bpy.context.view_layer.update()
            if "cancelled" in md.error_message:
                m = re.search(r"in its (\w+) stage", md.error_message)
                c = {"case": R.case, "stage": stage_of(R.esc_f), "f": R.esc_f,
                     "stopped": m.group(1) if m else "?",
                     "esc_after": R.esc_t - R.t, "latency": now - R.esc_t, "gap": R.gap}
                R.results["cancels"].append(c)
                print("blender_bind_ui: %r" % c, flush=True)
                R.state = "next_case"
            elif md.is_bound:
                c = {"case": R.case, "stage": stage_of(R.esc_f) + ", bound anyway", "f": R.esc_f,
                     "stopped": "-",
                     "esc_after": R.esc_t - R.t, "latency": float("nan"), "gap": R.gap}
                R.results["cancels"].append(c)
                R.state = "next_case"
            elif now - R.esc_t > 120.0:
                raise RuntimeError("%s: Esc did not cancel (%r)" % (R.case, md.error_message))
            return TICK
        if s == "done":
            R.reader.kill()
            R.reader.wait()
            finish(report())
            bpy.ops.wm.quit_blender()
            return None
    except Exception:  # noqa: BLE001
        import traceback
        traceback.print_exc()
        if R.reader:
            R.reader.kill()
        os._exit(1)
    return TICK


bpy.app.timers.register(tick, first_interval=1.0)
