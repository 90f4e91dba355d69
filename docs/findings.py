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


def say(claim, values):
    lo, hi = min(values.values()), max(values.values())
    each = ", ".join(f"{s} {v:.2f}" for s, v in values.items())
    print(f"{claim}: {lo:.2f}-{hi:.2f} ({each})")


def ratio(claim, a, b, on=None, column="gpu_ms_median"):
    """The claim that `a` / `b` (their `column`) is the range printed, on the scenes `on`."""
    say(claim, {s: float(row(s, a)[column]) / float(row(s, b)[column]) for s in on or scenes})


ratio("walking K=16 (the default fallback, enlarged) / hybrid K=16 time",
      "aniso walk K=16 enlarged", "aniso hybrid K=16")
ratio("SSAA 4x4 / deferred walking K=16 time, on the real meshes",
      "ssaa 4x4 (quadratic)", "deferred walk K=16", real)
ratio("deferred Phong / forward Phong (linear) time", "deferred phong", "phong linear")
ratio("deferred hybrid K=16 / storage-stage hybrid K=16 time",
      "deferred hybrid K=16", "aniso hybrid K=16 storage")
ratio("hybrid auto T=0.04 / hybrid K=16 time", "aniso hybrid auto T=0.04", "aniso hybrid K=16")
ratio("hybrid auto T=0.04 shading evaluations / hybrid K=16's", "aniso hybrid auto T=0.04",
      "aniso hybrid K=16", column="shading_evaluations_per_covered_pixel")
ratio("hybrid auto T=0.04 RMSE / hybrid K=16's", "aniso hybrid auto T=0.04", "aniso hybrid K=16",
      column="rmse")
ratio("MSAA 4 walking K=16 / SSAA 2x2 time, on the real meshes",
      "msaa4 aniso walk K=16", "ssaa 2x2 (quadratic)", real)
ratio("deferred walk auto T=0.04 max 16 / deferred walk K=16 time",
      "deferred walk auto T=0.04 max 16", "deferred walk K=16")
ratio("deferred walk auto T=0.04 max 16 / SSAA 3x3 time",
      "deferred walk auto T=0.04 max 16", "ssaa 3x3 (quadratic)")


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
