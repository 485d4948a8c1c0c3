"""The figure writer shared by the plot scripts: a gnuplot script saved beside
the PNG (NAME.gp, so the figure can be restyled and redrawn), the PNG rendered
under a temporary name and renamed when complete."""
import os
import subprocess
import tempfile


def parse_size(text, fail):
    """(width, height) from 'W,H' in pixels; fail(msg) otherwise."""
    try:
        w, h = (int(v) for v in text.split(","))
        assert w > 0 and h > 0
    except (ValueError, AssertionError):
        fail("--size must be WIDTH,HEIGHT in pixels (got %r)" % text)
    return w, h


def write(body, out, size, fail):
    """Renders the gnuplot commands `body` into the PNG `out` (size (w, h)).
    fail(msg) for an output directory that does not exist; fail(msg, 1) when
    gnuplot fails. Returns the absolute path written."""
    out = os.path.abspath(out)
    if not os.path.isdir(os.path.dirname(out)):
        fail("--out: the directory %s does not exist" % os.path.dirname(out))
    head = "set terminal pngcairo size %d,%d enhanced font 'DejaVu Sans,11'\n" % size
    with open(os.path.splitext(out)[0] + ".gp", "w") as f:
        f.write(head + "set output '%s'\n" % os.path.basename(out) + body)
    fd, tmp = tempfile.mkstemp(suffix=".png", dir=os.path.dirname(out))
    os.close(fd)
    try:
        p = subprocess.run(["gnuplot"], input=head + "set output '%s'\n" % tmp + body + "unset output\n",
                           text=True, capture_output=True)
        if p.returncode != 0 or os.path.getsize(tmp) == 0:
            fail("gnuplot failed: " + (p.stderr.strip().splitlines() or ["no output"])[-1], 1)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes it 0600
        os.replace(tmp, out)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return out
