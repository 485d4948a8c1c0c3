"""selfcharge from Python: the CLI's jobs as functions returning NumPy arrays
and xarray datasets (docs/python.md).

    import selfcharge
    r = selfcharge.analyze("video.avi", px_per_mm=30)      # no files unless out=...
    r.a, r.a_ci95, r.t, r.h, r.h_err, r.level, r.profiles, r.to_xarray()
    f = selfcharge.fit(t, h, h_err)
    d = selfcharge.dem("bed.toml", out="run1")              # or a config dict
    d.summary["rate_log10_per_s"], d.to_xarray()             # the dem.h5 time series

Every keyword argument is a CLI flag with the dashes as underscores
(--window-s -> window_s, --no-level-sensitivity -> no_level_sensitivity) and
the flag's default. Bad input raises SelfchargeInputError (a ValueError) with
the CLI's one-line message, a failure while running RuntimeError, Ctrl-C
KeyboardInterrupt (a DEM run or sweep stops at a checkpoint first, as on
SIGINT in the CLI; resume=True continues it). Long jobs release the GIL and
call progress(done, total, label, unit) now and then when it is given.
"""
import json as _json
import math as _math
import os as _os
import shutil as _shutil
import tempfile as _tempfile

import numpy as _np

from . import _selfcharge
from ._selfcharge import SelfchargeInputError

__all__ = [
    "SelfchargeInputError", "analyze", "fit", "turing", "dem", "sweep", "compare", "version",
    "interrupt", "AnalyzeResult", "FitResult", "TuringResult", "DemResult", "SweepResult",
    "CompareResult",
]


def version():
    """The CLI's --version text (project version, git revision, library versions)."""
    return _selfcharge.version()


def interrupt():
    """Stops the running job as SIGINT does (for a job run in another thread);
    that job raises KeyboardInterrupt, a DEM run after saving its checkpoint."""
    _selfcharge.interrupt()


def _open_h5(path, group=None, **kw):
    import xarray as xr

    with xr.open_dataset(path, engine="h5netcdf", group=group, **kw) as ds:
        return ds.load()


def _path(p):
    return None if p is None else _os.fspath(p)


# ---------------------------------------------------------------- results


class FitResult:
    """h(t) = h0 + h1 exp(-a t): the fit object of `selfcharge fit --json`
    (docs/contract.md) as attributes; `json` is the whole object."""

    def __init__(self, obj, residuals=None, report=""):
        self.json = obj
        self.residuals = _np.asarray(residuals if residuals is not None else [], dtype=float)
        self.report = report
        for k, v in obj.items():
            if isinstance(v, list) and v and all(isinstance(x, (int, float)) or x is None for x in v):
                v = _np.array([_math.nan if x is None else x for x in v], dtype=float)
            setattr(self, k, _math.nan if v is None else v)

    @property
    def a(self):
        return self.a_per_s

    def __repr__(self):
        return (f"FitResult(a_per_s={self.a_per_s!r}, a_ci95={list(self.a_ci95)!r}, "
                f"converged={self.converged!r})")


class AnalyzeResult:
    """The heights h(t) of a drop-tower video and their fit: `a`, `a_ci95`,
    `t`, `h`, `h_err`, `level`, `profiles` [superposition, height] over
    `profile_height`, `fit` (FitResult), `summary` (summary.json as a dict),
    `out` (the output directory, or None)."""

    def __init__(self, d, out):
        self.summary = _json.loads(d["summary"])
        self.fit = FitResult(_json.loads(d["fit"]), d["fit_residuals"])
        self.t, self.h, self.h_err = d["t"], d["h"], d["h_err"]
        self.profiles, self.profile_height = d["profiles"], d["profile_height"]
        self.unit = d["unit"]
        self.frames, self.superpositions = d["frames"], d["superpositions"]
        self.plate_row = d["plate_row"]
        self.level, self.level_mode = d["level"], d["level_mode"]
        self.fit_from = d["fit_from"]
        self.notes = list(d["notes"])
        self.out = out

    @property
    def a(self):
        return self.fit.a_per_s

    @property
    def a_stderr(self):
        return self.fit.a_stderr

    @property
    def a_ci95(self):
        return self.fit.a_ci95

    def to_xarray(self):
        """Heights and row profiles over t (s) and height (unit), the fit in attrs."""
        import xarray as xr

        attrs = {"a_per_s": self.a, "a_stderr": self.a_stderr, "a_ci95": list(self.a_ci95),
                 "level": self.level, "level_mode": self.level_mode, "plate_row": self.plate_row,
                 "unit": self.unit}
        return xr.Dataset(
            {"h": ("t", self.h, {"units": self.unit, "long_name": "bed height at the gray level"}),
             "h_err": ("t", self.h_err, {"units": self.unit, "long_name": "height uncertainty (1 sigma)"}),
             "profiles": (("t", "height"), self.profiles,
                          {"long_name": "row profile: mean over ROI columns (time x height)"})},
            coords={"t": ("t", self.t, {"units": "s", "long_name": "window mid-time"}),
                    "height": ("height", self.profile_height,
                               {"units": self.unit, "long_name": "height above the plate"})},
            attrs=attrs)

    def __repr__(self):
        return f"AnalyzeResult(a={self.a!r}, a_ci95={list(self.a_ci95)!r}, heights={len(self.h)}, unit={self.unit!r})"


class TuringResult:
    """One run of the reaction-diffusion model: `rate_fit_log10_per_unit`
    (the run's fitted rate, decades per model time unit; None when the run is
    too short), `rate_dispersion_ln_per_unit` (the prediction), `onset`,
    `summary`, `out`; to_xarray() opens turing.h5 (time, mean_abs_C, ...)."""

    def __init__(self, d, out):
        self.summary = _json.loads(d["summary"])
        self.rate_fit_log10_per_unit = d["rate_fit_log10_per_unit"]
        self.rate_dispersion_ln_per_unit = d["rate_dispersion_ln_per_unit"]
        self.onset = d["onset"]
        self.out = out

    def to_xarray(self, group=None):
        return _open_h5(_os.path.join(self.out, "turing.h5"), group)

    def rate_map(self):
        """rate_map.h5 (with map=True) as an xarray.Dataset over (A_minus_B, A)."""
        return _open_h5(_os.path.join(self.out, "rate_map.h5"))

    def __repr__(self):
        return (f"TuringResult(rate_fit_log10_per_unit={self.rate_fit_log10_per_unit!r}, onset={self.onset!r}, "
                f"out={self.out!r})")


class DemResult:
    """A DEM run: `finished` (False: stopped by max_steps, continue with
    resume=True), `step`, `time_s`, `summary` (summary.json, None unless
    finished), `out`; to_xarray() opens dem.h5's time series."""

    def __init__(self, d, out):
        self.finished, self.step, self.time_s = d["finished"], d["step"], d["time_s"]
        self.summary = _json.loads(d["summary"])
        self.out = out

    def __getattr__(self, key):  # summary keys as attributes: r.rate_log10_per_s
        s = self.__dict__.get("summary")
        if s and key in s:
            return s[key]
        raise AttributeError(key)

    def to_xarray(self, group="timeseries"):
        """dem.h5's /timeseries (over time_s) or another group of it."""
        return _open_h5(_os.path.join(self.out, "dem.h5"), group)

    def __repr__(self):
        rate = (self.summary or {}).get("rate_log10_per_s")
        return f"DemResult(finished={self.finished!r}, step={self.step!r}, rate_log10_per_s={rate!r}, out={self.out!r})"


class SweepResult:
    """A sweep: `points`, `points_done`, `computed`, `skipped`, `summary`,
    `out`; to_xarray() opens rate_map.h5 over its two axes."""

    def __init__(self, d, out):
        for k in ("points", "points_done", "computed", "skipped", "rank", "ranks", "merged"):
            setattr(self, k, d[k])
        self.summary = _json.loads(d["summary"])
        self.out = out

    def to_xarray(self):
        return _open_h5(_os.path.join(self.out, "rate_map.h5"), phony_dims="access")

    def __repr__(self):
        return f"SweepResult(points={self.points}, points_done={self.points_done}, out={self.out!r})"


class CompareResult:
    """A comparison: `summary` (summary.json), `measured`, `maps`, `out`
    (report.html, report.md)."""

    def __init__(self, d, out):
        self.summary = _json.loads(d["summary"])
        self.measured = self.summary.get("measured")
        self.maps = self.summary.get("maps")
        self.out = out

    def __repr__(self):
        return f"CompareResult(out={self.out!r})"


# ---------------------------------------------------------------- jobs


def analyze(input, *, out=None, force=False, fps=None, window_s=0.2, t0_s=0, rotate=0, flip="none",
            no_level_sensitivity=False, video_reader="auto", decode_threads=0, luma="expand",
            compress_cube=False, combine="mean", roi=None, plate_row=None, px_per_mm=0.0, level="auto",
            noise_k=3.0, allow_truncated=False, loss="squared", loss_scale=1.0, bootstrap=False,
            bootstrap_replicates=400, block_length=0, seed=1, quiet=False, progress=None):
    """`selfcharge analyze INPUT`: video (file, frame directory or printf
    pattern) -> superpositions -> row profiles -> h(t) -> fit of a.

    out=None computes in a temporary directory removed afterwards; out=DIR
    writes the CLI's files there. t0_s and level take "auto" or a number,
    roi "x,y,w,h" or a 4-sequence."""
    opts = dict(locals())
    for k in ("input", "progress"):
        opts.pop(k)
    tmp = None
    if out is None:
        tmp = _tempfile.mkdtemp(prefix="selfcharge_analyze_")
        opts["out"] = _os.path.join(tmp, "out")
    else:
        opts["out"] = _os.fspath(out)
    opts["t0_s"] = str(t0_s)
    opts["level"] = str(level)
    try:
        d = _selfcharge.analyze(_os.fspath(input), opts, progress)
    finally:
        if tmp:
            _shutil.rmtree(tmp, ignore_errors=True)
    return AnalyzeResult(d, _path(out))


def fit(t, h, h_err=None, *, no_weights=False, loss="squared", loss_scale=1.0, polish="ceres",
        bootstrap=False, bootstrap_replicates=400, block_length=0, seed=1, a_start=0.0,
        allow_duplicate_t=False, progress=None):
    """`selfcharge fit`: h(t) = h0 + h1 exp(-a t) on arrays (h_err: weights
    1/h_err^2 unless no_weights). Writes nothing; returns a FitResult."""
    opts = dict(locals())
    for k in ("t", "h", "h_err", "progress"):
        opts.pop(k)
    d = _selfcharge.fit(t, h, h_err, opts, progress)
    return FitResult(_json.loads(d["fit"]), d["residuals"], d["report"])


def turing(*, out, force=False, A=0.0005, B=0.0006, Dp=1e-05, Dc=4e-05, nx=20, ny=20, nz=10, dx="auto",
           cells_per_wavelength=8.0, transient_ratio=0.01, agreement_z=1.96, scan_A="auto", z_boundary="cell", solver="exact", dt=0.5, allow_unstable=False, t_end=100000.0, n_out=200,
           snapshots=None, seed=1, amplitude=0.025, fit_tol=0.02, fit_min_change=0.2, transient_A=2.25,
           transient_B=6.25, transient_t_end=3.0, map=False, map_A="0:0.001:11", map_AmB="-0.001:0:11",
           map_fit=False, map_t_end=0.0, quiet=False, progress=None):
    """`selfcharge turing --out DIR`: one run of the paper's Eq. 4 model, its
    growth rate, dispersion relation and transient, optionally the rate map
    (map=True; map_A, map_AmB "LO:HI:N" or (lo, hi, n)). dx takes "auto"
    or a number, scan_A "auto", "off" or LO:HI:N."""
    opts = dict(locals())
    opts.pop("progress")
    opts["dx"] = str(dx)
    opts["out"] = _os.fspath(out)
    if snapshots is None:
        opts.pop("snapshots")
    else:
        opts["snapshots"] = [float(x) for x in snapshots]
    d = _selfcharge.turing(opts, progress)
    return TuringResult(d, opts["out"])


def _toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if _math.isnan(v):
            return "nan"
        if _math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return _json.dumps(v)
    if isinstance(v, (list, tuple, _np.ndarray)):
        return "[" + ", ".join(_toml_value(x.item() if isinstance(x, _np.generic) else x) for x in v) + "]"
    if isinstance(v, _np.generic):
        return _toml_value(v.item())
    raise TypeError(f"config value {v!r} has no TOML form")


def _toml(d, prefix=""):
    """A config dict as TOML: scalars, tables (nested dicts) and arrays of tables (lists of dicts)."""
    lines, tables = [], []
    for k, v in d.items():
        if isinstance(v, dict):
            tables.append((k, v, False))
        elif isinstance(v, (list, tuple)) and v and all(isinstance(x, dict) for x in v):
            tables.append((k, v, True))
        else:
            lines.append(f"{k} = {_toml_value(v)}")
    out = "\n".join(lines) + ("\n" if lines else "")
    for k, v, many in tables:
        name = prefix + k
        if many:
            for item in v:
                out += f"\n[[{name}]]\n" + _toml(item, name + ".")
        else:
            out += f"\n[{name}]\n" + _toml(v, name + ".")
    return out


def dem(config, *, out, force=False, resume=False, threads=0, max_steps=0, quiet=False, progress=None):
    """`selfcharge dem --config FILE --out DIR`: one DEM run. `config` is a
    TOML path or a dict of the same tables ({"run": {"t_end_s": 0.1}, "bed":
    {...}, "grain": [{...}, ...]}). resume=True continues a stopped run
    (max_steps, Ctrl-C, a failure) from DIR/checkpoint.h5."""
    opts = dict(force=force, resume=resume, threads=threads, max_steps=max_steps, quiet=quiet,
                out=_os.fspath(out))
    if isinstance(config, dict):
        opts["config_text"] = _toml(config)
        config = "<dict>"
    d = _selfcharge.dem(_os.fspath(config), opts, progress)
    return DemResult(d, opts["out"])


def sweep(simulator, config, *, out, force=False, shard="0/1", max_points=0, point_max_steps=0,
          merge_only=False, threads=0, points_from=None, quiet=False, progress=None):
    """`selfcharge sweep turing|dem --config FILE --out DIR`: a rate map over
    (A, A - B) or (chi_e, eta), one job per point; a rerun skips finished
    points. Ctrl-C stops it, keeping the finished points (and the running DEM
    point's checkpoint). `points_from`: a sweep directory of the same config
    whose finished points are taken instead of run."""
    opts = dict(force=force, shard=str(shard), max_points=max_points, point_max_steps=point_max_steps,
                merge_only=merge_only, threads=threads, points_from=_path(points_from) or "", quiet=quiet,
                out=_os.fspath(out))
    d = _selfcharge.sweep(simulator, _os.fspath(config), opts, progress)
    return SweepResult(d, opts["out"])


def compare(measured, sim=None, *, out, force=False, exponent_n=2.0, turing_time_scale_s=None,
            time_scale_source="", calibrate_on=None, calibrate_correspondence="paper",
            turing_time_scale_from=None, z=1.96, quiet=False, progress=None):
    """`selfcharge compare --measured ... --sim ... --out DIR`. `measured`: an
    analyze directory or fit JSON, a list of them, "LABEL=PATH" strings or a
    {label: path} dict (the first is the primary); `sim`: one rate_map.h5 or
    a list (None: the paper-size DEM map shipped with selfcharge); `calibrate_on`: DEM rate maps or dem run directories (one or a
    list) to calibrate the Turing time scale on."""
    if isinstance(measured, dict):
        pairs = [(str(k), _os.fspath(v)) for k, v in measured.items()]
    else:
        if isinstance(measured, (str, _os.PathLike)):
            measured = [measured]
        pairs = []
        for m in measured:
            m = _os.fspath(m)
            label, eq, path = m.partition("=")
            pairs.append((label, path) if eq else ("", m))
    sims = [] if sim is None else [sim] if isinstance(sim, (str, _os.PathLike)) else list(sim)
    if calibrate_on is not None:
        calibrate_on = [calibrate_on] if isinstance(calibrate_on, (str, _os.PathLike)) else list(calibrate_on)
        calibrate_on = [_os.fspath(c) for c in calibrate_on]
    opts = dict(force=force, exponent_n=exponent_n, turing_time_scale_s=turing_time_scale_s,
                time_scale_source=time_scale_source, calibrate_on=calibrate_on,
                calibrate_correspondence=calibrate_correspondence,
                turing_time_scale_from=_path(turing_time_scale_from), z=z, quiet=quiet, out=_os.fspath(out))
    d = _selfcharge.compare(pairs, [_os.fspath(s) for s in sims], opts, progress)
    return CompareResult(d, opts["out"])
