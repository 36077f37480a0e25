#!/usr/bin/env python3
"""The harness's Slurm executor on a real one-node Slurm cluster started for the test
(scripts/slurm-local.sh: a fresh munge key, munged, slurmctld and slurmd on localhost).

A small sweep (three points, asperity and POV-Ray, normal and depth) runs through Slurm job
arrays; one task, POV-Ray's normal render of the slowest point, is cancelled with scancel while
it runs, and then the node is taken down under another running task (POV-Ray's depth render
of that point), which Slurm re-queues (the harness submits with --requeue). Checked: the
harness reports the cancelled job failed with Slurm's reason and exits 1 while every other
job finishes, the re-queued one included; the manifest and task records are written; a fresh run on the local
executor measures the same metrics; a local run in the Slurm run's folder reuses every job the
cluster finished (same cache keys) and runs only the cancelled one.

Usage: slurm_test.py ASPERITY SOURCE_DIR WORK_DIR
"""
import json
import os
import shutil
import subprocess
import sys
import time

asperity, source, work = sys.argv[1:4]
SCENE = os.path.join(source, "tests", "slurm", "rough-sweep.toml")
ARGS = ["--renderers", "asperity", "povray", "--modes", "normal", "depth", "--size", "40"]
VICTIM = ("rough-sweep/octaves=8", "povray", "normal")  # the slowest tasks: several seconds
DOWNED = ("rough-sweep/octaves=8", "povray", "depth")
NODE = subprocess.run(["hostname", "-s"], capture_output=True, text=True).stdout.strip()


def fail(message):
    print("FAIL:", message)
    sys.exit(1)


def summary(folder):
    with open(os.path.join(folder, "summary.json")) as f:
        return json.load(f)


def jobs_of(s):
    return {(sc["id"], j["renderer"], j["mode"]): j for sc in s["scenes"] for j in sc["jobs"]}


def metrics_of(s):
    return {(sc["id"], c["a"], c["b"]): c["metrics"] for sc in s["scenes"] for c in sc["comparisons"]}


if shutil.which("slurmctld") is None or shutil.which("munged") is None:
    fail("slurm-wlm and munge are not installed (scripts/install-deps.sh brings them)")
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
cluster = os.path.join(work, "cluster")
started = time.monotonic()
up = subprocess.run(["bash", os.path.join(source, "scripts", "slurm-local.sh"), "start", cluster],
                    capture_output=True, text=True)
if up.returncode != 0:
    fail("the cluster did not start: " + up.stderr)
env = dict(os.environ, SLURM_CONF=os.path.join(cluster, "slurm.conf"))
try:
    print(f"cluster up in {time.monotonic() - started:.1f} s")
    on_slurm = os.path.join(work, "on-slurm")
    run = subprocess.Popen([asperity, "harness", SCENE, "-o", on_slurm, "--executor", "slurm",
                            "--poll", "0.5", "--time", "5"] + ARGS,
                           env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    # Find a job's task in the manifest; wait until Slurm runs it.
    manifest = os.path.join(on_slurm, "slurm", "manifest.json")
    deadline = time.monotonic() + 120

    def task_of(job):
        folder = os.path.realpath(os.path.join(on_slurm, "scenes", job[0], f"{job[1]}-{job[2]}"))
        while time.monotonic() < deadline and run.poll() is None:
            try:
                with open(manifest) as f:
                    for j in json.load(f)["jobs"]:
                        if os.path.realpath(j["dir"]) == folder and "slurm" in j:
                            return f"{j['slurm']['array']}_{j['slurm']['task']}"
            except (OSError, ValueError):
                pass
            time.sleep(0.2)
        fail(f"{job} never appeared in the manifest")

    def wait_running(task):
        while time.monotonic() < deadline and run.poll() is None:
            state = subprocess.run(["squeue", "--noheader", "--jobs", task, "--format", "%T"], env=env,
                                   capture_output=True, text=True).stdout.strip()
            if state == "RUNNING":
                return
            time.sleep(0.1)
        fail(f"task {task} never ran")

    task = task_of(VICTIM)
    wait_running(task)
    subprocess.run(["scancel", task], env=env, check=True)
    # The node goes down under the other slow task: Slurm kills and re-queues it, and the node
    # returns by itself (ReturnToService=2). Slurm holds a re-queued task for two minutes;
    # the test lifts that hold (StartTime=now) to stay short.
    downed = task_of(DOWNED)
    wait_running(downed)
    subprocess.run(["scontrol", "update", f"nodename={NODE}", "state=down", "reason=asperity-test"],
                   env=env, check=True)
    for _ in range(100):
        shown = subprocess.run(["scontrol", "show", "job", "--oneliner", downed], env=env,
                               capture_output=True, text=True).stdout
        if "Restarts=1" in shown and "JobState=PENDING" in shown:
            break
        time.sleep(0.1)
    else:
        fail(f"Slurm did not re-queue {downed} when its node went down: {shown}")
    for _ in range(100):
        subprocess.run(["scontrol", "update", f"nodename={NODE}", "state=resume"], env=env,
                       capture_output=True)
        if "idle" in subprocess.run(["sinfo", "--noheader", "--format", "%T"], env=env,
                                    capture_output=True, text=True).stdout:
            break
        time.sleep(0.2)
    # (every pending task: any other task that was running went back to the queue too)
    pending = subprocess.run(["squeue", "--noheader", "--array", "--states", "PENDING", "--format", "%i"],
                             env=env, capture_output=True, text=True).stdout.split()
    if downed not in pending:
        fail(f"{downed} is not pending after its node went down: {pending}")
    for t in pending:  # (another may start meanwhile, and then refuses: only the downed one must not)
        subprocess.run(["scontrol", "update", f"jobid={t}", "StartTime=now"], env=env,
                       check=t == downed, capture_output=t != downed)
    out, _ = run.communicate(timeout=300)
    print(out)
    if run.returncode != 1:
        fail(f"the harness exited {run.returncode} with a cancelled task, not 1")
    s = summary(on_slurm)
    jobs = jobs_of(s)
    victim = jobs[VICTIM]
    if victim["status"] != "failed" or "cancelled in Slurm" not in victim["failure"] or task not in victim["failure"]:
        fail(f"the cancelled task is reported as {victim['status']}: {victim['failure']!r}")
    others = {k: j for k, j in jobs.items() if k != VICTIM}
    if len(others) != 11 or any(j["status"] != "done" for j in others.values()):
        fail("the other jobs did not all finish: " +
             str({k: j["status"] for k, j in others.items() if j["status"] != "done"}))
    with open(manifest) as f:
        recorded = json.load(f)["jobs"]
    if len(recorded) != 12 or any("slurm" not in j or not j["argv"] for j in recorded):
        fail("the manifest does not list every job with its argv and task")
    downed_dir = os.path.realpath(os.path.join(on_slurm, "scenes", DOWNED[0], f"{DOWNED[1]}-{DOWNED[2]}"))
    (downed_record,) = [j for j in recorded if os.path.realpath(j["dir"]) == downed_dir]
    if downed_record["slurm"]["restarts"] != 1 or downed_record["status"] != "done":
        fail(f"the task whose node went down: {downed_record}")
    victim_dir = os.path.realpath(os.path.join(on_slurm, "scenes", VICTIM[0], f"{VICTIM[1]}-{VICTIM[2]}"))
    for j in recorded:
        if not os.path.exists(os.path.join(j["dir"], "task.json")) and os.path.realpath(j["dir"]) != victim_dir:
            fail(f"{j['dir']} has no task record")

    # The local executor measures the same, from scratch.
    local = os.path.join(work, "local")
    r = subprocess.run([asperity, "harness", SCENE, "-o", local, "-q"] + ARGS, env=env,
                       capture_output=True, text=True)
    if r.returncode != 0:
        fail("the local run failed: " + r.stdout + r.stderr)
    slurm_metrics, local_metrics = metrics_of(s), metrics_of(summary(local))
    compared = 0
    for key, m in slurm_metrics.items():
        for name, value in m.items():
            if key[0] == VICTIM[0] and not name.startswith("depth_"):
                continue  # the cancelled job's mode (coverage comes from it when it ran)
            if local_metrics[key].get(name) != value:
                fail(f"{key} {name}: {value} on Slurm, {local_metrics[key].get(name)} locally")
            compared += 1
    if compared < 20:
        fail(f"only {compared} metrics compared")

    # The same keys on both executors: a local run in the Slurm run's folder reuses all it did.
    r = subprocess.run([asperity, "harness", SCENE, "-o", on_slurm, "-q"] + ARGS, env=env,
                       capture_output=True, text=True)
    if r.returncode != 0:
        fail("the local run over the Slurm results failed: " + r.stdout + r.stderr)
    statuses = {k: j["status"] for k, j in jobs_of(summary(on_slurm)).items()}
    if statuses.pop(VICTIM) != "done" or set(statuses.values()) != {"reused"}:
        fail(f"the local run did not reuse the Slurm results: {statuses}")
finally:
    subprocess.run(["bash", os.path.join(source, "scripts", "slurm-local.sh"), "stop", cluster])
print(f"PASS in {time.monotonic() - started:.1f} s")
