"""Exact comparison of two HDF5 files with h5py: the same groups, datasets
and attributes, every dataset bit-equal (NaN equal to NaN in the same place).
Names in IGNORE (wall-clock quantities, which no two runs share) are skipped."""
import json
import re

import h5py
import numpy as np

# Fields no two runs share: wall-clock quantities (wall/elapsed times, speeds,
# dates, the host) and the command line (it names the output directory).
IGNORE = re.compile(r"(wall|elapsed|particle_steps_per_s|runtime_s|created|date|host|command_line)", re.I)


def _equal(a, b):
    if isinstance(a, str) or isinstance(b, str):
        return a == b
    a = np.asarray(a)
    b = np.asarray(b)
    if a.shape != b.shape or a.dtype != b.dtype:
        return False
    if a.dtype.kind in "fc":
        # Bit equality, NaN included: compare the raw bytes.
        return a.tobytes() == b.tobytes()
    if a.dtype.kind == "V" or a.dtype.names:
        return a.tobytes() == b.tobytes()
    return bool(np.array_equal(a, b))


# Keys of summary.json (also kept as a JSON attribute in some files) that no
# two runs share.
WALL_KEYS = ("wall", "elapsed", "particle_steps_per_s", "runtime", "created", "host", "threads",
             "command", "out_dir", "resumed")


def strip_wall(obj):
    """A parsed summary.json without its wall-clock keys."""
    if isinstance(obj, dict):
        return {k: strip_wall(v) for k, v in obj.items() if not any(w in k.lower() for w in WALL_KEYS)}
    if isinstance(obj, list):
        return [strip_wall(v) for v in obj]
    return obj


def _resolve(obj, v):
    """Object references (dimension scales' DIMENSION_LIST, REFERENCE_LIST)
    compare by the path they point to; two files never share the addresses."""
    if isinstance(v, bytes):
        v = v.decode("utf-8", "replace")
    if isinstance(v, str) and v.lstrip().startswith("{"):
        try:
            return json.dumps(strip_wall(json.loads(v)), sort_keys=True)
        except ValueError:
            return v
    a = np.asarray(v)
    if a.dtype.kind == "O" or a.dtype.names:
        def name(x):
            if isinstance(x, h5py.Reference):
                return obj.file[x].name if x else None
            if isinstance(x, np.ndarray):
                return [name(e) for e in x]
            if isinstance(x, (tuple, np.void)):
                return [name(e) for e in x]
            return x
        return repr([name(e) for e in a.ravel()])
    return v


def _attrs(obj):
    return {k: _resolve(obj, obj.attrs[k]) for k in obj.attrs if not IGNORE.search(k)}


def compare(path_a, path_b):
    """List of differences (empty: identical) and the number of datasets compared."""
    diffs = []
    count = [0]
    with h5py.File(path_a, "r") as fa, h5py.File(path_b, "r") as fb:
        def walk(ga, gb, where):
            ka = {k for k in ga.keys() if not IGNORE.search(k)}
            kb = {k for k in gb.keys() if not IGNORE.search(k)}
            if ka != kb:
                diffs.append(f"{where}: members differ: {sorted(ka ^ kb)}")
            aa, ab = _attrs(ga), _attrs(gb)
            if aa.keys() != ab.keys():
                diffs.append(f"{where}: attributes differ: {sorted(set(aa) ^ set(ab))}")
            for k in aa.keys() & ab.keys():
                if not _equal(aa[k], ab[k]):
                    diffs.append(f"{where}@{k}: attribute differs")
            for k in sorted(ka & kb):
                a, b = ga.get(k, getlink=True), gb.get(k, getlink=True)
                if type(a) != type(b):
                    diffs.append(f"{where}/{k}: link kinds differ")
                    continue
                if isinstance(a, h5py.SoftLink):
                    if a.path != b.path:
                        diffs.append(f"{where}/{k}: soft links differ")
                    continue
                oa, ob = ga[k], gb[k]
                if isinstance(oa, h5py.Group):
                    walk(oa, ob, f"{where}/{k}")
                else:
                    count[0] += 1
                    if not _equal(oa[()], ob[()]):
                        diffs.append(f"{where}/{k}: dataset differs")
                    aa, ab = _attrs(oa), _attrs(ob)
                    if aa.keys() != ab.keys() or any(not _equal(aa[n], ab[n]) for n in aa):
                        diffs.append(f"{where}/{k}: dataset attributes differ")
        walk(fa, fb, "")
    return diffs, count[0]
