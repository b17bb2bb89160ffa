"""Writes tests/blender/data/legacy_one_handle.blend: a file in the layout from before the handle
list (one Handle group, Handle Object and bind matrix in the modifier itself). Run it with a
Blender patched from a commit before the handle list (the committed file was written by the
build of commit 7bdab90), never with a newer one:

    blender --background --factory-startup --python tests/blender/make_legacy_file.py

The bar is bound with its Driver moved and turned (so that the bind matrix is not the
identity), its handle group is given inverted (the complement of the handle slab, so that a
lost invert flag moves almost the whole bar) and the detail mode is Smoothed Rotations at the
default rotation smoothing (a setting those files do not have). The object stores what
test_legacy_file.py compares with: the positions this Blender evaluated in the posed frame and
the bind matrix, as custom properties.
"""
import math
import os
import sys

import bpy
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from elastica_testlib import grid_bar  # noqa: E402
OUT = os.path.join(HERE, "data", "legacy_one_handle.blend")

md_props = bpy.types.DiscreteElasticaModifier.bl_rna.properties
if "handles" in md_props or "handle_vertex_group" not in md_props:
    print("make_legacy_file: this Blender already has the handle list; use an older build")
    sys.exit(1)

bpy.ops.wm.read_factory_settings(use_empty=True)
# The bar of 3 x 3 x 12 cells, 1 x 1 x 4 (164 vertices), from the tests' own builder.
ob = grid_bar(name="Bar", nx=3, ny=3, nz=12, size=(1.0, 1.0, 4.0))
me = ob.data
z = [v.co.z for v in me.vertices]
fixed = [i for i, c in enumerate(z) if c < -1.9]
handle = [i for i, c in enumerate(z) if c > 1.9]
ob.vertex_groups.new(name="Fixed").add(fixed, 1.0, "REPLACE")
rest_of_bar = [i for i in range(len(z)) if i not in set(handle)]
ob.vertex_groups.new(name="NotHandle").add(rest_of_bar, 1.0, "REPLACE")

empty = bpy.data.objects.new("Driver", None)
empty.location = (0.2, 0.0, 2.0)
empty.rotation_euler = (0.0, 0.0, math.radians(30.0))
bpy.context.scene.collection.objects.link(empty)
bpy.context.view_layer.update()

bpy.ops.object.modifier_add(type="DISCRETE_ELASTICA")
md = ob.modifiers[-1]
md.fixed_vertex_group = "Fixed"
md.handle_vertex_group = "NotHandle"
md.invert_handle_vertex_group = True
md.handle_object = empty
md.detail_type = "SR_ARAP"
with bpy.context.temp_override(object=ob, active_object=ob):
    bpy.ops.object.discrete_elastica_bind(modifier=md.name)
if not md.is_bound:
    print("make_legacy_file: bind failed: %s" % md.error_message)
    sys.exit(1)
bind_matrix = ob.matrix_world.inverted() @ empty.matrix_world

empty.location = (0.2, 0.8, 1.6)
empty.rotation_euler = (math.radians(50.0), 0.0, math.radians(30.0))
bpy.context.view_layer.update()
dg = bpy.context.evaluated_depsgraph_get()
ob_eval = ob.evaluated_get(dg)
m = ob_eval.to_mesh()
co = np.empty(len(m.vertices) * 3, dtype=np.float32)
m.vertices.foreach_get("co", co)
ob_eval.to_mesh_clear()
rest = np.empty(len(me.vertices) * 3, dtype=np.float32)
me.vertices.foreach_get("co", rest)
if md.error_message or np.abs(co - rest).max() < 0.1:
    print("make_legacy_file: no deformation (%r)" % md.error_message)
    sys.exit(1)
ob["expected_positions"] = [float(x) for x in co]
ob["bind_matrix"] = [bind_matrix[r][c] for r in range(4) for c in range(4)]
os.makedirs(os.path.dirname(OUT), exist_ok=True)
bpy.data.libraries.write(OUT, {ob, empty}, compress=True)
print("make_legacy_file: wrote %s (%d bytes, %d vertices)" % (OUT, os.path.getsize(OUT),
                                                              len(me.vertices)))
