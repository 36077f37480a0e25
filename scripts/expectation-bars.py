#!/usr/bin/env python3
"""Prints [expect.*] blocks for a scene from a harness run's summary.json: for each renderer
against asperity, the worst figure over the scene's instances (every point of a sweep) with
the margins the bundled scenes use: a quarter of the shortfall in coverage IoU (at most
0.998), 25 % on the error metrics (rounded up to two digits), 2.5 dB on PSNR.

Usage: scripts/expectation-bars.py REPORT/summary.json SCENE-ID
(SCENE-ID: "figure5-ramiform", or a sweep's "blend-degree-study" for all its points)
"""
import json
import math
import sys

METRICS = ("coverage_iou", "normal_mean_degrees", "depth_rel_mean", "psnr")
HIGHER_IS_BETTER = ("coverage_iou", "psnr")

summary_path, scene = sys.argv[1:3]
summary = json.load(open(summary_path))
worst = {}
for s in summary["scenes"]:
    if s["id"] != scene and not s["id"].startswith(scene + "/"):
        continue
    for c in s["comparisons"]:
        if c["a"] != "asperity":
            continue
        for m in METRICS:
            if m not in c["metrics"]:
                continue
            value, key = c["metrics"][m], (c["b"], m)
            better = min if m in HIGHER_IS_BETTER else max
            worst[key] = better(worst.get(key, (value, s["id"])), (value, s["id"]))
if not worst:
    sys.exit(f"no comparisons of {scene!r} in {summary_path}")


def up_two_digits(x):
    e = math.floor(math.log10(x)) - 1
    return math.ceil(x / 10**e) * 10**e


for renderer in ("povray", "blender", "blender-mesh"):
    rows = [(m, worst[(renderer, m)]) for m in METRICS if (renderer, m) in worst]
    if not rows:
        continue
    print(f"[expect.{renderer}]")
    for m, (v, where) in rows:
        point = where[len(scene) + 1:] or "measured"
        if m == "coverage_iou":
            bar = min(0.998, math.floor((v - (1 - v) / 4) * 10000) / 10000)
            print(f'coverage_iou = ">= {bar:g}"  # {point}: {v:.5f}')
        elif m == "psnr":
            print(f'psnr = ">= {round(v - 2.5)}"  # dB; {point}: {v:.1f}')
        else:
            print(f'{m} = "<= {float("%.2g" % up_two_digits(v * 1.25)):g}"  # {point}: {v:.3g}')
