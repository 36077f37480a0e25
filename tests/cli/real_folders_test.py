#!/usr/bin/env python3
"""Real folders: paths users have, and one run per report folder (the real POV-Ray and Blender).

    real_folders_test.py ASPERITY SOURCE_DIR WORK_DIR CASE

CASE is one of:
  names  render, export pov --render, export blender --render and harness on a scene file and
         output folders whose names hold spaces, quotes, $, ;, a backslash, a leading '-',
         non-ASCII letters and 150 more characters: every job succeeds, and every image equals
         the plain-named run's
  lock   two harness runs on one folder: the second exits 2 at once naming the folder and the
         first's process; with --wait it runs after the first; the first's report is complete
  kill   a run killed (SIGKILL) mid-way leaves the previous index.html and summary.json
         byte for byte
"""
import json
import os
import shutil
import subprocess
import sys
import time

asperity, source, work, case = sys.argv[1:5]
SCENE = ('title = "Real folders: a ball"\n[fields]\nsurface = "sphere(radius = 0.8) + '
         '0.05 * noise(frequency = 3)"\n[camera]\neye = [0, 0.4, 3]\n[bounds]\n'
         'min = [-1, -1, -1]\nmax = [1, 1, 1]\n')
HOSTILE = "-a b\"c'd$e;f\\g üñï " + "x" * 150


def fail(message):
    print("FAIL:", message)
    sys.exit(1)


def run(*args, status=0, timeout=600):
    p = subprocess.run([asperity, *args], capture_output=True, text=True, timeout=timeout)
    if status is not None and p.returncode != status:
        fail(f"{args[0]} exited {p.returncode}, expected {status}:\n{p.stderr[-3000:]}")
    return p


def fresh(*parts):
    path = os.path.join(work, *parts)
    shutil.rmtree(path, ignore_errors=True)
    os.makedirs(path)
    return path


def scene_in(folder, name):
    path = os.path.join(folder, name)
    with open(path, "w") as f:
        f.write(SCENE)
    return path


def same_image(a, b, what):
    p = subprocess.run([asperity, "compare", a, b, "--failthresh", "0", "--warnthresh", "0"],
                       capture_output=True, text=True)
    if p.returncode != 0:
        fail(f"{what}: the hostile-named run's image differs from the plain one's:\n{p.stdout}")


if case == "names":
    outputs = {}
    for kind, folder_name, scene_name in (("plain", "plain", "scene.toml"),
                                          ("hostile", HOSTILE, 'my scene "1" ü $x;y.toml')):
        root = fresh("names", folder_name)
        scene = scene_in(root, scene_name)
        out = os.path.join(root, "out " + folder_name[:20])
        os.makedirs(out)
        run("render", scene, "--size", "32", "32", "-q", "-o", os.path.join(out, "render.exr"))
        run("export", "pov", scene, "-o", out, "--size", "32", "32", "--mode", "normal", "--render")
        run("export", "blender", scene, "-o", out, "--size", "32", "32", "--mode", "normal",
            "--voxel", "0.02", "--render")
        report = os.path.join(root, "report " + folder_name[:20])
        run("harness", scene, "-o", report, "--size", "32", "--modes", "normal", "-q")
        summary = json.load(open(os.path.join(report, "summary.json")))
        jobs = [j for s in summary["scenes"] for j in s["jobs"]]
        if len(jobs) < 3 or any(j["status"] != "done" for j in jobs):
            fail(f"{kind}: harness jobs {[(j['renderer'], j['status'], j.get('failure')) for j in jobs]}")
        pngs = sorted(f for f in os.listdir(out) if f.endswith(".png"))
        exrs = sorted(f for f in os.listdir(out) if f.endswith(".exr"))
        if len(pngs) != 1 or len(exrs) != 2:
            fail(f"{kind}: outputs {os.listdir(out)}")
        leftovers = [f for f in os.listdir(out) + os.listdir(root) if f.startswith(".")]
        if leftovers:
            fail(f"{kind}: temporaries left behind: {leftovers}")
        images = {"render": os.path.join(out, "render.exr"), "povray": os.path.join(out, pngs[0]),
                  "blender": os.path.join(out, [e for e in exrs if e != "render.exr"][0])}
        for j in jobs:
            if j["image"]:
                images[f"harness {j['renderer']} {j['mode']}"] = os.path.join(report, j["image"])
        outputs[kind] = images
    for what in outputs["plain"]:
        same_image(outputs["plain"][what], outputs["hostile"][what], what)
    print("every command ran in", repr(HOSTILE[:40]), "... and matched the plain run")

elif case == "lock":
    root = fresh("lock")
    scene = scene_in(root, "scene.toml")
    report = os.path.join(root, "report")
    first = subprocess.Popen([asperity, "harness", scene, "-o", report, "--size", "48", "-q"],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    lock_file = os.path.join(report, ".asperity-lock")
    for _ in range(200):  # until the first run has taken the folder
        if os.path.exists(lock_file) and open(lock_file).read().strip() == str(first.pid):
            break
        time.sleep(0.05)
    else:
        fail("the first run never took the lock")
    started = time.monotonic()
    second = run("harness", scene, "-o", report, "--size", "48", "-q", status=2, timeout=60)
    if time.monotonic() - started > 5:
        fail("the second run did not exit at once")
    if report not in second.stderr or f"process {first.pid}" not in second.stderr:
        fail(f"the second run's message names neither the folder nor the process: {second.stderr}")
    waiting = run("harness", scene, "-o", report, "--size", "48", "-q", "--wait")
    if first.poll() is None:
        fail("--wait ran before the first run ended")
    if f"waiting for process {first.pid}" not in waiting.stderr:
        fail(f"--wait did not say whom it waited for: {waiting.stderr}")
    first.wait(timeout=600)
    if first.returncode != 0:
        fail(f"the first run failed: {first.stderr[-2000:]}")
    summary = json.load(open(os.path.join(report, "summary.json")))
    statuses = {j["status"] for s in summary["scenes"] for j in s["jobs"]}
    if statuses != {"reused"} or not summary["passed"]:
        fail(f"the waiting run's report: {statuses}, passed {summary['passed']}")
    print("second run refused:", second.stderr.strip().splitlines()[0])

elif case == "kill":
    root = fresh("kill")
    scene = scene_in(root, "scene.toml")
    report = os.path.join(root, "report")
    run("harness", scene, "-o", report, "--size", "32", "--modes", "normal", "-q")
    before = {f: open(os.path.join(report, f), "rb").read() for f in ("index.html", "summary.json")}
    killed = subprocess.Popen([asperity, "harness", scene, "-o", report, "--size", "64", "--rerun", "-q"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    time.sleep(3)  # mid-way: POV-Ray and Blender take longer than this at 64 px
    if killed.poll() is not None:
        fail("the run ended before it could be killed; the test lost its point")
    killed.kill()
    killed.wait()
    for f, data in before.items():
        if open(os.path.join(report, f), "rb").read() != data:
            fail(f"{f} changed under a killed run")
    # ...and the folder is free again: the kernel released the dead run's lock.
    run("harness", scene, "-o", report, "--size", "32", "--modes", "normal", "-q", timeout=300)
    print("the previous report survived a SIGKILL")
