"""Step 2 of the damaged-file test (issue 9), in a new Blender process per case:
`blender --background damaged/CASE.blend --python test_damaged_read.py -- CASE EXPECT` loads
the file (written by bpy.data.libraries.write: the bar, its mesh and its Driver), links the
two objects into the scene and evaluates the bar. EXPECT is
- "intact": the bind is kept and the bar deforms exactly as in the process that wrote it, on
  the fast path from the saved basis, without factorizing;
- "rebind": the same, but the saved basis belongs to another mesh: the engine refuses it and
  the modifier binds again (it factorizes);
- "damaged": the bind is dropped, the panel says "Bind data in this file is damaged: bind
  again" and the mesh passes through unchanged;
- "settings": as "damaged", and every setting is back inside its RNA range.
run.sh fails the case on unfreed memory blocks, and also runs the short-block case under
valgrind (memcheck)."""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from elastica_testlib import *  # noqa: E402,F401,F403

OUT = os.path.join(ARTIFACTS, "damaged")
argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
CASE, EXPECT = argv[0], argv[1]
MESSAGE = "Bind data in this file is damaged: bind again"


def test_load_and_evaluate():
    # run.sh gives the file on the command line: Blender has loaded it before this script.
    check(os.path.basename(bpy.data.filepath) == CASE + ".blend",
          "%s: file not loaded (%r)" % (CASE, bpy.data.filepath))
    scene = bpy.context.scene
    for name in ("Bar", "Driver"):
        check(name in bpy.data.objects, "%s: object %s missing after load" % (CASE, name))
        if name not in scene.objects:
            scene.collection.objects.link(bpy.data.objects[name])
    ob = bpy.data.objects["Bar"]
    md = ob.modifiers[0]
    check(md.type == "DISCRETE_ELASTICA", "modifier missing")
    check(len(md.handles) == 1 and md.handles[0].object == bpy.data.objects["Driver"], "Handle Object not restored")
    got = evaluated_coords(ob)
    inp = coords(ob.data)
    if EXPECT in ("intact", "rebind"):
        check(md.is_bound and md.error_message == "", "%s: %r" % (CASE, md.error_message))
        expected = np.load(os.path.join(OUT, "expected.npy"))
        diff = float(np.abs(got - expected).max())
        mde = ob.evaluated_get(bpy.context.evaluated_depsgraph_get()).modifiers[0]
        print("%s: max difference to the writing process %.3g, path %s, factorized %s"
              % (CASE, diff, mde.last_evaluation_path, mde.is_factorized))
        check(diff == 0.0, "%s: the loaded bind deforms differently (%.3g)" % (CASE, diff))
        check(mde.last_evaluation_path == "FAST", "%s: path %s" % (CASE, mde.last_evaluation_path))
        check(mde.is_factorized == (EXPECT == "rebind"),
              "%s: factorized %s" % (CASE, mde.is_factorized))
        return
    check(not md.is_bound, "%s: damaged bind data kept" % CASE)
    check(not md.has_saved_basis, "%s: damaged basis kept" % CASE)
    check(md.error_message == MESSAGE, "%s: panel says %r" % (CASE, md.error_message))
    check(np.array_equal(got, inp), "%s: the mesh is not passed through" % CASE)
    check(np.array_equal(inp, np.load(os.path.join(OUT, "rest.npy"))), "mesh data changed")
    if EXPECT == "settings":
        rna = md.bl_rna.properties
        check(md.max_iterations == rna["max_iterations"].hard_max,
              "max_iterations %d not clamped" % md.max_iterations)
        check(md.tolerance == np.float32(rna["tolerance"].hard_min),
              "tolerance %g not clamped" % md.tolerance)
        check(md.energy_type == rna["energy_type"].default, "energy %r" % md.energy_type)
    h = md.handles[0]
    if CASE == "handle_name_unterminated":
        # The name is cut inside its field (63 characters and its NUL): the user picks the
        # group again.
        check(len(h.vertex_group) == 63, "%s: name of %d characters" % (CASE, len(h.vertex_group)))
        h.vertex_group = "Handle"
    check(h.vertex_group == "Handle", "%s: handle group %r" % (CASE, h.vertex_group))
    # Binding again repairs it.
    check(bind(ob, md) == {"FINISHED"} and md.is_bound, "%s: bind again failed" % CASE)
    check(md.error_message == "", "%s: after bind again: %r" % (CASE, md.error_message))
    print("%s: %r, mesh passed through, bind again works" % (CASE, MESSAGE))


run([test_load_and_evaluate])
