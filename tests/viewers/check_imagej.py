"""ImageJ (Debian's imagej, run headless through its own Opener) opens
superpositions.tif as a time series: frame count, frame interval, pixel size
and the pixel data of a frame must match analysis.h5 and summary.json.
Usage: check_imagej.py ANALYZE_DIR PX_PER_MM"""
import json
import os
import subprocess
import sys

import h5py

d, px_per_mm = sys.argv[1], float(sys.argv[2])
here = os.path.dirname(os.path.abspath(__file__))
failures = []


def check(cond, msg):
    print(("ok   " if cond else "FAIL ") + msg)
    if not cond:
        failures.append(msg)


out = subprocess.run(["java", "-Djava.awt.headless=true", "-cp", "/usr/share/java/ij.jar",
                      os.path.join(here, "ImageJReadsStack.java"), os.path.join(d, "superpositions.tif")],
                     capture_output=True, text=True, timeout=300)
check(out.returncode == 0, f"ImageJ opened the stack ({out.stderr.strip()[-300:]})")
line = out.stdout.strip().splitlines()[-1] if out.stdout.strip() else ""
ij = dict(kv.split("=", 1) for kv in line.split())
with open(os.path.join(d, "summary.json")) as f:
    s = json.load(f)
with h5py.File(os.path.join(d, "analysis.h5"), "r") as f:
    images = f["superpositions/images"][()]
check(int(ij.get("frames", -1)) == s["superpositions"] == images.shape[0],
      f"frames {ij.get('frames')} = superpositions {s['superpositions']}")
check(int(ij["width"]) == images.shape[2] and int(ij["height"]) == images.shape[1], "image size")
check(abs(float(ij["interval"]) - s["window_s"]) < 1e-12, f"frame interval {ij['interval']} s = window_s")
check(ij["unit"] == "mm" and abs(float(ij["pixel"]) - 1 / px_per_mm) < 1e-6,
      f"pixel size {ij['pixel']} {ij['unit']} = 1/px_per_mm")
check(abs(float(ij["mean3"]) - float(images[2].mean())) < 1e-3 * float(images[2].mean()),
      f"frame 3 mean {ij['mean3']} = analysis.h5 {images[2].mean():.6g}")
print("FAILED" if failures else "all ImageJ checks passed")
sys.exit(1 if failures else 0)
