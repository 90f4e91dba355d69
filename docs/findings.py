#!/usr/bin/env python3
"""The time ratios the first page (BENCHMARKS.md) and the README quote, read from a full run's
docs/tradeoff.csv and docs/motion.csv (`make bench`): run from the repository root after it,
`python3 docs/findings.py [DIR]`. Each line: the claim, the range over the scenes it is stated
on, and the values per scene."""
import csv
import sys

d = sys.argv[1] if len(sys.argv) > 1 else "docs"
rows = list(csv.DictReader(open(f"{d}/tradeoff.csv")))
motion = list(csv.DictReader(open(f"{d}/motion.csv")))
scenes = sorted({r["scene"] for r in rows})
real = [s for s in ("teapot", "bunny") if s in scenes]


def row(scene, method):
    for r in rows:
        if r["scene"] == scene and r["method"] == method:
            return r
    raise KeyError(f"{method} on {scene}")


def ms(scene, method):
    return float(row(scene, method)["gpu_ms_median"])


def say(claim, values):
    vals = {s: v for s, v in values.items()}
    lo, hi = min(vals.values()), max(vals.values())
    each = ", ".join(f"{s} {v:.2f}" for s, v in vals.items())
    print(f"{claim}: {lo:.2f}-{hi:.2f} ({each})")


say("walking K=16 (the default fallback, enlarged) / hybrid K=16 time",
    {s: ms(s, "aniso walk K=16 enlarged") / ms(s, "aniso hybrid K=16") for s in scenes})
say("SSAA 4x4 / deferred walking K=16 time, on the real meshes",
    {s: ms(s, "ssaa 4x4 (quadratic)") / ms(s, "deferred walk K=16") for s in real})
say("deferred Phong / forward Phong (linear) time",
    {s: ms(s, "deferred phong") / ms(s, "phong linear") for s in scenes})
say("deferred hybrid K=16 / storage-stage hybrid K=16 time",
    {s: ms(s, "deferred hybrid K=16") / ms(s, "aniso hybrid K=16 storage") for s in scenes})
say("hybrid auto T=0.04 / hybrid K=16 time",
    {s: ms(s, "aniso hybrid auto T=0.04") / ms(s, "aniso hybrid K=16") for s in scenes})
say("hybrid auto T=0.04 shading evaluations / hybrid K=16's",
    {s: float(row(s, "aniso hybrid auto T=0.04")["shading_evaluations_per_covered_pixel"])
     / float(row(s, "aniso hybrid K=16")["shading_evaluations_per_covered_pixel"]) for s in scenes})
say("hybrid auto T=0.04 RMSE / hybrid K=16's",
    {s: float(row(s, "aniso hybrid auto T=0.04")["rmse"])
     / float(row(s, "aniso hybrid K=16")["rmse"]) for s in scenes})
say("MSAA 4 walking K=16 / SSAA 2x2 time, on the real meshes",
    {s: ms(s, "msaa4 aniso walk K=16") / ms(s, "ssaa 2x2 (quadratic)") for s in real})
say("deferred walk auto T=0.04 max 16 / deferred walk K=16 time",
    {s: ms(s, "deferred walk auto T=0.04 max 16") / ms(s, "deferred walk K=16") for s in scenes})
say("deferred walk auto T=0.04 max 16 / SSAA 3x3 time",
    {s: ms(s, "deferred walk auto T=0.04 max 16") / ms(s, "ssaa 3x3 (quadratic)") for s in scenes})


def mms(scene, speed, method):
    for r in motion:
        if r["scene"] == scene and r["speed"] == speed and r["method"] == method:
            return float(r["gpu_ms_median"])
    raise KeyError(f"{method} {speed} on {scene}")


mscenes = sorted({r["scene"] for r in motion})
say("TAA over Phong / SSAA 2x2 time, still, on the real meshes",
    {s: mms(s, "still", "taa phong linear") / mms(s, "still", "ssaa 2x2 (quadratic)")
     for s in mscenes if s in real})
say("deferred walking K=16 / TAA over Phong time, still",
    {s: mms(s, "still", "deferred walk K=16") / mms(s, "still", "taa phong linear") for s in mscenes})
