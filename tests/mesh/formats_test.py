#!/usr/bin/env python3
"""`asperity export mesh` in all five formats, each opened by another program: Blender imports
the PLY, OBJ, STL and glTF binary (and must find every triangle), admesh checks the STL (one
part, no degenerate, backwards or disconnected facets, every stored normal right), and the
3MF's XML model (Blender 3.4 has no 3MF importer) holds the same triangles.

    formats_test.py ASPERITY SOURCE_DIR WORK_DIR
"""
import json
import os
import re
import shutil
import subprocess
import sys
import zipfile

asperity, source, work = sys.argv[1:4]
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
scene = os.path.join(source, "scenes", "analytic", "torus.toml")


def fail(message):
    print("FAIL:", message)
    sys.exit(1)


triangles = {}
for ext in ("ply", "obj", "stl", "glb", "3mf"):
    out = os.path.join(work, f"torus.{ext}")
    stats = os.path.join(work, f"{ext}.json")
    subprocess.run([asperity, "export", "mesh", scene, "-o", out, "--cell", "0.04", "-q", "--stats", stats],
                   check=True, timeout=120)
    triangles[ext] = json.load(open(stats))["export"]["triangles"]
print("triangles written:", triangles)
if len(set(triangles.values())) != 1:
    fail(f"the formats hold different triangle counts: {triangles}")
count = triangles["ply"]

# admesh: the STL is one closed part with consistent facets (its first column: as read).
report = subprocess.run(["admesh", os.path.join(work, "torus.stl")], capture_output=True, text=True,
                        check=True).stdout
def admesh(field):
    m = re.search(re.escape(field) + r"\s*:\s*(\d+)", report)
    if not m:
        fail(f"admesh printed no '{field}':\n{report}")
    return int(m.group(1))
checks = {"Number of parts": 1, "Degenerate facets": 0, "Backwards edges": 0, "Normals fixed": 0,
          "Total disconnected facets": 0, "Number of facets": count}
got = {k: admesh(k) for k in checks}
print("admesh:", got)
if got != checks:
    fail(f"admesh found {got}, expected {checks}")

# Blender imports the other four.
script = os.path.join(work, "import.py")
with open(script, "w") as f:
    f.write('''
import json, sys, bpy
import numpy
# Debian 12's Blender 3.4 glTF importer uses numpy.bool, which its numpy 1.24 no longer has
# (docs/renderers.md); a user of that pairing needs the same alias.
if not hasattr(numpy, "bool"):
    numpy.bool = bool
folder = sys.argv[sys.argv.index("--") + 1]
importers = {
    "ply": lambda p: bpy.ops.import_mesh.ply(filepath=p),
    "obj": lambda p: bpy.ops.wm.obj_import(filepath=p),
    "stl": lambda p: bpy.ops.import_mesh.stl(filepath=p),
    "glb": lambda p: bpy.ops.import_scene.gltf(filepath=p),
}
found = {}
for ext, load in importers.items():
    bpy.ops.wm.read_factory_settings(use_empty=True)
    load(folder + "/torus." + ext)
    meshes = [o.data for o in bpy.context.scene.objects if o.type == "MESH"]
    found[ext] = sum(len(m.polygons) for m in meshes)
print("FOUND", json.dumps(found))
''')
# Blender's embedded Python takes its standard library from the first python3 on PATH; under
# pyenv that one lacks the system's numpy, which Blender's glTF importer needs.
env = {**os.environ, "PATH": "/usr/bin:/bin:" + os.environ.get("PATH", "")}
p = subprocess.run(["blender", "-b", "--factory-startup", "--python-exit-code", "1", "--python", script, "--", work],
                   capture_output=True, text=True, timeout=300, env=env)
line = next((l for l in p.stdout.splitlines() if l.startswith("FOUND ")), None)
if p.returncode != 0 or line is None:
    fail(f"Blender failed ({p.returncode}):\n{p.stdout[-2000:]}\n{p.stderr[-2000:]}")
found = json.loads(line[len("FOUND "):])
print("Blender imported:", found)
if any(n != count for n in found.values()):
    fail(f"Blender found {found} triangles, expected {count} in each")

# 3MF: a zip whose 3D/3DModel.model lists the triangles.
with zipfile.ZipFile(os.path.join(work, "torus.3mf")) as z:
    model = z.read("3D/3DModel.model").decode()
n3mf = len(re.findall(r"<triangle\b", model))
print("3MF triangles:", n3mf)
if n3mf != count:
    fail(f"the 3MF model lists {n3mf} triangles, expected {count}")
print("ok")
