"""scripts/plot_fig2a.py on two tiny charging runs at different (chi_e, eta):
the PNG exists at the requested size, both runs' line colours are drawn
(decoded with zlib by the PNG format, not by the plotting tool), the gnuplot
script is saved beside it with both labels, and bad input exits 2 with one
line."""
import os
import shutil
import struct
import subprocess
import tempfile
import zlib

from script_checks import check, finish, refused  # tests/dem/script_checks.py

BIN = os.environ["SELFCHARGE_BIN"]
SCRIPT = os.environ["FIG2A_SCRIPT"]


def png_pixels(path):
    """(width, height, rows of RGB tuples) of an 8-bit RGB/RGBA PNG (PNG spec, section 9 filters)."""
    with open(path, "rb") as f:
        data = f.read()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
    pos, idat, w = 8, b"", None
    while pos < len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        if kind == b"IHDR":
            w, h, depth, ctype = struct.unpack(">IIBB", body[:10])
            assert depth == 8 and ctype in (2, 6), "expected 8-bit RGB(A)"
            bpp = 3 if ctype == 2 else 4
        elif kind == b"IDAT":
            idat += body
        pos += 12 + n
    raw = zlib.decompress(idat)
    stride = w * bpp
    rows, prev = [], bytearray(stride)
    for y in range(h):
        ft = raw[y * (stride + 1)]
        line = bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for x in range(stride):
            a = line[x - bpp] if x >= bpp else 0
            b = prev[x]
            c = prev[x - bpp] if x >= bpp else 0
            if ft == 1:
                line[x] = (line[x] + a) & 255
            elif ft == 2:
                line[x] = (line[x] + b) & 255
            elif ft == 3:
                line[x] = (line[x] + (a + b) // 2) & 255
            elif ft == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[x] = (line[x] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append([tuple(line[i:i + 3]) for i in range(0, stride, bpp)])
        prev = line
    return w, h, rows


d = tempfile.mkdtemp(prefix="selfcharge_fig2a_")
try:
    runs = []
    for chi, eta in ((1.0, 1.0), (0.5, 0.5)):
        cfg = os.path.join(d, f"bed_{chi}_{eta}.toml")
        with open(cfg, "w") as f:
            f.write(f"[bed]\ngrains = 24\n[box]\nlx_m = 0.006\n[run]\nsettle_max_s = 0.01\nt_end_s = 0.04\n"
                    f"[charging]\nchi_e = {chi}\neta = {eta}\n[output]\nsnapshot_interval_s = 0.01\n")
        out = os.path.join(d, f"run_{chi}_{eta}")
        r = subprocess.run([BIN, "-q", "dem", "--config", cfg, "--out", out], capture_output=True, text=True)
        check(r.returncode == 0, f"dem run chi_e={chi} eta={eta} exits 0 ({r.stderr.strip()[-200:]})")
        runs.append(out)
    png = os.path.join(d, "fig2a.png")
    r = subprocess.run(["/usr/bin/python3", SCRIPT, *runs, "--out", png, "--size", "640,480"],
                       capture_output=True, text=True)
    check(r.returncode == 0, f"plot_fig2a exits 0 ({r.stderr.strip()[-300:]})")
    check(os.path.isfile(png), "fig2a.png exists")
    if os.path.isfile(png):
        w, h, rows = png_pixels(png)
        check((w, h) == (640, 480), f"PNG is 640 x 480 (got {w} x {h})")
        counts = {}
        for row in rows:
            for p in row:
                counts[p] = counts.get(p, 0) + 1
        blue, red = (0x1F, 0x77, 0xB4), (0xD6, 0x27, 0x28)
        check(counts.get(blue, 0) > 50, f"first run's colour drawn ({counts.get(blue, 0)} px)")
        check(counts.get(red, 0) > 50, f"second run's colour drawn ({counts.get(red, 0)} px)")
        white = counts.get((255, 255, 255), 0)
        check(0 < white < w * h, "a background and something on it")
    gp = os.path.join(d, "fig2a.gp")
    text = open(gp).read() if os.path.isfile(gp) else ""
    check("chi_e = 1, eta = 1" in text and "chi_e = 0.5, eta = 0.5" in text, "fig2a.gp labels both runs by (chi_e, eta)")
    check(not [f for f in os.listdir(d) if f.startswith("tmp") and f.endswith(".png")], "no temporary PNG left")
    r = subprocess.run(["/usr/bin/python3", SCRIPT, d, "--out", os.path.join(d, "x.png")],
                       capture_output=True, text=True)
    refused(r, "a directory that is not a run")
    r = subprocess.run(["/usr/bin/python3", SCRIPT, *runs, "--out", os.path.join(d, "no", "x.png")],
                       capture_output=True, text=True)
    refused(r, "an output directory that does not exist", "does not exist")
finally:
    shutil.rmtree(d, ignore_errors=True)
finish()
