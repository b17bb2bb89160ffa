"""Checks the per-frame logs of the farm test (plain python3, no Blender):

    check_logs.py --frames A-B --ref DIR [--run DIR THREADS TASKS]... [--measure DIR]

- every frame A..B is logged exactly once in every folder (DIR/logs/frames_*.jsonl), without
  error, by a bound modifier;
- a farm run was split over TASKS Slurm array tasks, each with THREADS threads (Blender's
  render threads and OpenMP) and one OpenBLAS thread;
- the evaluated positions' SHA-256 of every frame is the same in every folder (the reference
  process and every farm run, whatever their thread counts), and the animation moves (the
  first and last frames differ);
- every evaluation reports its path (last_evaluation_path) and whether the modifier has
  factorized (is_factorized); the farm runs evaluate on the fast path from the basis saved in
  the file, and no evaluation on the fast path factorized.
With --measure, also reports (without asserting) how many frames of a run with OpenBLAS's
default thread count have other positions than the reference.
"""
import argparse
import glob
import json
import os
import sys

failures = []


def fail(msg):
    failures.append(msg)
    print("check_logs: FAIL: %s" % msg)


def read(folder, first, last):
    recs = {}
    for path in sorted(glob.glob(os.path.join(folder, "logs", "frames_*.jsonl"))):
        with open(path) as f:
            for line in f:
                r = json.loads(line)
                if r["frame"] in recs:
                    fail("%s: frame %d logged twice" % (folder, r["frame"]))
                recs[r["frame"]] = r
    for fr in range(first, last + 1):
        if fr not in recs:
            fail("%s: frame %d not logged" % (folder, fr))
            continue
        for m in recs[fr]["modifiers"]:
            if m["error"] or not m["is_bound"]:
                fail("%s: frame %d: %s bound=%s error=%r"
                     % (folder, fr, m["object"], m["is_bound"], m["error"]))
    return recs


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--frames", required=True)
    p.add_argument("--ref", required=True)
    p.add_argument("--run", nargs=3, action="append", default=[],
                   metavar=("DIR", "THREADS", "TASKS"))
    p.add_argument("--measure", default=None, metavar="DIR",
                   help="a run with OpenBLAS's default thread count: count the frames whose "
                        "positions differ from the reference (reported, not asserted)")
    a = p.parse_args()
    first, last = (int(x) for x in a.frames.split("-"))
    runs = [(a.ref, None, None)] + [(d, int(t), int(n)) for d, t, n in a.run]
    logs = {}
    for folder, threads, tasks in runs:
        recs = logs[folder] = read(folder, first, last)
        if tasks is None:
            continue
        seen = {r["slurm_task"] for r in recs.values()}
        if len(seen) != tasks or None in seen:
            fail("%s: frames came from Slurm array tasks %s, expected %d tasks"
                 % (folder, sorted(map(str, seen)), tasks))
        for r in recs.values():
            if (r["threads"], r["omp_threads"], r["blas_threads"]) != (threads, str(threads),
                                                                        "1"):
                fail("%s: frame %d ran with threads %s/OMP %s/BLAS %s, expected %d/%d/1"
                     % (folder, r["frame"], r["threads"], r["omp_threads"], r["blas_threads"],
                        threads, threads))
                break
        print("check_logs: %s: %d frames from %d tasks (%s), %d thread(s) each"
              % (folder, len(recs), len(seen), ", ".join(
                  "%s: %s" % (t, ",".join(str(r["frame"]) for r in recs.values()
                                         if r["slurm_task"] == t)) for t in sorted(seen)),
                 threads))

    def key(r):
        return [(m["object"], m["modifier"], m["positions_sha256"]) for m in r["modifiers"]]

    ref = logs[a.ref]
    same = 0
    for fr in range(first, last + 1):
        if fr not in ref:
            continue
        for folder, _, _ in runs[1:]:
            r = logs[folder].get(fr)
            if r is not None and key(r) != key(ref[fr]):
                fail("frame %d: evaluated positions differ: %s %s vs %s %s"
                     % (fr, a.ref, key(ref[fr]), folder, key(r)))
            elif r is not None:
                same += 1
    print("check_logs: evaluated positions bitwise equal to the reference process in %d "
          "(frame, run) pairs" % same)
    if first in ref and last in ref and key(ref[first]) == key(ref[last]):
        fail("frames %d and %d have the same positions: the animation does not move"
             % (first, last))

    if a.measure:
        other = read(a.measure, first, last)
        differ = [fr for fr in range(first, last + 1)
                  if fr in other and fr in ref and key(other[fr]) != key(ref[fr])]
        blas = sorted({r["blas_threads"] or "default" for r in other.values()})
        print("check_logs: measured: with OpenBLAS threads %s instead of 1, %d of %d frames "
              "have other positions (%s)%s" % (
                  ",".join(blas), len(differ), last - first + 1,
                  ",".join(map(str, differ)) or "none",
                  ": the engine's result depends on OpenBLAS's thread count" if differ else
                  ": the engine's result does not depend on it"))

    evaluations = [(folder, r, m) for folder, recs in logs.items() for r in recs.values()
                   for m in r["modifiers"]]
    unreported = [1 for _, _, m in evaluations
                  if not m["path_reported"] or m["factorized"] is None]
    if unreported:
        fail("%d of %d evaluations do not report their path or factorization (task.py's "
             "PATH_PROPERTIES, FACTORIZED_PROPERTIES)" % (len(unreported), len(evaluations)))
    fast = [(f, r, m) for f, r, m in evaluations if m["path"] == "fast"]
    for folder, r, m in fast:
        if m["factorized"]:
            fail("%s: frame %d (task %s): factored although on the fast path"
                 % (folder, r["frame"], r["slurm_task"]))
    for run_folder, _, _ in runs[1:]:
        slow = [r["frame"] for folder, r, m in evaluations
                if folder == run_folder and m["path"] != "fast"]
        if slow:
            fail("%s: frames %s did not take the fast path" % (run_folder, slow))
    print("check_logs: %d of %d evaluations took the fast path; none of them factored unless a "
          "FAIL says so above" % (len(fast), len(evaluations)))
    if failures:
        sys.exit(1)
    print("check_logs: all checks passed")


main()
