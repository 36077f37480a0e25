#!/usr/bin/env python3
"""The Python module's cost on 10⁶ points from numpy, beside the C++ it calls.

Times Field.values on the hypertexture scene's surface at 10⁶ uniform points of its bounds
(float32 from the batch evaluator, and exact doubles), median of 5, on every core; then runs
eval_bench's BM_MillionPoints (the same field and count in C++) and prints the ratios.
  PYTHONPATH=build/python python3 bench/python_bench.py [build]
"""
import json
import os
import statistics
import subprocess
import sys
import time

import numpy as np

import asperity

build = sys.argv[1] if len(sys.argv) > 1 else "build"
source = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
field = asperity.load(os.path.join(source, "scenes", "hypertexture-sphere.toml")).field("surface")
points = np.random.default_rng(1).uniform(-1.6, 1.6, (1_000_000, 3))


def median_ms(exact):
    times = []
    for _ in range(5):
        start = time.perf_counter()
        field.values(points, exact=exact)
        times.append((time.perf_counter() - start) * 1e3)
    return statistics.median(times)


python = {"float": median_ms(False), "exact": median_ms(True)}
run = subprocess.run([os.path.join(build, "bench", "eval_bench"), "--benchmark_filter=BM_MillionPoints",
                      "--benchmark_repetitions=5", "--benchmark_report_aggregates_only=true",
                      "--benchmark_format=json"], capture_output=True, text=True, check=True)
cpp = {}
for b in json.loads(run.stdout)["benchmarks"]:
    if b.get("aggregate_name") == "median":
        cpp[int(b["run_name"].split("/")[1])] = b["real_time"]
print("10^6 points, hypertexture-sphere surface, medians of 5 (ms)")
print(f"  C++ batch evaluator, 1 thread, SoA floats   {cpp[0]:8.1f}")
print(f"  C++ float_values, all cores                  {cpp[1]:8.1f}")
print(f"  Python values(exact=False), all cores        {python['float']:8.1f}  "
      f"({python['float'] / cpp[1]:.2f}x the C++ it calls, {python['float'] / cpp[0]:.2f}x the 1-thread batch)")
print(f"  C++ exact_values, all cores                  {cpp[2]:8.1f}")
print(f"  Python values(exact=True), all cores         {python['exact']:8.1f}  ({python['exact'] / cpp[2]:.2f}x)")
