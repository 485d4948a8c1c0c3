#!/usr/bin/python3
"""scipy.optimize.curve_fit on the datasets of fit_benchmark (speed and error).

Usage: scipy_curve_fit.py DATASETS.csv
DATASETS.csv has columns dataset,t,h,a_ref (a_ref repeated per row). Each
dataset is fitted with curve_fit from p0 = (1, 1, 1) (its default start, the
same fixed start the naive Ceres LM uses), covariance included (curve_fit
always returns it). Prints one JSON object: median time per fit in µs, and the
median / max relative error of a against the long-double reference, and the
fractions of fits within 1e-6 and 1e-3 of it.
"""
import json
import sys
import time
import warnings

import numpy as np
from scipy.optimize import curve_fit


def model(t, a, h0, h1):
    return h0 + h1 * np.exp(-a * t)


def main():
    raw = np.loadtxt(sys.argv[1], delimiter=",", skiprows=1)
    ids = np.unique(raw[:, 0]).astype(int)
    sets = [(raw[raw[:, 0] == i, 1], raw[raw[:, 0] == i, 2], raw[raw[:, 0] == i, 3][0]) for i in ids]
    errors, times = [], []
    warnings.simplefilter("ignore")
    for t, h, a_ref in sets:
        try:
            p, _ = curve_fit(model, t, h, p0=(1.0, 1.0, 1.0), maxfev=10000)
            errors.append(abs(p[0] - a_ref) / a_ref)
        except (RuntimeError, ValueError):
            errors.append(float("inf"))
    # Timing: several passes over all datasets, median of the per-fit times.
    for _ in range(5):
        for t, h, _ in sets:
            t0 = time.perf_counter()
            try:
                curve_fit(model, t, h, p0=(1.0, 1.0, 1.0), maxfev=10000)
            except (RuntimeError, ValueError):
                pass
            times.append(time.perf_counter() - t0)
    e = np.array(errors)
    print(json.dumps({
        "median_us": float(np.median(times) * 1e6),
        "median_rel_error": float(np.median(e)),
        "max_rel_error": float(np.max(e)),
        "success": float(np.mean(e < 1e-6)),
        "basin": float(np.mean(e < 1e-3)),
        "scipy": __import__("scipy").__version__,
    }))


if __name__ == "__main__":
    main()
