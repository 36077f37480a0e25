"""The Blender add-on, headless in the real Blender 3.4: install the zip the build made,
import a bundled scene and a scene with a parameter, change the parameter and apply, check
the objects, render 64² and compare the silhouette with asperity's own render.

  blender -b --factory-startup --python-exit-code 1 --python addon_test.py -- ZIP SOURCE_DIR WORK

BLENDER_USER_SCRIPTS should point into WORK, so that the add-on is installed there and not
into the user's Blender settings.
"""
import math
import os
import shutil
import sys

import bpy
import mathutils
import numpy as np

zip_path, source, work = sys.argv[sys.argv.index("--") + 1:]
failures = []


def check(condition, message):
    print(("ok   " if condition else "FAIL ") + message)
    if not condition:
        failures.append(message)


shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
bpy.ops.preferences.addon_install(filepath=zip_path, overwrite=True)
bpy.ops.preferences.addon_enable(module="asperity_blender")
installed = bpy.utils.user_resource("SCRIPTS", path="addons")
check(installed.startswith(os.path.realpath(os.environ.get("BLENDER_USER_SCRIPTS", "/nonexistent")))
      or installed.startswith(os.environ.get("BLENDER_USER_SCRIPTS", "/nonexistent")),
      f"the add-on went into the test's own scripts folder ({installed})")

# The module is importable in Blender's Python once the add-on is enabled (the console's view).
import asperity  # noqa: E402

check(os.path.dirname(asperity.__file__).startswith(installed), "import asperity finds the add-on's copy")
hyper = os.path.join(source, "scenes", "hypertexture-sphere.toml")
pts = np.zeros((2, 3))
check(asperity.load(hyper).field("surface").values(pts).shape == (2,), "the module evaluates in Blender")


def clear_scene():
    # Not read_factory_settings: it would reset the preferences and so disable the add-on.
    for o in list(bpy.data.objects):
        bpy.data.objects.remove(o)


def world_extent(obj):
    corners = [obj.matrix_world @ mathutils.Vector(c) for c in obj.bound_box]
    return [max(c[k] for c in corners) - min(c[k] for c in corners) for k in range(3)]


# ---- a bundled scene as the dual-contouring mesh ------------------------------------------------
clear_scene()
bpy.ops.import_scene.asperity(filepath=hyper, cell=0.04)
obj = bpy.context.object
check(obj is not None and obj.type == "MESH", "the import made a mesh object")
check(len(obj.data.vertices) > 2000, f"it has {len(obj.data.vertices)} vertices")
# asperity's y-up sphere of radius ~1 ± 0.12·(fBm) stands in Blender's z-up as the same size.
extent = world_extent(obj)
check(all(1.7 < e < 2.6 for e in extent), f"its extent is the bumpy unit sphere's: {extent}")
check(obj.data.has_custom_normals, "it carries the field's normals as custom split normals")
# Its amplitude (a [params] entry) to 0 and applied: the bumps go, the unit sphere is left.
amplitude = [p for p in obj.asperity.params if p.name == "amplitude"]
check(len(amplitude) == 1 and abs(amplitude[0].value - 0.12) < 1e-6, "the sidebar holds the scene's amplitude")
amplitude[0].value = 0.0
bpy.ops.object.asperity_apply()
smooth = world_extent(bpy.context.object)
check(all(abs(e - 2.0) < 0.02 for e in smooth), f"with amplitude 0 it is the unit sphere: {smooth}")

# ---- a parameter changed and applied -------------------------------------------------------------
scene_path = os.path.join(work, "ball.toml")
with open(scene_path, "w") as f:
    f.write('[params]\nradius = { value = 0.5, min = 0.2, max = 1.5 }\n'
            '[fields]\nsurface = "sphere(radius = radius, center = [0.5, 0.3, 0])"\n'
            '[camera]\neye = [0, 0, 4]\nfov = 50\n[bounds]\nmin = [-2, -2, -2]\nmax = [2, 2, 2]\n')
clear_scene()
bpy.ops.import_scene.asperity(filepath=scene_path, cell=0.02, set_view=True)
obj = bpy.context.object
settings = obj.asperity
check([p.name for p in settings.params] == ["radius"] and settings.params[0].value == 0.5,
      "the sidebar holds the scene's parameter")
before = world_extent(obj)[0]
settings.params[0].value = 1.0
check(abs(settings.params[0].fraction - (1.0 - 0.2) / 1.3) < 1e-6, "the slider follows the value")
bpy.ops.object.asperity_apply()
obj = bpy.context.object
after = world_extent(obj)[0]
check(abs(before - 1.0) < 0.05 and abs(after - 2.0) < 0.05,
      f"apply re-evaluated the field: diameter {before:.3f} -> {after:.3f} (want 1 -> 2)")
check(len([o for o in bpy.data.objects if o.type == "MESH"]) == 1, "apply replaced the object")

# ---- the level-set and fog representations --------------------------------------------------------
settings = obj.asperity
settings.representation = "LEVEL_SET"
bpy.ops.object.asperity_apply()
level = bpy.context.object
depsgraph = bpy.context.evaluated_depsgraph_get()
evaluated = level.evaluated_get(depsgraph).to_mesh()
xs = [(level.matrix_world @ v.co).x for v in evaluated.vertices]
check(len(xs) > 500 and abs(max(xs) - min(xs) - 2.0) < 0.1,
      f"the level-set mesh (Volume to Mesh): {len(xs)} vertices, diameter "
      f"{max(xs) - min(xs) if xs else 0:.3f} (want 2 within a few voxels)")
level.evaluated_get(depsgraph).to_mesh_clear()
settings = level.asperity
settings.representation = "DC_MESH"
bpy.ops.object.asperity_apply()

# ---- errors are reports, not tracebacks -------------------------------------------------------------
bad = os.path.join(work, "bad.toml")
with open(bad, "w") as f:
    f.write('[fields]\nsurface = "sphre(radius = 1)"\n')
try:
    bpy.ops.import_scene.asperity(filepath=bad)
    check(False, "a bad scene is refused")
except RuntimeError as e:  # how bpy.ops passes on an operator's error report
    check("bad.toml:2:12" in str(e) and "did you mean 'sphere'" in str(e),
          f"a bad scene is reported with its position: {str(e).splitlines()[0]}")

# ---- a 64² render whose silhouette agrees with asperity's --------------------------------------------
scene = bpy.context.scene
scene.render.engine = "CYCLES"
scene.cycles.device = "CPU"
scene.cycles.samples = 4
scene.cycles.use_denoising = False
scene.render.film_transparent = True
scene.render.resolution_x = scene.render.resolution_y = 64
scene.render.resolution_percentage = 100
scene.render.image_settings.file_format = "OPEN_EXR"
scene.render.filepath = os.path.join(work, "blender.exr")
bpy.ops.render.render(write_still=True)
image = bpy.data.images.load(scene.render.filepath)
blender_alpha = np.array(image.pixels[:]).reshape(64, 64, 4)[::-1, :, 3] > 0.5  # bottom row first
ours = asperity.load(scene_path, params={"radius": 1.0}).render(size=(64, 64))["rgba"][..., 3] > 0.5
union = np.count_nonzero(blender_alpha | ours)
iou = np.count_nonzero(blender_alpha & ours) / max(union, 1)
# The mesh lies within a cell (0.02) of the sphere, a tenth of a pixel here; only pixels whose
# coverage is near one half can flip, a ring of ~1 pixel around a ~1000-pixel disc: IoU ≥ 0.95.
# The ball sits off the axis, so a camera turned or mirrored (or y-up not turned to z-up), or
# a radius not applied, would put it far below.
check(np.count_nonzero(ours) > 500 and iou >= 0.95,
      f"the silhouette agrees with asperity's: IoU {iou:.4f} ({np.count_nonzero(ours)} pixels)")

# The bar can fail: the same render mirrored left to right (the classic camera bug) is far below.
flipped = blender_alpha[:, ::-1]
mirrored_iou = np.count_nonzero(flipped & ours) / max(np.count_nonzero(flipped | ours), 1)
check(mirrored_iou < 0.8, f"a mirrored render would fail the bar: IoU {mirrored_iou:.4f}")

print(f"addon_test: {len(failures)} failures")
sys.exit(1 if failures else 0)
