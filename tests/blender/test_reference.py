"""A bound bar driven by a keyframed empty equals the engine's own result (CLI), frame by
frame; the file is saved for test_reload.py, which re-evaluates it in a second process."""
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from elastica_testlib import *  # noqa: E402,F401,F403

FRAMES = [1, 8, 16, 24]
BLEND = os.path.join(ARTIFACTS, "reference.blend")


def build_scene(**props):
    ob, empty, fixed, handle = bar_with_driver(nx=10, ny=10, nz=89, size=(1.0, 1.0, 8.9),
                                               slab=0.05)
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 1, 24
    md = add_elastica(ob, handle_object=empty, **props)
    check(bind(ob, md) == {"FINISHED"}, "bind operator did not finish")
    check(md.is_bound, "modifier not bound after Bind")
    check(md.error_message == "", "unexpected error after bind: %r" % md.error_message)
    bind_world = empty.matrix_world.copy()
    # Keyframes: rotate 90 degrees about X (a bend) and lift a little.
    empty.keyframe_insert("rotation_euler", frame=1)
    empty.keyframe_insert("location", frame=1)
    empty.rotation_euler = (math.radians(90.0), 0.0, 0.0)
    empty.location = (0.0, -1.5, 3.5)
    empty.keyframe_insert("rotation_euler", frame=24)
    empty.keyframe_insert("location", frame=24)
    return ob, md, empty, fixed, handle, bind_world


def handle_matrix(ob, empty, bind_world):
    inv = ob.matrix_world.inverted()
    return (inv @ empty.matrix_world) @ (inv @ bind_world).inverted()


def test_keyframed_empty_matches_engine():
    ob, md, empty, fixed, handle, bind_world = build_scene()
    rest = coords(ob.data)
    results = {}
    for f in FRAMES:
        bpy.context.scene.frame_set(f)
        got = evaluated_coords(ob)
        check(md.error_message == "", "frame %d: error %r" % (f, md.error_message))
        ref = cli_deform(ob, fixed, handle, handle_matrix(ob, empty, bind_world))
        err = rel_err(got, ref)
        print("frame %d: max relative difference to the CLI %.3g" % (f, err))
        check(err < 1e-5, "frame %d: modifier differs from the engine by %.3g (relative)" % (f, err))
        # Hard constraints: fixed vertices keep their input exactly.
        check(np.array_equal(got[fixed], rest[fixed]), "frame %d: fixed vertices moved" % f)
        results[f] = got
    # The deformation really animates: the last frame moves the free vertices.
    moved = np.abs(results[FRAMES[-1]] - rest).max()
    check(moved > 0.5, "the bar barely moved (%.3g)" % moved)
    check(np.abs(results[1] - rest).max() < 1e-5, "frame 1 (rest) should reproduce the rest shape")
    np.save(os.path.join(ARTIFACTS, "reference_frames.npy"),
            np.stack([results[f] for f in FRAMES]))
    bpy.ops.wm.save_as_mainfile(filepath=BLEND)
    check(os.path.exists(BLEND), "file not saved")


def test_other_settings_match_engine():
    for props, extra in (
        (dict(energy_type="TOTAL_CURVATURE"), ["--energy", "total-curvature"]),
        (dict(energy_type="MEMBRANE", laplacian_type="MEAN_VALUE"),
         ["--energy", "membrane", "--laplacian", "mean-value"]),
        # Nonlinear modes, iterated to a tight tolerance: the modifier may start from
        # another point (warm start) than the CLI, the fixed point is the same.
        (dict(detail_type="DEND", detail_tolerance=1e-9, detail_iterations=300),
         ["--detail", "dend", "--detail-tolerance", "1e-9", "--detail-iterations", "300"]),
        # (ARAP's quasi-Newton iteration takes 327 solves to this tolerance here.)
        (dict(detail_type="ARAP", detail_tolerance=1e-9, detail_iterations=1000),
         ["--detail", "arap", "--detail-tolerance", "1e-9", "--detail-iterations", "1000"]),
    ):
        ob, md, empty, fixed, handle, bind_world = build_scene(**props)
        bpy.context.scene.frame_set(16)
        got = evaluated_coords(ob)
        check(md.error_message == "", "%s: error %r" % (props, md.error_message))
        ref = cli_deform(ob, fixed, handle, handle_matrix(ob, empty, bind_world), extra)
        err = disp_err(got, ref, coords(ob.data))
        print("%s: max difference to the CLI %.3g of the displacement" % (props, err))
        check(err < 1e-5, "%s: modifier differs from the engine by %.3g" % (props, err))


def test_soft_constraints_match_engine_and_differ_from_hard():
    """Soft constraints at a strength other than the default: the modifier equals the CLI's
    soft result to 1e-5 of the displacement, and differs from the hard result by far more
    (so the test tells soft from hard, and a strength that is not passed on)."""
    strength = 0.2
    ob, md, empty, fixed, handle, bind_world = build_scene(
        constraint_type="SOFT", soft_strength=strength)
    bpy.context.scene.frame_set(16)
    got = evaluated_coords(ob)
    check(md.error_message == "", "soft: error %r" % md.error_message)
    rest = coords(ob.data)
    T = handle_matrix(ob, empty, bind_world)
    soft = cli_deform(ob, fixed, handle, T, ["--constraint", "soft", "--soft-strength",
                                             "%g" % strength])
    hard = cli_deform(ob, fixed, handle, T)
    default = cli_deform(ob, fixed, handle, T, ["--constraint", "soft"])
    err = disp_err(got, soft, rest)
    to_hard = disp_err(got, hard, rest)
    to_default = disp_err(got, default, rest)
    print("soft %g: %.3g to the CLI's soft result, %.3g to hard, %.3g to the default strength"
          " (of the displacement)" % (strength, err, to_hard, to_default))
    check(err < 1e-5, "soft: modifier differs from the engine by %.3g" % err)
    check(to_hard > 1e-3, "soft result indistinguishable from hard (%.3g)" % to_hard)
    check(to_default > 1e-3, "soft strength not passed on (%.3g)" % to_default)


def test_warm_start_resets_when_the_bind_changes():
    """ARAP at 2 iterations per evaluation depends on where it starts: after a pose P1, the
    pose P2 gives another result than P2 right after binding. Binding again (Unbind, Bind)
    must start afresh: P2 then gives exactly the just-bound result."""
    def pose(empty, degrees):
        empty.rotation_euler = (math.radians(degrees), 0.0, 0.0)
        bpy.context.view_layer.update()

    ob, empty, fixed, handle = bar_with_driver(nx=3, ny=3, nz=24, size=(1.0, 1.0, 6.0))
    md = add_elastica(ob, handle_object=empty, detail_type="ARAP", detail_iterations=2)
    check(bind(ob, md) == {"FINISHED"} and md.is_bound, "bind failed: %r" % md.error_message)
    pose(empty, 90.0)
    cold = evaluated_coords(ob)
    pose(empty, 0.0)
    pose(empty, 45.0)
    evaluated_coords(ob)
    pose(empty, 90.0)
    warm = evaluated_coords(ob)
    diff = float(np.abs(warm - cold).max())
    print("ARAP, 2 iterations: warm-started result differs from the cold one by %.3g" % diff)
    check(diff > 1e-4, "the warm start has no effect here (%.3g): the test cannot tell" % diff)
    pose(empty, 0.0)
    check(bind(ob, md) == {"FINISHED"} and not md.is_bound, "unbind failed")
    check(bind(ob, md) == {"FINISHED"} and md.is_bound, "bind again failed")
    pose(empty, 90.0)
    again = evaluated_coords(ob)
    check(md.error_message == "", md.error_message)
    check(np.array_equal(again, cold),
          "after binding again the warm start was kept (%.3g)" % np.abs(again - cold).max())


def test_sr_arap_rotation_smoothing_matches_cli():
    """Smoothed Rotations at a rotation smoothing other than the default, in the first
    evaluation after binding (cold start, the default 10 iterations, as the CLI runs): the
    modifier equals the CLI's `--detail sr-arap --rotation-smoothing` to 5e-8 of the
    bounding-box diagonal, and differs from the default smoothing by far more (so the setting
    is passed on)."""
    smoothing = 0.25
    ob, md, empty, fixed, handle, bind_world = build_scene(detail_type="SR_ARAP",
                                                           rotation_smoothing=smoothing)
    check(md.rotation_smoothing == smoothing, "rotation smoothing %g" % md.rotation_smoothing)
    bpy.context.scene.frame_set(16)
    got = evaluated_coords(ob)
    check(md.error_message == "", "SR-ARAP: error %r" % md.error_message)
    rest = coords(ob.data)
    diag = float(np.linalg.norm(rest.max(axis=0) - rest.min(axis=0)))
    T = handle_matrix(ob, empty, bind_world)
    ref = cli_deform(ob, fixed, handle, T, ["--detail", "sr-arap", "--rotation-smoothing",
                                            "%.9g" % smoothing])
    default = cli_deform(ob, fixed, handle, T, ["--detail", "sr-arap"])
    err = float(np.abs(got - ref).max()) / diag
    to_default = float(np.abs(got - default).max()) / diag
    print("SR-ARAP, rotation smoothing %g: %.3g of the bbox diagonal to the CLI, %.3g to the "
          "default smoothing" % (smoothing, err, to_default))
    check(err < 5e-8, "SR-ARAP: modifier differs from the CLI by %.3g of the diagonal" % err)
    check(to_default > 1e-4, "rotation smoothing not passed on (%.3g)" % to_default)


def enclosed_volume(ob, co):
    """The volume the triangulated mesh with positions `co` encloses (about its mean)."""
    me = ob.data
    me.calc_loop_triangles()
    tri = np.empty(len(me.loop_triangles) * 3, dtype=np.int32)
    me.loop_triangles.foreach_get("vertices", tri)
    p = co[tri.reshape(-1, 3)] - co.mean(axis=0)
    return float(np.einsum("ij,ij->i", p[:, 0], np.cross(p[:, 1], p[:, 2])).sum() / 6.0)


def test_preserve_volume_matches_cli():
    """Preserve Volume in As Rigid As Possible, in the first evaluation after binding (cold
    start, the default 10 iterations, as the CLI runs): the modifier equals the CLI's `--detail
    arap --preserve-volume` to 5e-8 of the bounding-box diagonal, encloses the rest volume to
    the float positions' rounding (1e-6), and differs from the result without it by far more
    (so the setting is passed on)."""
    ob, md, empty, fixed, handle, bind_world = build_scene(detail_type="ARAP",
                                                           use_preserve_volume=True)
    check(md.use_preserve_volume, "preserve volume is off")
    bpy.context.scene.frame_set(16)
    got = evaluated_coords(ob)
    check(md.error_message == "", "preserve volume: error %r" % md.error_message)
    rest = coords(ob.data)
    diag = float(np.linalg.norm(rest.max(axis=0) - rest.min(axis=0)))
    T = handle_matrix(ob, empty, bind_world)
    ref = cli_deform(ob, fixed, handle, T, ["--detail", "arap", "--preserve-volume"])
    off = cli_deform(ob, fixed, handle, T, ["--detail", "arap"])
    err = float(np.abs(got - ref).max()) / diag
    to_off = float(np.abs(got - off).max()) / diag
    v0 = enclosed_volume(ob, rest)
    ratio, ratio_off = enclosed_volume(ob, got) / v0, enclosed_volume(ob, off) / v0
    print("preserve volume: %.3g of the bbox diagonal to the CLI, %.3g to the result without; "
          "volume ratio %.8f (without: %.6f)" % (err, to_off, ratio, ratio_off))
    check(err < 5e-8, "preserve volume: modifier differs from the CLI by %.3g of the diagonal"
          % err)
    check(abs(ratio - 1.0) < 1e-6, "preserve volume: volume ratio %.8f" % ratio)
    check(abs(ratio_off - 1.0) > 1e-3, "the volume changed too little to test (%.6f)" % ratio_off)
    check(to_off > 1e-4, "preserve volume not passed on (%.3g)" % to_off)


run([test_keyframed_empty_matches_engine, test_other_settings_match_engine,
     test_sr_arap_rotation_smoothing_matches_cli, test_preserve_volume_matches_cli,
     test_soft_constraints_match_engine_and_differ_from_hard,
     test_warm_start_resets_when_the_bind_changes])
