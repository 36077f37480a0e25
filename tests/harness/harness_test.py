#!/usr/bin/env python3
"""The harness end to end, with the real POV-Ray and Blender, on two tiny scenes.

    harness_test.py ASPERITY SOURCE_DIR WORK_DIR CASE

CASE is one of:
  all        both scenes x 4 renderers x 3 modes: no failed job, every expectation holds, the
             report's images exist; a second run reuses every job; the report opens in headless
             Chromium without console errors (screenshot in WORK_DIR/report.png)
  mirror     POV-Ray's camera mirrored on purpose: the harness must fail the ball's expectation
  halfvoxel  the VDB shifted by half a voxel on purpose: the harness must fail the ball's expectation
  meshvoxel  asperity's mesh for Blender shifted by half a cell on purpose: the same
  mutations  every bundled rough or fractal scene at the harness's own size, its VDB shifted by
             half a voxel: each meets its Blender expectations unshifted and breaks one shifted;
             the same for asperity's mesh in Blender on the noise scenes
             (tests/harness/expectations_test.cpp does the same for POV-Ray's)
  volume     a cloud (tests/harness/volume) in the volume mode of asperity, POV-Ray and Blender:
             its expectations hold; with the density scale doubled, or its noise of another
             seed, in POV-Ray's export, then in Blender's, each breaks that renderer's
  empty      the ball's camera turned away: both images empty; the harness must fail the scene
             (an empty image once passed every expectation: IoU 1, mean errors 0)
  missing    POV-Ray and Blender not on PATH: their jobs fail with that reason, asperity's run
  kill       a renderer killed mid-job, then the whole harness interrupted (on a scene POV-Ray
             is slow on, tests/harness/slow): earlier outputs stay
             byte for byte, the report says what did not finish
"""
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time

asperity, source, work, case = sys.argv[1:5]
scenes = os.path.join(source, "tests", "harness", "scenes")
ball = os.path.join(scenes, "ball.toml")
slow = os.path.join(source, "tests", "harness", "slow", "rough-ball.toml")
SIZE = ["--size", "48"]  # small: the whole file runs in about a minute on 2 cores
KILL_FOLDER = os.path.join(work, "kill")


def povray_rendering():
    """POV-Ray processes at work on an export of this test's harness run: asperity runs POV-Ray
    in the job's folder with names of its own, so the folder tells them from other tests'."""
    pids = subprocess.run(["pgrep", "-f", "^povray [+]I[.]asperity-povray-"], capture_output=True,
                          text=True).stdout.split()
    found = []
    for pid in pids:
        try:
            if os.path.realpath(f"/proc/{pid}/cwd").startswith(os.path.realpath(KILL_FOLDER) + "/"):
                found.append(pid)
        except OSError:
            pass  # ended meanwhile
    return found


def fail(message):
    print("FAIL:", message)
    sys.exit(1)


def harness(out, *args, expect_status=None, size=SIZE):
    cmd = [asperity, "harness", *args, "-o", out, *size]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
    print("$", " ".join(cmd), "->", p.returncode)
    print(p.stdout)
    if expect_status is not None and p.returncode != expect_status:
        print(p.stderr[-3000:])
        fail(f"harness exited {p.returncode}, expected {expect_status}")
    return p, json.load(open(os.path.join(out, "summary.json")))


def failed_expectations(summary):
    return [(s["id"], e) for s in summary["scenes"] for e in s["expectations"] if not e["holds"]]


def caught_by_each_scene(name, chosen, renderer, fault, modes=("normal", "depth")):
    """The scenes meet their expectations against the renderer, and each breaks at least one of
    them with the fault; at the harness's own size (the expectations were measured there)."""
    out = fresh(name)
    # (a sweep's scene once, at its [params]: its bars hold at every point, and one is enough)
    common = ["--renderers", "asperity", renderer, "--modes", *modes, "--no-sweep"]
    harness(out, *chosen, *common, expect_status=0, size=[])
    _, summary = harness(out, *chosen, *common, "--fault", fault, expect_status=1, size=[])
    caught = {}
    for sid, e in failed_expectations(summary):
        if e["renderer"] == renderer and e["measured"]:
            caught.setdefault(sid, []).append(f"{e['metric']} {e['op']} {e['value']}: {e['measured_value']:.4g}")
    for sid, lines in sorted(caught.items()):
        print(f"{renderer} {sid}: {'; '.join(lines)}")
    missed = [s["id"] for s in summary["scenes"] if s["id"] not in caught]
    if missed:
        fail(f"{fault} passed every {renderer} expectation of {missed}")


def read(path):
    with open(path, "rb") as f:
        return f.read()


def fresh(name):
    out = os.path.join(work, name)
    shutil.rmtree(out, ignore_errors=True)
    return out


if case == "all":
    out = fresh("all")
    _, summary = harness(out, scenes, expect_status=0)
    jobs = [j for s in summary["scenes"] for j in s["jobs"]]
    # 2 scenes x (4 renderers x 3 modes + Blender's shared VDB export and mesh export); no df3
    # (both have functions).
    if len(summary["scenes"]) != 2 or len(jobs) != 28:
        fail(f"{len(summary['scenes'])} scenes and {len(jobs)} jobs; expected 2 and 28")
    bad = [j for j in jobs if j["status"] != "done"]
    if bad:
        fail(f"jobs not done: {bad}")
    for s in summary["scenes"]:
        if not s["expectations"]:
            fail(f"{s['id']} has no expectations to check")
        pairs = {(c["a"], c["b"]) for c in s["comparisons"]}
        if pairs != {("asperity", "povray"), ("asperity", "blender"), ("asperity", "blender-mesh"),
                     ("povray", "blender")}:
            fail(f"{s['id']}: compared {pairs}")
    if failed_expectations(summary):
        fail(f"expectations failed: {failed_expectations(summary)}")
    # Re-running with nothing changed reuses every job and gives the same numbers.
    _, again = harness(out, scenes, expect_status=0)
    statuses = {j["status"] for s in again["scenes"] for j in s["jobs"]}
    if statuses != {"reused"}:
        fail(f"second run: statuses {statuses}, expected only 'reused'")
    if [s["comparisons"] for s in again["scenes"]] != [s["comparisons"] for s in summary["scenes"]]:
        fail("a reused run measured different numbers")
    shot = os.path.join(work, "report.png")
    subprocess.run([os.path.join(source, "scripts", "screenshot-report.sh"), os.path.join(out, "index.html"), shot],
                   check=True, timeout=120)
    if os.path.getsize(shot) < 20000:  # a blank page is a few kB; the report with its images far more
        fail("the screenshot looks empty")

elif case in ("mirror", "halfvoxel", "meshvoxel"):
    renderer = {"mirror": "povray", "halfvoxel": "blender", "meshvoxel": "blender-mesh"}[case]
    fault = {"mirror": "povray:mirror-camera", "halfvoxel": "blender:half-voxel",
             "meshvoxel": "blender-mesh:half-voxel"}[case]
    out = fresh(case)
    # The same scene without the fault passes (so the failure below is the fault's doing)...
    harness(out, ball, "--renderers", "asperity", renderer, "--modes", "normal", "depth", expect_status=0)
    # ...and with it, the harness reports a failing expectation and exits 1.
    _, summary = harness(out, ball, "--renderers", "asperity", renderer, "--modes", "normal", "depth", "--fault", fault,
                         expect_status=1)
    failures = [e for _, e in failed_expectations(summary) if e["renderer"] == renderer and e["measured"]]
    if not failures:
        fail(f"the broken {renderer} export passed every expectation")
    print("caught:", [(e["metric"], e["op"], e["value"], e["measured_value"]) for e in failures])

elif case == "mutations":
    # The scenes whose Blender bars guard fine detail (noise or a fractal system); their
    # bars were measured at the harness's default size, so no --size here.
    rough = re.compile(r"(fbm|noise|cellular|bark)\(|^\[ifs\.", re.M)
    bundled = sorted(os.path.join(source, "scenes", f) for f in os.listdir(os.path.join(source, "scenes"))
                     if f.endswith(".toml"))
    # (a scene compared only as a volume is harness.volume's to mutate)
    volume_only = re.compile(r'^modes = \["volume"\]', re.M)
    chosen = [f for f in bundled if rough.search(open(f).read()) and "[expect.blender]" in open(f).read()
              and not volume_only.search(open(f).read())]
    if len(chosen) < 8:  # ten on 2026-12-17: the selection itself must not quietly shrink
        fail(f"only {len(chosen)} rough or fractal scenes with Blender expectations: {chosen}")
    caught_by_each_scene("mutations", chosen, "blender", "blender:half-voxel")
    # The same for asperity's mesh in Blender, on the noise scenes (meshing the fractals at
    # the harness's cell takes minutes until region pruning, #24; the main job runs them).
    noisy = [f for f in chosen if not re.search(r"^\[ifs\.", open(f).read(), re.M)]
    # (The normal mode alone catches each: coverage and normals, 2026-12-17; Volume to Mesh
    # needs depth too, figure6 breaks only its depth bar.)
    caught_by_each_scene("mutations-mesh", noisy, "blender-mesh", "blender-mesh:half-voxel", modes=("normal",))

elif case == "volume":
    cloud = os.path.join(source, "tests", "harness", "volume", "cloud.toml")
    common = ["--modes", "volume", "--renderers", "asperity", "povray", "blender",
              "--media-samples", "32", "--volume-samples", "32"]  # as the scene's bars were measured
    out = fresh("volume")
    _, summary = harness(out, cloud, *common, expect_status=0, size=["--size", "32"])
    jobs = summary["scenes"][0]["jobs"]
    if len(jobs) != 4 or any(j["status"] != "done" for j in jobs):  # 3 renders + the VDB export
        fail(f"volume jobs: {jobs}")
    if len(summary["scenes"][0]["expectations"]) < 5:
        fail("the cloud's volume expectations were not all checked")
    for renderer in ("povray", "blender"):
        for fault in ("density-x2", "density-seed"):  # twice as dense; another noise seed
            _, broken = harness(out, cloud, *common, "--fault", f"{renderer}:{fault}", expect_status=1,
                                size=["--size", "32"])
            caught = [e for _, e in failed_expectations(broken) if e["renderer"] == renderer and e["measured"]]
            if not caught:
                fail(f"{fault} in {renderer}'s export passed every expectation")
            print(f"{renderer} {fault} caught:", [(e["metric"], e["measured_value"]) for e in caught])

elif case == "empty":
    out = fresh("empty")
    os.makedirs(out, exist_ok=True)
    away = os.path.join(work, "ball-looking-away.toml")
    with open(ball) as f:
        text = f.read()
    turned = text.replace("look_at = [0, 0, 0]", "look_at = [0, 0.3, 7]")  # behind the eye
    if turned == text:
        fail("the ball scene's camera line changed; update this test")
    with open(away, "w") as f:
        f.write(turned)
    _, summary = harness(out, away, "--renderers", "asperity", "povray", "--modes", "normal", "depth",
                         expect_status=1)
    failed = {e["metric"] for _, e in failed_expectations(summary)}
    # asperity covers nothing; IoU of two empty images is 0; normal and depth errors have no pixel.
    for metric in ("covered_percent", "coverage_iou", "normal_mean_degrees", "depth_rel_mean"):
        if metric not in failed:
            fail(f"{metric} held on two empty images; failed: {sorted(failed)}")
    print("caught:", sorted(failed))

elif case == "missing":
    out = fresh("missing")
    empty = os.path.join(work, "empty-path")
    os.makedirs(empty, exist_ok=True)
    cmd = [asperity, "harness", ball, "-o", out, *SIZE, "--modes", "normal"]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=300, env={**os.environ, "PATH": empty})
    summary = json.load(open(os.path.join(out, "summary.json")))
    jobs = {(j["renderer"], j["mode"]): j for j in summary["scenes"][0]["jobs"]}
    if p.returncode != 1:
        fail(f"exit status {p.returncode} with the renderers missing")
    if jobs[("asperity", "normal")]["status"] != "done":
        fail("asperity's own job did not run on")
    for key in (("povray", "normal"), ("blender", "normal"), ("blender-mesh", "normal")):
        if jobs[key]["status"] != "failed" or "not installed" not in jobs[key]["failure"]:
            fail(f"{key}: {jobs[key]['status']}: {jobs[key]['failure']}")
    if "POV-Ray missing" not in open(os.path.join(out, "index.html")).read():
        fail("the report does not say POV-Ray is missing")

elif case == "kill":
    out = fresh("kill")
    harness(out, ball, "--renderers", "asperity", "povray", "--modes", "normal", expect_status=0)
    image = os.path.join(out, "scenes", "ball", "povray-normal", "image.exr")
    before = {p: read(p) for p in (image, os.path.join(out, "scenes", "ball", "asperity-normal", "image.exr"))}
    # 1. POV-Ray killed mid-job: that job fails with the signal, its earlier image is intact.
    cmd = [asperity, "harness", ball, "-o", out, *SIZE, "--renderers", "asperity", "povray", "--modes", "normal",
           "--rerun", "-j", "1"]
    h = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    killed = False
    deadline = time.time() + 60
    while time.time() < deadline and not killed:
        for pid in povray_rendering():
            os.kill(int(pid), signal.SIGKILL)
            killed = True
        time.sleep(0.02)
    stdout, stderr = h.communicate(timeout=300)
    if not killed:
        fail("POV-Ray never started")
    if h.returncode != 1 or "POV-Ray failed (signal 9)" not in stdout + stderr:
        fail(f"after POV-Ray was killed the harness exited {h.returncode}:\n{stdout}\n{stderr}")
    if read(image) != before[image]:
        fail(f"{image} changed although its job did not finish")
    # 2. The harness itself interrupted (SIGINT, as Ctrl-C) while POV-Ray runs: it kills the
    # renderer, keeps the previous result for the unfinished job, and says it was interrupted.
    # On a scene POV-Ray needs 20-40 s for (a few at 16 px, the earlier result): a POV-Ray
    # left running would still run when the 5 s below are up.
    slow_image = os.path.join(out, "scenes", "rough-ball", "povray-normal", "image.exr")
    slow_run = [asperity, "harness", slow, "-o", out, "--renderers", "povray", "--modes", "normal", "-j", "1"]
    p = subprocess.run(slow_run + ["--size", "16"], capture_output=True, text=True, timeout=300)
    if p.returncode != 0:
        fail(f"the slow scene at 16 px: harness exited {p.returncode}:\n{p.stdout}\n{p.stderr}")
    before = {path: read(path) for path in (*before, slow_image)}  # the asperity job ran again: keep its new image
    h = subprocess.Popen(slow_run + ["--size", "48"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 60
    while time.time() < deadline and not povray_rendering():
        time.sleep(0.02)
    h.send_signal(signal.SIGINT)
    stdout, stderr = h.communicate(timeout=120)
    if h.returncode != 1 or "interrupted" not in stderr:
        fail(f"after SIGINT the harness exited {h.returncode}:\n{stdout}\n{stderr}")
    # SIGKILL went to POV-Ray's process group; give the kernel a moment to take it down.
    deadline = time.time() + 5
    while povray_rendering():
        if time.time() > deadline:
            fail("POV-Ray still runs after the harness was interrupted")
        time.sleep(0.05)
    summary = json.load(open(os.path.join(out, "summary.json")))
    if not summary["interrupted"]:
        fail("summary.json does not say the run was interrupted")
    for p, data in before.items():
        if read(p) != data:
            fail(f"{p} changed by an interrupted run")
elif case == "options":
    # The global options reach the jobs: under `asperity --threads 1 harness` the asperity
    # job's own statistics say 1 thread, and without it as many as the machine has cores
    # (the key differs, so that run is not a reuse of the first).
    if (os.cpu_count() or 1) < 2:
        fail("this case needs a machine with 2 cores or more")
    out = fresh("options")
    for threads, expected in (["--threads", "1"], 1), ([], os.cpu_count()):
        cmd = [asperity, *threads, "harness", ball, "-o", out, *SIZE, "--renderers", "asperity", "--modes", "normal"]
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
        print("$", " ".join(cmd), "->", p.returncode)
        if p.returncode != 0:
            print(p.stderr[-3000:])
            fail("the harness failed")
        job = json.load(open(os.path.join(out, "summary.json")))["scenes"][0]["jobs"][0]
        if job["status"] != "done" or job["stats"]["threads"] != expected:
            fail(f"job {job['status']} on {job['stats'].get('threads')} threads; expected done on {expected}")

elif case == "sweep":
    # An animation sweep (t over three frames) through asperity and Blender: one section per
    # frame, metrics.tsv equal to the comparisons, a plot per metric, a video per mode with
    # one frame per point, the Blender exports as one VDB sequence that Blender imports as one
    # object over three frames; a second run reuses every job (each point has its own keys).
    grow = os.path.join(source, "tests", "harness", "sweeps", "growing-ball.toml")
    out = fresh("sweep")
    common = [grow, "--renderers", "asperity", "blender", "--modes", "normal", "--size", "32"]
    _, summary = harness(out, *common, expect_status=0, size=[])
    ids = [sc["id"] for sc in summary["scenes"]]
    if ids != ["growing-ball/t=0", "growing-ball/t=0.5", "growing-ball/t=1"]:
        fail(f"sections {ids}")
    (sweep,) = summary["sweeps"]
    if sweep["parameters"] != ["t"] or not sweep["animation"] or len(sweep["points"]) != 3:
        fail(f"sweep {sweep}")
    folder = os.path.join(out, "sweeps", "growing-ball")
    rows = [line.rstrip("\n").split("\t") for line in open(os.path.join(folder, "metrics.tsv"))]
    header, rows = rows[0], rows[1:]
    column = header.index("coverage_iou:asperity-blender")
    for row, scene in zip(rows, summary["scenes"]):
        (pair,) = [c for c in scene["comparisons"] if c["b"] == "blender"]
        if float(row[column]) != pair["metrics"]["coverage_iou"]:
            fail(f"metrics.tsv says {row[column]}, the comparison {pair['metrics']['coverage_iou']}")
    covered = [float(r[header.index("covered_percent_a:asperity-blender")]) for r in rows]
    if not covered[0] < covered[1] < covered[2]:
        fail(f"the ball does not grow over the frames: {covered}")
    plot = open(os.path.join(folder, "coverage_iou.svg")).read()
    if "<svg" not in plot or "coverage_iou: asperity vs each" not in plot or "Blender" not in plot:
        fail("coverage_iou.svg is not gnuplot's plot of the pair")
    page = open(os.path.join(out, "index.html")).read()
    if "sweeps/growing-ball/normal.webm" not in page or "sweeps/growing-ball/coverage_iou.svg" not in page:
        fail("the sweep's video or plot is not on the page")
    frames = subprocess.run(["ffprobe", "-v", "error", "-count_frames", "-select_streams", "v:0",
                             "-show_entries", "stream=codec_name,nb_read_frames", "-of", "csv=p=0",
                             os.path.join(folder, "normal.webm")], capture_output=True, text=True).stdout.strip()
    if frames != "vp9,3":
        fail(f"normal.webm: {frames!r}, expected 3 VP9 frames")
    sequence = sorted(os.listdir(os.path.join(folder, "vdb")))
    if sequence != ["growing-ball_0001.vdb", "growing-ball_0002.vdb", "growing-ball_0003.vdb"]:
        fail(f"VDB sequence {sequence}")
    probe = ("import bpy\n"
             f"bpy.ops.object.volume_import(filepath={os.path.join(folder, 'vdb', sequence[0])!r}, "
             f"directory={os.path.join(folder, 'vdb') + '/'!r}, files=[{{'name': n}} for n in {sequence!r}])\n"
             "v = bpy.context.active_object.data\n"
             "print('SEQUENCE', v.is_sequence, v.frame_duration)\n")
    b = subprocess.run(["blender", "-b", "--factory-startup", "--python-expr", probe],
                       capture_output=True, text=True, timeout=300)
    if "SEQUENCE True 3" not in b.stdout:
        fail("Blender did not import the VDBs as one 3-frame sequence:\n" + b.stdout[-2000:] + b.stderr[-2000:])
    _, again = harness(out, *common, expect_status=0, size=[])
    statuses = {j["status"] for sc in again["scenes"] for j in sc["jobs"]}
    if statuses != {"reused"}:
        fail(f"a second run did not reuse every job: {statuses}")

else:
    fail(f"unknown case {case}")
print("PASS", case)
