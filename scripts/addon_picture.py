"""The README's picture of the Blender add-on: Blender 3.4, headless, installs the add-on zip,
imports the hypertexture scene with its camera and light, sets amplitude = 0.15 in the
sidebar's parameters, applies, and renders the object with Cycles; prints the panel's
settings as text (headless Blender draws no UI).

  blender -b --factory-startup --python-exit-code 1 --python scripts/addon_picture.py -- \
      build/python/asperity_blender.zip scenes/hypertexture-sphere.toml docs/images/blender-addon.png
(run with BLENDER_USER_SCRIPTS pointing at a scratch folder, as scripts/addon-picture.sh does)
"""
import sys

import bpy

zip_path, scene_path, out = sys.argv[sys.argv.index("--") + 1:]
bpy.ops.preferences.addon_install(filepath=zip_path, overwrite=True)
bpy.ops.preferences.addon_enable(module="asperity_blender")
for o in list(bpy.data.objects):
    bpy.data.objects.remove(o)
bpy.ops.import_scene.asperity(filepath=scene_path, set_view=True, cell=0.01)
obj = bpy.context.object
settings = obj.asperity
for p in settings.params:
    if p.name == "amplitude":
        p.value = 0.15
bpy.ops.object.asperity_apply()
obj = bpy.context.object
material = bpy.data.materials.new("clay")
material.diffuse_color = (0.85, 0.75, 0.6, 1)
material.use_nodes = True
material.node_tree.nodes["Principled BSDF"].inputs["Base Color"].default_value = (0.85, 0.75, 0.6, 1)
obj.data.materials.append(material)
scene = bpy.context.scene
scene.render.engine = "CYCLES"
scene.cycles.device = "CPU"
scene.cycles.samples = 32
scene.cycles.use_denoising = False  # Debian's Blender has no OpenImageDenoise
scene.render.resolution_x, scene.render.resolution_y = 480, 360
scene.render.film_transparent = False
world = bpy.data.worlds.new("world")
world.color = (0.05, 0.05, 0.06)
scene.world = world
scene.render.image_settings.file_format = "PNG"
scene.render.filepath = out
bpy.ops.render.render(write_still=True)
settings = obj.asperity
print("panel: scene", settings.path.split("/")[-1], "| field", settings.field, "|",
      dict(DC_MESH="Dual-contouring mesh").get(settings.representation, settings.representation),
      "| cell", settings.cell)
for p in obj.asperity.params:
    print(f"panel: {p.name} = {p.value:g}" + (f"  (slider {p.lo:g} .. {p.hi:g})" if p.ranged else ""))
print("panel: vertices", len(obj.data.vertices))
