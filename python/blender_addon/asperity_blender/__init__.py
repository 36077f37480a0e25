"""asperity in Blender: import a scene file as an object, change its parameters in the
sidebar and apply them in-process through the asperity Python module shipped in this add-on
(the same extension python3 imports; Blender 3.4 runs on the system's Python 3.11).

File > Import > asperity scene (.toml) creates the object; View3D > Sidebar > asperity shows
its parameters, field, representation and cell or voxel size, Apply rebuilds it, and
"Camera and light" sets the scene's camera and light. asperity's world is y-up: the object
and the camera are turned +90° about X so that the scene stands upright in Blender's z-up.
"""

bl_info = {
    "name": "asperity",
    "author": "asperity",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "File > Import > asperity scene (.toml); View3D > Sidebar > asperity",
    "description": "Rough implicit surfaces (Hart 1995): fields from asperity scene files as "
                   "meshes or volumes, re-evaluated in-process",
    "category": "Import-Export",
}

import math
import os
import sys
import tempfile

import bpy
import mathutils
from bpy.props import (BoolProperty, CollectionProperty, EnumProperty, FloatProperty,
                       PointerProperty, StringProperty)
from bpy_extras.io_utils import ImportHelper

# The extension module and its libraries sit next to this file; on sys.path, `import
# asperity` in Blender's console gets the same module.
_HERE = os.path.dirname(os.path.abspath(__file__))
if _HERE not in sys.path:
    sys.path.insert(0, _HERE)
import asperity  # noqa: E402

# asperity's y-up world in Blender's z-up one.
Y_UP_TO_Z_UP = mathutils.Matrix.Rotation(math.radians(90.0), 4, "X")

REPRESENTATIONS = [
    ("DC_MESH", "Dual-contouring mesh", "asperity's mesh: sharp edges, the field's exact normals"),
    ("LEVEL_SET", "Level-set mesh", "an OpenVDB level set meshed by Volume to Mesh"),
    ("FOG", "Fog volume", "the scene's density as an OpenVDB volume"),
]


class AsperityError(Exception):
    """What the add-on reports to the user (never a traceback)."""


def _param_changed(self, _context):
    if self.ranged:
        self["fraction"] = (self.value - self.lo) / (self.hi - self.lo) if self.hi > self.lo else 0.0


def _fraction_changed(self, _context):
    self["value"] = self.lo + self.fraction * (self.hi - self.lo)


class AsperityParam(bpy.types.PropertyGroup):
    value: FloatProperty(name="Value", update=_param_changed)
    # A parameter with a range is shown as a slider over it.
    ranged: BoolProperty(default=False)
    lo: FloatProperty()
    hi: FloatProperty()
    fraction: FloatProperty(min=0.0, max=1.0, subtype="FACTOR", update=_fraction_changed)


def _field_items(self, _context):
    names = [n for n in self.field_names.split(",") if n]
    return [(n, n, "") for n in names] or [("", "(none)", "")]


class AsperitySettings(bpy.types.PropertyGroup):
    path: StringProperty(name="Scene", subtype="FILE_PATH")
    field_names: StringProperty()  # the scene's fields, comma-separated (the enum's items)
    field: EnumProperty(name="Field", items=_field_items)
    representation: EnumProperty(name="Representation", items=REPRESENTATIONS, default="DC_MESH")
    cell: FloatProperty(name="Cell", default=0.0, min=0.0, precision=4,
                        description="Mesh cell or voxel size (0: the bounds' longest side / 256)")
    params: CollectionProperty(type=AsperityParam)


def load_scene(settings):
    values = {p.name: p.value for p in settings.params}
    try:
        return asperity.load(bpy.path.abspath(settings.path), params=values)
    except asperity.SceneError as e:
        raise AsperityError(str(e)) from None


def read_parameters(settings, scene):
    """The scene's [params] into the settings, keeping the values already set."""
    old = {p.name: p.value for p in settings.params}
    settings.params.clear()
    for name, p in scene.params.items():
        item = settings.params.add()
        item.name = name
        item.ranged = p["min"] is not None and p["max"] is not None
        item.lo = p["min"] if p["min"] is not None else -1e30
        item.hi = p["max"] if p["max"] is not None else 1e30
        item.value = old.get(name, p["value"])


def voxel_size(scene, settings):
    if settings.cell > 0:
        return settings.cell
    lo, hi = scene.bounds
    return max(h - l for l, h in zip(lo, hi)) / 256


def dc_mesh(scene, settings, name):
    m = scene.mesh(field=settings.field or None, cell=settings.cell or None)
    positions, triangles = m["positions"], m["triangles"]
    mesh = bpy.data.meshes.new(name)
    mesh.vertices.add(len(positions))
    mesh.vertices.foreach_set("co", positions.astype("float32").ravel())
    mesh.loops.add(3 * len(triangles))
    mesh.loops.foreach_set("vertex_index", triangles.astype("int32").ravel())
    mesh.polygons.add(len(triangles))
    mesh.polygons.foreach_set("loop_start", range(0, 3 * len(triangles), 3))
    mesh.polygons.foreach_set("loop_total", [3] * len(triangles))
    mesh.polygons.foreach_set("use_smooth", [True] * len(triangles))
    mesh.update(calc_edges=True)
    mesh.use_auto_smooth = True  # Blender 3.4 uses custom normals only with auto smooth on
    # The exact gradient per triangle corner (each side's own at a sharp edge).
    mesh.normals_split_custom_set(m["corner_normals"].reshape(-1, 3).tolist())
    return bpy.data.objects.new(name, mesh)


def vdb_object(scene, settings, name, grid):
    folder = os.path.join(tempfile.gettempdir(), "asperity-blender")
    os.makedirs(folder, exist_ok=True)
    path = os.path.join(folder, f"{bpy.path.clean_name(name)}-{os.getpid()}.vdb")
    scene.export_vdb(path, field=settings.field or None, voxel=voxel_size(scene, settings))
    volume = bpy.data.volumes.new(name)
    volume.filepath = path
    volume.grids.load()
    if grid not in volume.grids:
        raise AsperityError(f"the VDB has no '{grid}' grid (a scene without a density has no fog)")
    obj = bpy.data.objects.new(name, volume)
    # Blender places a voxel's value at its corner, OpenVDB at its centre: undo the offset.
    index_to_object = mathutils.Matrix(volume.grids[grid].matrix_object).to_3x3()
    obj.matrix_basis = mathutils.Matrix.Translation(index_to_object @ mathutils.Vector((-0.5, -0.5, -0.5)))
    return obj


def build(context, settings, name):
    """A new object for the settings (its data in Blender's z-up), linked to the scene."""
    scene = load_scene(settings)
    read_parameters(settings, scene)
    if settings.field and settings.field not in scene.fields:
        raise AsperityError(f"the scene has no field '{settings.field}'")
    collection = context.collection
    if settings.representation == "DC_MESH":
        obj = dc_mesh(scene, settings, name)
    elif settings.representation == "FOG":
        obj = vdb_object(scene, settings, name, "density")
    else:
        volume = vdb_object(scene, settings, name + " (level set)", "surface")
        volume.hide_render = volume.hide_viewport = True
        collection.objects.link(volume)
        obj = bpy.data.objects.new(name, bpy.data.meshes.new(name))
        modifier = obj.modifiers.new("volume_to_mesh", "VOLUME_TO_MESH")
        modifier.object = volume
        modifier.grid_name = "surface"
        modifier.resolution_mode = "GRID"
        modifier.threshold = 0.0
        modifier.adaptivity = 0.0
        modifier.use_smooth_shade = True
        volume.matrix_world = Y_UP_TO_Z_UP @ volume.matrix_basis
        obj["asperity_level_set"] = volume.name
    obj.matrix_world = Y_UP_TO_Z_UP @ obj.matrix_basis
    collection.objects.link(obj)
    return obj


def copy_settings(source, target):
    for key in ("path", "field_names", "representation", "cell"):
        setattr(target, key, getattr(source, key))
    if source.field:
        target.field = source.field
    target.params.clear()
    for p in source.params:
        q = target.params.add()
        q.name, q.ranged, q.lo, q.hi = p.name, p.ranged, p.lo, p.hi
        q.value = p.value


def remove(obj):
    helper = obj.get("asperity_level_set")
    if helper and helper in bpy.data.objects:
        bpy.data.objects.remove(bpy.data.objects[helper])
    bpy.data.objects.remove(obj)


def set_view(context, scene):
    """The scene's camera and light, in Blender's z-up."""
    c = scene.camera
    data = bpy.data.cameras.new("asperity camera")
    data.sensor_fit = "HORIZONTAL"
    if c["orthographic"]:
        data.type = "ORTHO"
        data.ortho_scale = c["ortho_width"]
    else:
        data.angle = math.radians(c["fov_degrees"])
    data.clip_start, data.clip_end = 1e-3, 1e5
    camera = bpy.data.objects.new("asperity camera", data)
    camera.matrix_world = Y_UP_TO_Z_UP @ mathutils.Matrix(c["matrix"])
    context.collection.objects.link(camera)
    context.scene.camera = camera
    light = scene.light
    if light["directional"]:
        lamp = bpy.data.lights.new("asperity light", "SUN")
        lamp.energy = light["intensity"] * math.pi  # irradiance π·I: asperity's Lambert shading
        lamp_object = bpy.data.objects.new("asperity light", lamp)
        direction = (Y_UP_TO_Z_UP.to_3x3() @ mathutils.Vector(light["direction"])).normalized()
        lamp_object.rotation_euler = direction.to_track_quat("-Z", "Y").to_euler()
    else:
        lamp = bpy.data.lights.new("asperity light", "POINT")
        lamp.energy = light["intensity"] * 4 * math.pi * 100
        lamp_object = bpy.data.objects.new("asperity light", lamp)
        lamp_object.location = Y_UP_TO_Z_UP.to_3x3() @ mathutils.Vector(light["position"])
    context.collection.objects.link(lamp_object)


class IMPORT_SCENE_OT_asperity(bpy.types.Operator, ImportHelper):
    """Import an asperity scene file as a mesh or volume object"""
    bl_idname = "import_scene.asperity"
    bl_label = "Import asperity scene"
    bl_options = {"REGISTER", "UNDO"}
    filename_ext = ".toml"
    filter_glob: StringProperty(default="*.toml", options={"HIDDEN"})
    representation: EnumProperty(name="Representation", items=REPRESENTATIONS, default="DC_MESH")
    cell: FloatProperty(name="Cell", default=0.0, min=0.0, precision=4,
                        description="Mesh cell or voxel size (0: the bounds' longest side / 256)")
    set_view: BoolProperty(name="Camera and light", default=False,
                           description="Also set the scene's camera and light")

    def execute(self, context):
        try:
            scene = asperity.load(self.filepath)
        except asperity.SceneError as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        name = os.path.splitext(os.path.basename(self.filepath))[0]
        holder = context.scene.asperity_import  # settings before the object exists
        holder.path = self.filepath
        holder.field_names = ",".join(scene.fields)
        holder.field = scene.surface or scene.fields[0]
        holder.representation, holder.cell = self.representation, self.cell
        holder.params.clear()
        try:
            obj = build(context, holder, name)
        except (AsperityError, ValueError, OSError, RuntimeError) as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        copy_settings(holder, obj.asperity)
        if self.set_view:
            set_view(context, scene)
        context.view_layer.objects.active = obj
        obj.select_set(True)
        return {"FINISHED"}


class OnAsperityObject:
    """Available when the active object came from an asperity scene."""

    @classmethod
    def poll(cls, context):
        return context.object is not None and context.object.asperity.path != ""


class OBJECT_OT_asperity_apply(OnAsperityObject, bpy.types.Operator):
    """Re-evaluate the field with these settings and replace the object"""
    bl_idname = "object.asperity_apply"
    bl_label = "Apply"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        old = context.object
        name = old.name
        try:
            new = build(context, old.asperity, name + " new")
        except (AsperityError, ValueError, OSError, RuntimeError) as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        copy_settings(old.asperity, new.asperity)
        remove(old)
        new.name = name
        context.view_layer.objects.active = new
        new.select_set(True)
        return {"FINISHED"}


class OBJECT_OT_asperity_view(OnAsperityObject, bpy.types.Operator):
    """Add the scene's camera and light"""
    bl_idname = "object.asperity_view"
    bl_label = "Camera and light"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        try:
            set_view(context, load_scene(context.object.asperity))
        except AsperityError as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        return {"FINISHED"}


class VIEW3D_PT_asperity(OnAsperityObject, bpy.types.Panel):
    bl_label = "asperity"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "asperity"

    def draw(self, context):
        settings = context.object.asperity
        layout = self.layout
        layout.label(text=os.path.basename(settings.path), icon="FILE")
        layout.prop(settings, "field")
        layout.prop(settings, "representation", text="")
        layout.prop(settings, "cell")
        if settings.params:
            box = layout.box()
            box.label(text="Parameters")
            for p in settings.params:
                if p.ranged:
                    box.prop(p, "fraction", slider=True, text=f"{p.name} = {p.value:.4g}")
                else:
                    box.prop(p, "value", text=p.name)
        row = layout.row(align=True)
        row.operator(OBJECT_OT_asperity_apply.bl_idname, icon="FILE_REFRESH")
        row.operator(OBJECT_OT_asperity_view.bl_idname, icon="CAMERA_DATA")


def menu_import(self, _context):
    self.layout.operator(IMPORT_SCENE_OT_asperity.bl_idname, text="asperity scene (.toml)")


CLASSES = (AsperityParam, AsperitySettings, IMPORT_SCENE_OT_asperity, OBJECT_OT_asperity_apply,
           OBJECT_OT_asperity_view, VIEW3D_PT_asperity)


def register():
    for c in CLASSES:
        bpy.utils.register_class(c)
    bpy.types.Object.asperity = PointerProperty(type=AsperitySettings)
    bpy.types.Scene.asperity_import = PointerProperty(type=AsperitySettings)
    bpy.types.TOPBAR_MT_file_import.append(menu_import)


def unregister():
    bpy.types.TOPBAR_MT_file_import.remove(menu_import)
    del bpy.types.Scene.asperity_import
    del bpy.types.Object.asperity
    for c in reversed(CLASSES):
        bpy.utils.unregister_class(c)
