"""The checks of the plot-script tests: each prints ok/FAIL and is counted;
finish() exits 1 if any failed."""
import sys

failures = []


def check(cond, msg):
    print(("ok   " if cond else "FAIL ") + msg)
    if not cond:
        failures.append(msg)


def refused(r, what, needle="error"):
    """A subprocess result `r` that must be a refusal: exit 2, one line on stderr containing `needle`."""
    check(r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and needle in r.stderr,
          f"{what}: exit 2, one line ({r.returncode}: {r.stderr.strip()})")


def finish():
    if failures:
        print(f"{len(failures)} failure(s)")
        sys.exit(1)
    print("all ok")
