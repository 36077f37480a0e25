#!/usr/bin/env python3
"""A command interrupted mid-way, with the real POV-Ray and Blender:

    interrupt_test.py ASPERITY SOURCE_DIR WORK_DIR CASE

Each case first makes an output at a tiny size, then runs the same command at a size that
takes far longer and interrupts it while it works. The earlier image must be left byte for
byte, no renderer may outlive the command, and (but after SIGKILL, which nothing can
catch) no temporary file may be left in the folder; what SIGKILL leaves, the next run of
the command removes.

CASE is one of:
  render-int    asperity's own render, SIGINT: exit status 130
  povray-int    export pov --render, SIGINT while POV-Ray runs: 130
  povray-term   the same with SIGTERM (what the harness sends at a time-out): 143
  povray-kill   the same with SIGKILL: POV-Ray dies with it (PR_SET_PDEATHSIG); the next run
                removes the temporaries left
  blender-int   export blender --render, SIGINT while Blender runs: 130
"""
import os
import shutil
import signal
import subprocess
import sys
import time

asperity, source, work, case = sys.argv[1:5]
# POV-Ray takes about 0.2 s for it at 16², tens of seconds at 512²; asperity's tracer ~15 s
# at 2048²: every interrupted run below is stopped long before it could finish.
slow_scene = os.path.join(source, "scenes", "figure3-sphere-tracing.toml")
ball = os.path.join(source, "tests", "harness", "scenes", "ball.toml")


def fail(message):
    print("FAIL:", message)
    sys.exit(1)


def run(args):
    p = subprocess.run([asperity, *args], capture_output=True, text=True, timeout=300)
    print("$ asperity", " ".join(args), "->", p.returncode)
    if p.returncode != 0:
        fail(p.stdout + p.stderr)


def snapshot(folder):
    return {name: open(os.path.join(folder, name), "rb").read() for name in sorted(os.listdir(folder))}


def running(pattern):
    """Processes whose command line matches PATTERN; or, for ("povray", FOLDER), the POV-Ray
    processes working in FOLDER (asperity runs POV-Ray there with names of its own)."""
    if isinstance(pattern, tuple):
        return povray_in(pattern[1])
    return subprocess.run(["pgrep", "-f", pattern], capture_output=True, text=True).stdout.split()


def povray_in(folder):
    pids = subprocess.run(["pgrep", "-f", "^povray [+]I[.]asperity-povray-"], capture_output=True,
                          text=True).stdout.split()
    found = []
    for pid in pids:
        try:
            if os.path.realpath(f"/proc/{pid}/cwd") == os.path.realpath(folder):
                found.append(pid)
        except OSError:
            pass  # ended meanwhile
    return found


def catches_sigint(pid):
    """Whether the process has its SIGINT handler installed (SigCgt in /proc: a bit a signal)."""
    for line in open(f"/proc/{pid}/status"):
        if line.startswith("SigCgt:"):
            return int(line.split()[1], 16) >> (signal.SIGINT - 1) & 1
    return False


def interrupt(args, sig, renderer=None):
    """Starts asperity ARGS, sends SIG once it is at work (its handlers installed and, if
    given, RENDERER, a pgrep pattern, running), and returns its exit status and stderr."""
    p = subprocess.Popen([asperity, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    print("$ asperity", " ".join(args), "<-", signal.Signals(sig).name)
    deadline = time.time() + 60
    while not catches_sigint(p.pid) or (renderer and not running(renderer)):
        if time.time() > deadline or p.poll() is not None:
            fail(f"{renderer or 'the command'} never got to work")
        time.sleep(0.02)
    if p.poll() is not None:
        fail("the command ended before it could be interrupted")
    p.send_signal(sig)
    _, stderr = p.communicate(timeout=60)
    print(stderr)
    return p.returncode, stderr


def check(folder, before, status, expected_status, stderr, renderer=None, leftovers_allowed=False):
    if status != expected_status:
        fail(f"exit status {status}, expected {expected_status}")
    if expected_status != -signal.SIGKILL and "interrupted" not in stderr:
        fail("the command did not say it was interrupted")
    if renderer:
        # kill_running_processes() waits for the renderer; after SIGKILL the kernel's death
        # signal needs a moment.
        deadline = time.time() + 5
        while running(renderer):
            if time.time() > deadline:
                fail(f"{renderer} still runs after the command was interrupted")
            time.sleep(0.05)
    after = snapshot(folder)
    for name, data in before.items():
        if name.endswith((".png", ".exr")) and after.get(name) != data:
            fail(f"{name} was changed by the interrupted run")
    extra = [n for n in after if n not in before]
    if extra and not leftovers_allowed:
        fail(f"left behind: {extra}")
    print("left behind (allowed after SIGKILL):" if extra else "nothing left behind", extra or "")


folder = os.path.join(work, case)
shutil.rmtree(folder, ignore_errors=True)
os.makedirs(folder)
signals = {"int": signal.SIGINT, "term": signal.SIGTERM, "kill": signal.SIGKILL}
sig = signals[case.split("-")[1]]
expected = -sig if sig == signal.SIGKILL else 128 + sig
if case == "render-int":
    image = os.path.join(folder, "figure3.exr")
    run(["render", slow_scene, "-o", image, "--size", "16", "16", "-q"])
    before = snapshot(folder)
    status, stderr = interrupt(["render", slow_scene, "-o", image, "--size", "2048", "2048", "-q"], sig)
    check(folder, before, status, expected, stderr)
elif case.startswith("povray-"):
    export = ["export", "pov", slow_scene, "-o", folder, "--render", "--size"]
    run(export + ["16", "16"])
    before = snapshot(folder)
    povray = ("povray", folder)
    status, stderr = interrupt(export + ["512", "512"], sig, povray)
    check(folder, before, status, expected, stderr, povray, leftovers_allowed=sig == signal.SIGKILL)
    if sig == signal.SIGKILL:
        # What the killed run left behind goes with the next run's write of the same files.
        run(export + ["16", "16"])
        if sorted(os.listdir(folder)) != sorted(before):
            fail(f"the next run left {sorted(set(os.listdir(folder)) - set(before))}")
elif case == "blender-int":
    export = ["export", "blender", ball, "-o", folder, "--render", "--size"]
    run(export + ["16", "16"])
    before = snapshot(folder)
    blender = "^blender .*--python " + folder + "/"
    status, stderr = interrupt(export + ["64", "64", "--vdb", os.path.join(folder, "ball.vdb")], sig, blender)
    check(folder, before, status, expected, stderr, blender)
else:
    fail(f"unknown case {case}")
print("PASS", case)
