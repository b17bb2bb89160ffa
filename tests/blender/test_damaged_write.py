"""Step 1 of the damaged-file test (issue 9): a bound bar, posed so that the modifier deforms
it, written with Blender's own writer (bpy.data.libraries.write, uncompressed), then copies
damaged in known ways with tests/blender/blendfile.py. test_damaged_read.py loads each copy
in a second Blender process (tests/blender/run.sh runs one per case, listed in cases.txt)."""
import os
import struct
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from elastica_testlib import *  # noqa: E402,F401,F403
import blendfile  # noqa: E402

OUT = os.path.join(ARTIFACTS, "damaged")
S = "DiscreteElasticaModifierData"


def write_intact():
    ob, empty, fixed, handle = bar_with_driver(nx=3, ny=3, nz=12, size=(1.0, 1.0, 4.0))
    md = add_elastica(ob, handle_object=empty)
    check(bind(ob, md) == {"FINISHED"} and md.is_bound, "bind failed: %r" % md.error_message)
    empty.rotation_euler = (0.4, 0.0, 0.0)
    empty.location = (0.0, 0.3, 2.0)
    bpy.context.view_layer.update()
    expected = evaluated_coords(ob)
    rest = coords(ob.data)
    check(md.error_message == "" and np.abs(expected - rest).max() > 0.1, "no deformation")
    os.makedirs(OUT, exist_ok=True)
    np.save(os.path.join(OUT, "expected.npy"), expected)
    np.save(os.path.join(OUT, "rest.npy"), rest)
    path = os.path.join(OUT, "intact.blend")
    bpy.data.libraries.write(path, {ob, empty}, compress=False)
    return path, len(rest)


def test_write_damaged_copies():
    path, n = write_intact()
    cases = [("intact", "intact")]

    def load():
        f = blendfile.BlendFile(path)
        blocks = f.struct_blocks(S)
        check(len(blocks) == 1, "expected one Discrete Elastica modifier, found %d" % len(blocks))
        mb = blocks[0]
        (ptr,) = f.get(mb, S, "bind_coords", "Q")
        cb = f.block_at(ptr)
        check(f.get(mb, S, "bind_verts_num", "i")[0] == n and len(cb.data) == 12 * n,
              "the written bind data does not hold %d vertices" % n)
        (ptr,) = f.get(mb, S, "bind_basis", "Q")
        bb = f.block_at(ptr)
        (basis_num,) = f.get(mb, S, "bind_basis_num", "i")
        check(basis_num == 8 + 4 * n and len(bb.data) == 4 * basis_num,
              "the written basis does not hold %d vertices and one handle" % n)
        (ptr,) = f.get(mb, S, "handles", "Q")
        hb = f.block_at(ptr)
        check(f.get(mb, S, "handles_num", "i")[0] == 1 and hb.nr == 1, "expected one handle")
        return f, mb, cb, bb, hb

    def save(f, name, expect, big_endian=False):
        f.write(os.path.join(OUT, name + ".blend"), big_endian=big_endian)
        cases.append((name, expect))

    # A rest-coordinate block one vertex short of its count (the count still equals the
    # mesh's vertex count: an unchecked reader reads and byte-swaps past the block).
    f, mb, cb, bb, hb = load()
    del cb.data[-12:]
    save(f, "short_block", "damaged")
    # Counts that disagree: a vertex count above the block's, a triangle count of zero.
    f, mb, cb, bb, hb = load()
    f.set(mb, S, "bind_verts_num", "i", n + 1000)
    save(f, "count_above_block", "damaged")
    f, mb, cb, bb, hb = load()
    f.set(mb, S, "bind_tris_num", "i", 0)
    save(f, "counts_disagree", "damaged")
    # NaN in the stored handle matrix.
    # (the single-handle matrix of files from before the handle list, still read)
    f, mb, cb, bb, hb = load()
    m = f.sdna.member(S, "bind_handle_mat")
    struct.pack_into("<f", mb.data, m.offset + 4 * 5, float("nan"))
    save(f, "nan_matrix", "damaged")
    # Settings outside their RNA ranges: an iteration cap far above the limit with a
    # tolerance below it, and an energy that does not exist.
    f, mb, cb, bb, hb = load()
    f.set(mb, S, "max_iterations", "i", 1000000000)
    f.set(mb, S, "tolerance", "f", 1e-30)
    f.set(mb, S, "energy", "b", 17)
    save(f, "settings", "settings")
    # The saved basis (issue 8): a block one float short, a count the block does not hold, a
    # NaN in its values; a header word of another mesh is not damage the reader can see: the
    # engine refuses that basis and the modifier binds again ("rebind": same positions).
    f, mb, cb, bb, hb = load()
    del bb.data[-4:]
    save(f, "short_basis", "damaged")
    f, mb, cb, bb, hb = load()
    f.set(mb, S, "bind_basis_num", "i", 8 + 4 * n + 4)
    save(f, "basis_count", "damaged")
    f, mb, cb, bb, hb = load()
    struct.pack_into("<f", bb.data, 4 * (8 + 5), float("nan"))
    save(f, "nan_basis", "damaged")
    f, mb, cb, bb, hb = load()
    struct.pack_into("<I", bb.data, 4 * 2, n + 1)
    save(f, "basis_of_other_mesh", "rebind")
    # The handle list: a count above its block, a NaN in a handle's bind matrix, a vertex
    # group name without its terminating NUL.
    f, mb, cb, bb, hb = load()
    f.set(mb, S, "handles_num", "i", 3)
    save(f, "handle_count", "damaged")
    H = "DiscreteElasticaHandle"
    f, mb, cb, bb, hb = load()
    m = f.sdna.member(H, "bind_mat")
    struct.pack_into("<f", hb.data, m.offset + 4 * 5, float("nan"))
    save(f, "handle_nan_matrix", "damaged")
    f, mb, cb, bb, hb = load()
    m = f.sdna.member(H, "vgroup_name")
    hb.data[m.offset:m.offset + m.size] = b"H" * m.size
    save(f, "handle_name_unterminated", "damaged")
    # The same bind written as a big-endian machine writes it: intact, and with the short
    # blocks (the byte swap on load must not run past them).
    f, mb, cb, bb, hb = load()
    others = [b for b in f.blocks if b.code == b"DATA" and b.sdna == 0 and b not in (cb, bb)]
    check(not others, "raw blocks of unknown type in the file: %d" % len(others))
    f.to_big_endian({cb.old: 4, bb.old: 4})
    save(f, "big_endian", "intact", big_endian=True)
    f, mb, cb, bb, hb = load()
    del cb.data[-12:]
    f.to_big_endian({cb.old: 4, bb.old: 4})
    save(f, "big_endian_short_block", "damaged", big_endian=True)
    f, mb, cb, bb, hb = load()
    del bb.data[-4:]
    f.to_big_endian({cb.old: 4, bb.old: 4})
    save(f, "big_endian_short_basis", "damaged", big_endian=True)

    with open(os.path.join(OUT, "cases.txt"), "w") as out:
        for name, expect in cases:
            out.write("%s %s\n" % (name, expect))
    print("wrote %d cases to %s" % (len(cases), OUT))


run([test_write_damaged_copies])
