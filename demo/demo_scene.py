"""The demo scene, shared by the demo and the render/UI tests (runs inside Blender).

The thesis's experiment: a bar of 10 x 10 x 89 segments (3762 vertices), the bottom end fixed
(red), the top end the handle (green), driven by a keyframed empty that bends it 90 degrees
and twists it. Discrete Elastica with the default settings (cotangent Laplacian, thin plate
energy, hard constraints, direct solver) is bound at frame 1.
"""
import math

import bmesh
import bpy
from mathutils import Vector

FRAME_END = 48


def _bar_mesh(name, nx=10, ny=10, nz=89, size=(1.0, 1.0, 8.9)):
    bm = bmesh.new()
    bmesh.ops.create_cube(bm, size=1.0)
    bmesh.ops.scale(bm, vec=Vector(size), verts=bm.verts)
    for axis, n, length in ((0, nx, size[0]), (1, ny, size[1]), (2, nz, size[2])):
        for k in range(1, n):
            co = Vector((0.0, 0.0, 0.0))
            co[axis] = -length / 2 + length * k / n
            no = Vector((0.0, 0.0, 0.0))
            no[axis] = 1.0
            geom = bm.verts[:] + bm.edges[:] + bm.faces[:]
            bmesh.ops.bisect_plane(bm, geom=geom, plane_co=co, plane_no=no)
    me = bpy.data.meshes.new(name)
    bm.to_mesh(me)
    bm.free()
    return me


def build(bind=True):
    """Builds the scene in the current (empty) file; returns (bar, modifier, empty)."""
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 1, FRAME_END
    me = _bar_mesh("Bar")
    bar = bpy.data.objects.new("Bar", me)
    bar.location = (0.0, 0.0, 4.45)
    scene.collection.objects.link(bar)
    bpy.context.view_layer.objects.active = bar
    bar.select_set(True)

    fixed = [v.index for v in me.vertices if v.co.z < -4.40]
    handle = [v.index for v in me.vertices if v.co.z > 4.20]
    bar.vertex_groups.new(name="Fixed").add(fixed, 1.0, "REPLACE")
    bar.vertex_groups.new(name="Handle").add(handle, 1.0, "REPLACE")

    # Role colors, as in the thesis's figures: fixed red, handle green, free grey.
    attr = me.color_attributes.new("Roles", "FLOAT_COLOR", "POINT")
    for v in me.vertices:
        attr.data[v.index].color = (0.75, 0.75, 0.78, 1.0)
    for i in fixed:
        attr.data[i].color = (0.85, 0.12, 0.10, 1.0)
    for i in handle:
        attr.data[i].color = (0.10, 0.70, 0.20, 1.0)

    empty = bpy.data.objects.new("Handle Driver", None)
    empty.empty_display_type = "ARROWS"
    empty.location = (0.0, 0.0, 8.9)
    scene.collection.objects.link(empty)

    bpy.ops.object.modifier_add(type="DISCRETE_ELASTICA")
    md = bar.modifiers[-1]
    md.fixed_vertex_group = "Fixed"
    handle = md.handles.new()
    handle.vertex_group = "Handle"
    handle.object = empty
    if bind:
        with bpy.context.temp_override(object=bar, active_object=bar):
            bpy.ops.object.discrete_elastica_bind(modifier=md.name)

    # Keyframes: rest at 1, bend 90 degrees about X by frame 32, add a twist by 48.
    empty.keyframe_insert("location", frame=1)
    empty.keyframe_insert("rotation_euler", frame=1)
    empty.location = (0.0, -4.2, 5.3)
    empty.rotation_euler = (math.radians(90.0), 0.0, 0.0)
    empty.keyframe_insert("location", frame=32)
    empty.keyframe_insert("rotation_euler", frame=32)
    empty.rotation_euler = (math.radians(90.0), math.radians(60.0), 0.0)
    empty.keyframe_insert("rotation_euler", frame=48)
    empty.keyframe_insert("location", frame=48)

    _camera_and_look(scene)
    return bar, md, empty


def _camera_and_look(scene):
    cam_data = bpy.data.cameras.new("Camera")
    cam_data.lens = 33
    cam = bpy.data.objects.new("Camera", cam_data)
    cam.location = (15.5, 4.5, 6.0)
    scene.collection.objects.link(cam)
    target = bpy.data.objects.new("Camera Target", None)
    target.location = (0.0, -1.9, 4.45)
    scene.collection.objects.link(target)
    con = cam.constraints.new("TRACK_TO")
    con.target = target
    con.track_axis = "TRACK_NEGATIVE_Z"
    con.up_axis = "UP_Y"
    scene.camera = cam

    scene.render.engine = "BLENDER_WORKBENCH"
    scene.render.resolution_x = 960
    scene.render.resolution_y = 540
    scene.render.resolution_percentage = 100
    scene.render.image_settings.file_format = "PNG"
    shading = scene.display.shading
    shading.light = "STUDIO"
    shading.color_type = "VERTEX"
    shading.show_cavity = False
    shading.show_shadows = True
    scene.display.render_aa = "8"
    world = bpy.data.worlds.new("World")
    world.color = (0.05, 0.05, 0.06)
    scene.world = world
