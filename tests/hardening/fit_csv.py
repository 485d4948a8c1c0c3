"""`selfcharge fit` on CSV tables that are not clean (docs/hardening.md, group
fit_csv): missing, unreadable, empty and impostor files, NaN/Inf cells,
empty and duplicate columns, unsorted and duplicate times. Refusals: exit
2, one line naming the file. Unsorted times are accepted (the fit is
defined on the set of points); the reference for that row is the fit of
the same rows sorted by hand."""
import json
import math
import os
import random

from harness import check, expect_error, expect_ok, finish, run, tmpdir, write

d = tmpdir()
T = [0.1 + 0.2 * i for i in range(20)]
H = [1.0 + 2.0 * math.exp(-1.3 * t) + 0.01 * math.sin(7 * i) for i, t in enumerate(T)]
E = [0.01] * len(T)


def table(header, rows):
    return header + "\n" + "".join(",".join(str(v) for v in r) + "\n" for r in rows)


good = write(os.path.join(d, "good.csv"), table("t,h,h_stderr", zip(T, H, E)))
ref = json.loads(expect_ok("a clean table", ["fit", good, "--json"]).stdout)


def refuses(label, name, text, words=(), extra=()):
    p = write(os.path.join(d, name), text) if text is not None else os.path.join(d, name)
    expect_error("fit: " + label, ["fit", p, "--json", *extra], words=[os.path.basename(p), *words])


refuses("missing file", "nope.csv", None)
locked = write(os.path.join(d, "locked.csv"), open(good).read())
os.chmod(locked, 0o000)
expect_error("fit: unreadable file (mode 000, run as nobody)", ["fit", locked], user="nobody", words=["locked.csv"])
refuses("zero-length file", "empty.csv", "")
refuses("header only", "header.csv", "t,h,h_stderr\n", words=["4 points"])
refuses("a JSON file named .csv", "fit.csv", json.dumps({"t": T, "h": H}))
refuses("binary bytes", "binary.csv", "".join(chr(c) for c in range(1, 200)) * 5)
os.mkdir(os.path.join(d, "adir"))
refuses("a directory", "adir", None)
rows = list(zip(T, H, E))
for label, bad, word in [("NaN in h", "nan", "not finite"), ("Inf in h", "inf", "not finite"),
                         ("-Inf in h", "-inf", "not finite")]:
    r2 = [list(r) for r in rows]
    r2[7][1] = bad
    refuses(label, label.replace(" ", "_") + ".csv", table("t,h,h_stderr", r2), words=[word])
r2 = [list(r) for r in rows]
r2[3][0] = "nan"
refuses("NaN in t", "nan_t.csv", table("t,h,h_stderr", r2), words=["not finite"])
r2 = [list(r) for r in rows]
r2[5][2] = "inf"
refuses("Inf in h_stderr", "inf_err.csv", table("t,h,h_stderr", r2), words=["h_stderr"])
r2 = [list(r) for r in rows]
r2[4][1] = ""
refuses("an empty cell", "empty_cell.csv", table("t,h,h_stderr", r2), words=[":6:"])
refuses("an empty column (trailing comma in every line)", "empty_col.csv",
        table("t,h,h_stderr,", [list(r) + [""] for r in rows]), words=["column 4"])
refuses("an unnamed column", "unnamed.csv", table("t,,h_stderr", rows), words=["column 2"])
refuses("duplicate column names", "dup_col.csv", table("t,h,h", rows), words=["'h'"])
refuses("a missing column", "no_h.csv", table("t,height,h_stderr", rows), words=["'h'"])
refuses("rows of different lengths", "ragged.csv", table("t,h,h_stderr", rows[:5]) + "1.1,2.2\n", words=[":7:"])
dup = [list(r) for r in rows]
dup[6][0] = dup[5][0]
refuses("duplicate times", "dup_t.csv", table("t,h,h_stderr", dup), words=["--allow-duplicate-t"])
rep = rows + rows[3:5]
p = write(os.path.join(d, "replicates.csv"), table("t,h,h_stderr", rep))
expect_ok("fit: duplicate times with --allow-duplicate-t", ["fit", p, "--json", "--allow-duplicate-t"])
shuffled = rows[:]
random.Random(3).shuffle(shuffled)
p = write(os.path.join(d, "shuffled.csv"), table("t,h,h_stderr", shuffled))
r = expect_ok("fit: unsorted times", ["fit", p, "--json"])
j = json.loads(r.stdout) if r.returncode == 0 else {}
check(abs(j.get("a_per_s", 0) - ref["a_per_s"]) <= 1e-9 * ref["a_per_s"],
      f"fit: unsorted rows give the sorted table's a ({j.get('a_per_s')} vs {ref['a_per_s']})")
check(j.get("durbin_watson") == ref["durbin_watson"] or
      abs(j.get("durbin_watson", 0) - ref["durbin_watson"]) < 1e-9,
      "fit: Durbin-Watson of the unsorted table is taken in time order")
for label, extra, word in [("--loss-scale nan", ["--loss-scale", "nan"], "--loss-scale"),
                           ("--bootstrap-replicates 0", ["--bootstrap", "--bootstrap-replicates", "0"], "replicates"),
                           ("--a-start nan", ["--a-start", "nan"], "--a-start")]:
    expect_error("fit " + label, ["fit", good, *extra], words=[word])
finish(d)
