# asperity's Blender scene: imports the VDB (Volume to Mesh, or a volume) or the mesh that
# `asperity export blender` wrote and renders it headless with asperity's camera. Everything scene-specific comes from the JSON file
# named after "--", never from text pasted into this script, so no scene string can
# become code here.
#   blender -b --factory-startup --python-exit-code 1 --python render.py -- params.json [OUTPUT...]
# The scene is built once and rendered in each of the JSON's "modes" (shaded, normal, depth)
# in turn, one start-up for all. OUTPUT... (default: the JSON's "outputs") are where the
# images go, one per mode in that order; asperity passes temporary names that it renames into
# place once Blender has succeeded.
import array
import atexit
import json
import math
import os
import shutil
import sys
import tempfile

import bpy
import mathutils

arguments = sys.argv[sys.argv.index("--") + 1:]
params = json.load(open(arguments[0]))
modes = params["modes"]  # each of shaded | normal | depth, or volume alone
image_paths = arguments[1:] if len(arguments) > 1 else params["outputs"]
if len(image_paths) != len(modes):
    raise SystemExit(f"asperity: {len(modes)} modes but {len(image_paths)} output paths")

bpy.ops.wm.read_factory_settings(use_empty=True)
scene = bpy.context.scene

# Blender rewrites a backslash in a file path as a folder separator, even on Linux, so it
# gets only paths of our making: a private folder holding a link to the VDB and the image's
# name, which is moved to image_path once written. Python handles any path the user has.
scratch = tempfile.mkdtemp(prefix="asperity-blender-")
atexit.register(shutil.rmtree, scratch, True)


def emission_material(name, build):
    material = bpy.data.materials.new(name)
    material.use_nodes = True
    nodes, links = material.node_tree.nodes, material.node_tree.links
    nodes.clear()
    output = nodes.new("ShaderNodeOutputMaterial")
    emission = nodes.new("ShaderNodeEmission")
    emission.inputs["Strength"].default_value = 1.0
    links.new(emission.outputs["Emission"], output.inputs["Surface"])
    build(nodes, links, emission.inputs["Color"])
    return material


def surface_material(mode):
    """The material of a surface in a mode: its normal or ray length as emission, or
    asperity's shading."""
    if mode == "normal":
        def normal_colour(nodes, links, colour):
            geometry = nodes.new("ShaderNodeNewGeometry")
            scale = nodes.new("ShaderNodeVectorMath")
            scale.operation = "MULTIPLY_ADD"
            scale.inputs[1].default_value = (0.5, 0.5, 0.5)
            scale.inputs[2].default_value = (0.5, 0.5, 0.5)
            links.new(geometry.outputs["Normal"], scale.inputs[0])
            links.new(scale.outputs["Vector"], colour)
        return emission_material("asperity_normal", normal_colour)
    if mode == "depth":
        def ray_length(nodes, links, colour):
            path = nodes.new("ShaderNodeLightPath")
            links.new(path.outputs["Ray Length"], colour)
        return emission_material("asperity_depth", ray_length)
    # asperity's shading exactly: Lambert (Diffuse BSDF at roughness 0; the Principled
    # BSDF's diffuse brightens towards grazing angles) plus the ambient term as emission
    # (a white world would add it only after many samples, and with occlusion).
    material = bpy.data.materials.new("asperity_material")
    material.use_nodes = True
    nodes, links = material.node_tree.nodes, material.node_tree.links
    nodes.clear()
    output = nodes.new("ShaderNodeOutputMaterial")
    colour = (*params["material"]["color"], 1.0)
    diffuse = nodes.new("ShaderNodeBsdfDiffuse")
    diffuse.inputs["Color"].default_value = colour
    diffuse.inputs["Roughness"].default_value = 0.0
    ambient = nodes.new("ShaderNodeEmission")
    ambient.inputs["Color"].default_value = colour
    ambient.inputs["Strength"].default_value = params["light"]["ambient"]
    add = nodes.new("ShaderNodeAddShader")
    links.new(diffuse.outputs["BSDF"], add.inputs[0])
    links.new(ambient.outputs["Emission"], add.inputs[1])
    links.new(add.outputs["Shader"], output.inputs["Surface"])
    # Not a light: sampled as one, the emissive mesh would compete with the sun for the
    # single sample and the image would be noise.
    if hasattr(material.cycles, "sample_as_light"):  # Blender 3.4
        material.cycles.sample_as_light = False
    else:  # 3.5 and later
        material.cycles.emission_sampling = "NONE"
    return material


def read_ply(path):
    """The vertices (x y z nx ny nz, as one flat array of floats) and the triangles' vertex
    indices (flat) of the binary PLY that asperity writes through Assimp. Standard library
    only: Blender's Python may not see the system's numpy (under pyenv, for one)."""
    with open(path, "rb") as f:
        header = []
        while True:
            line = f.readline()
            if not line:
                raise RuntimeError(f"{path}: no end_header")
            header.append(line.decode("ascii").strip())
            if header[-1] == "end_header":
                break
        counts = {w[1]: int(w[2]) for w in (h.split() for h in header) if w[0] == "element"}
        expected = ["format binary_little_endian 1.0", "property float x", "property float y",
                    "property float z", "property float nx", "property float ny",
                    "property float nz", "property list uchar int vertex_index"]
        missing = [e for e in expected if e not in header]
        if missing or sys.byteorder != "little":
            raise RuntimeError(f"{path}: not asperity's PLY layout (no {missing[0]!r})"
                               if missing else "a big-endian machine")
        vertices = array.array("f")
        vertices.frombytes(f.read(4 * 6 * counts["vertex"]))
        # Each face: a count byte (3) and three int32 indices; drop the count bytes.
        faces = bytearray(f.read(13 * counts["face"]))
    if len(vertices) != 6 * counts["vertex"] or len(faces) != 13 * counts["face"]:
        raise RuntimeError(f"{path}: shorter than its header says")
    if any(faces[i] != 3 for i in range(0, len(faces), 13)):
        raise RuntimeError(f"{path}: faces that are not triangles")
    del faces[::13]
    triangles = array.array("i")
    triangles.frombytes(bytes(faces))
    return vertices, triangles


if params["blender_mode"] == "mesh":
    # asperity's mesh, its exact normals as custom split normals (the file splits a vertex
    # where its triangles' normals differ: along sharp edges).
    vertices, indices = read_ply(params["mesh"])
    n_vertices, n_triangles = len(vertices) // 6, len(indices) // 3
    mesh = bpy.data.meshes.new("asperity_mesh")
    mesh.vertices.add(n_vertices)
    # (x y z out of each x y z nx ny nz by strided slices: C speed, no Python loop)
    co = array.array("f", bytes(4 * 3 * n_vertices))
    for k in range(3):
        co[k::3] = vertices[k::6]
    mesh.vertices.foreach_set("co", co)
    mesh.loops.add(3 * n_triangles)
    mesh.loops.foreach_set("vertex_index", indices)
    mesh.polygons.add(n_triangles)
    mesh.polygons.foreach_set("loop_start", range(0, 3 * n_triangles, 3))
    mesh.polygons.foreach_set("loop_total", [3] * n_triangles)
    mesh.polygons.foreach_set("use_smooth", [True] * n_triangles)
    mesh.update(calc_edges=True)
    mesh.use_auto_smooth = True  # Blender 3.4 uses custom normals only with auto smooth on
    mesh.normals_split_custom_set_from_vertices(
        list(zip(vertices[3::6], vertices[4::6], vertices[5::6])))
    surface = bpy.data.objects.new("asperity_mesh", mesh)
    scene.collection.objects.link(surface)
else:
    # ---- the VDB, with Blender's half-voxel offset undone on this side (docs/renderers.md) ----
    vdb_link = os.path.join(scratch, "field.vdb")
    os.symlink(os.path.abspath(params["vdb"]), vdb_link)
    volume = bpy.data.volumes.new("asperity")
    volume.filepath = vdb_link
    volume.grids.load()
    volume_object = bpy.data.objects.new("asperity_volume", volume)
    scene.collection.objects.link(volume_object)
    grid = volume.grids[params["grid"]]
    index_to_object = mathutils.Matrix(grid.matrix_object).to_3x3()
    volume_object.location = index_to_object @ mathutils.Vector((-0.5, -0.5, -0.5))
    bpy.context.view_layer.update()
    if params["blender_mode"] == "surface":
        mesh = bpy.data.meshes.new("asperity_surface")
        surface = bpy.data.objects.new("asperity_surface", mesh)
        scene.collection.objects.link(surface)
        modifier = surface.modifiers.new("volume_to_mesh", "VOLUME_TO_MESH")
        modifier.object = volume_object
        modifier.grid_name = params["grid"]
        modifier.resolution_mode = "GRID"
        modifier.threshold = 0.0
        modifier.adaptivity = 0.0
        modifier.use_smooth_shade = True
        # Smooth where the surface curves, sharp where it folds (a box's edges): interpolated
        # normals across a 90° edge would be wrong by up to 45° there.
        mesh.use_auto_smooth = True
        mesh.auto_smooth_angle = math.radians(params.get("auto_smooth_degrees", 30.0))
        volume_object.hide_render = True
    else:
        surface = None
        # asperity's medium (docs/volumes.md): Principled Volume has its scattering and
        # absorption (Color, Density = scale × the density grid, Absorption Color); its own
        # emission does not follow the density, so an Emission shader fed by the grid carries
        # the medium's emission and the ambient term, σ_s·ambient, as on surfaces.
        medium = params["medium"]
        material = bpy.data.materials.new("asperity_volume")
        material.use_nodes = True
        nodes, links = material.node_tree.nodes, material.node_tree.links
        nodes.clear()
        output = nodes.new("ShaderNodeOutputMaterial")
        principled = nodes.new("ShaderNodeVolumePrincipled")
        principled.inputs["Color"].default_value = (*medium["color"], 1.0)
        principled.inputs["Density"].default_value = medium["scale"]
        principled.inputs["Density Attribute"].default_value = params["grid"]
        principled.inputs["Absorption Color"].default_value = (*medium["absorption_color"], 1.0)
        principled.inputs["Anisotropy"].default_value = 0.0
        principled.inputs["Emission Strength"].default_value = 0.0
        ambient = params["light"]["ambient"] * medium["scale"]
        glow = [medium["emission"] * e + ambient * c
                for e, c in zip(medium["emission_color"], medium["color"])]
        density = nodes.new("ShaderNodeAttribute")
        density.attribute_name = params["grid"]
        # On camera rays only: Cycles would also gather the glow along a scattered ray, a
        # second bounce that asperity's single scattering does not have.
        path = nodes.new("ShaderNodeLightPath")
        camera_only = nodes.new("ShaderNodeMath")
        camera_only.operation = "MULTIPLY"
        links.new(density.outputs["Fac"], camera_only.inputs[0])
        links.new(path.outputs["Is Camera Ray"], camera_only.inputs[1])
        emission = nodes.new("ShaderNodeEmission")
        emission.inputs["Color"].default_value = (*glow, 1.0)
        links.new(camera_only.outputs["Value"], emission.inputs["Strength"])
        add = nodes.new("ShaderNodeAddShader")
        links.new(principled.outputs["Volume"], add.inputs[0])
        links.new(emission.outputs["Emission"], add.inputs[1])
        links.new(add.outputs["Shader"], output.inputs["Volume"])
        volume.materials.append(material)

# ---- the camera: asperity's primary rays ------------------------------------------------------
cam = params["camera"]
camera_data = bpy.data.cameras.new("asperity_camera")
camera_data.sensor_fit = "HORIZONTAL"
if cam["orthographic"]:
    camera_data.type = "ORTHO"
    camera_data.ortho_scale = cam["ortho_width"]
else:
    camera_data.angle = math.radians(cam["fov_degrees"])
camera_data.shift_x = camera_data.shift_y = 0.0
camera_data.clip_start = 1e-3
camera_data.clip_end = 1e5
camera = bpy.data.objects.new("asperity_camera", camera_data)
camera.matrix_world = mathutils.Matrix(cam["matrix"])  # asperity's camera frame
scene.collection.objects.link(camera)
scene.camera = camera

# ---- light (shaded mode) ----------------------------------------------------------------------
world = bpy.data.worlds.new("asperity_world")
world.use_nodes = True
world.node_tree.nodes["Background"].inputs["Strength"].default_value = 0.0  # the ambient term is the material's emission
scene.world = world
volume_mode = params["blender_mode"] == "volume"
light = params["light"]
if light["directional"]:
    sun = bpy.data.lights.new("asperity_sun", "SUN")
    # Blender's sun gives irradiance = its strength: π·I makes a Lambert surface of
    # albedo ρ as bright as asperity's ρ·I; 4π·I makes the isotropic phase function
    # (1/4π) scatter σ_s·I, as asperity's medium does.
    sun.energy = light["intensity"] * (4 if volume_mode else 1) * math.pi
    sun.angle = 0.0
    sun_object = bpy.data.objects.new("asperity_sun", sun)
    direction = mathutils.Vector(light["direction"]).normalized()
    sun_object.rotation_euler = direction.to_track_quat("-Z", "Y").to_euler()
else:
    point = bpy.data.lights.new("asperity_light", "POINT")
    point.energy = light["intensity"] * (4 if volume_mode else 1) * 4 * math.pi * 100
    sun_object = bpy.data.objects.new("asperity_light", point)
    sun_object.location = light["position"]
# A medium always shadows itself (asperity's shadow rays); surfaces as the scene says.
sun_object.data.cycles.cast_shadow = light["shadows"] or volume_mode

# ---- a deterministic render (docs/renderers.md) -----------------------------------------------
scene.render.engine = "CYCLES"
scene.cycles.device = "CPU"
scene.cycles.samples = params.get("samples", 1)
scene.cycles.use_denoising = False
scene.cycles.use_adaptive_sampling = False
scene.cycles.max_bounces = 0  # direct light only, as asperity shades
scene.cycles.transparent_max_bounces = 32
scene.render.film_transparent = True
scene.render.dither_intensity = 0.0
scene.render.use_stamp = False
scene.render.resolution_x = params["width"]
scene.render.resolution_y = params["height"]
scene.render.resolution_percentage = 100
scene.view_settings.view_transform = "Raw"
scene.render.image_settings.file_format = "OPEN_EXR"
scene.render.image_settings.color_mode = "RGBA"
scene.render.image_settings.color_depth = "32"

# ---- each mode: its material and light, one render ---------------------------------------------
for mode, image_path in zip(modes, image_paths):
    if surface is not None:
        surface.data.materials.clear()
        surface.data.materials.append(surface_material(mode))
    lit = mode == "shaded" or volume_mode
    if lit and sun_object.name not in scene.collection.objects:
        scene.collection.objects.link(sun_object)
    if not lit and sun_object.name in scene.collection.objects:
        scene.collection.objects.unlink(sun_object)
    scratch_image = os.path.join(scratch, f"image-{mode}.exr")
    scene.render.filepath = scratch_image
    bpy.ops.render.render(write_still=True)
    shutil.move(scratch_image, image_path)
    print("asperity: wrote", image_path)
