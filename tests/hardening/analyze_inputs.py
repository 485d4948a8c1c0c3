"""`selfcharge analyze` on inputs that are not what they say (docs/hardening.md,
group analyze_inputs): missing and unreadable files, impostor files,
truncated and corrupt videos, frame directories that mix sizes or bit
depths, options that are not finite. Each answer: exit 2, one line, and no
--out directory left behind."""
import os
import random
import shutil

from harness import check, expect_error, expect_ok, finish, nobody_out, synth, tmpdir, write

d = tmpdir()
out = os.path.join(d, "out")
W = [out]  # nothing may appear at --out
nout = nobody_out(d)
NW = [nout]

video = os.path.join(d, "v.avi")
synth(video)
data = open(video, "rb").read()

# --- files that are missing or cannot be read
expect_error("missing file", ["analyze", os.path.join(d, "nope.avi"), "--out", out], watch=W,
             words=["nope.avi", "does not exist"])
locked = os.path.join(d, "locked.avi")
shutil.copy(video, locked)
os.chmod(locked, 0o000)
expect_error("unreadable video (mode 000, run as nobody)", ["analyze", locked, "--out", nout], user="nobody",
             watch=NW, words=["locked.avi"])
frames = os.path.join(d, "frames")
synth(frames, fmt="png")
locked_dir = os.path.join(d, "locked_frames")
shutil.copytree(frames, locked_dir)
os.chmod(locked_dir, 0o000)
expect_error("unreadable frame directory (mode 000, run as nobody)",
             ["analyze", locked_dir, "--fps", "110", "--out", nout], user="nobody", watch=NW, words=["locked_frames"])
os.chmod(locked_dir, 0o755)
one = sorted(os.listdir(locked_dir))[5]
os.chmod(os.path.join(locked_dir, one), 0o000)
expect_error("one unreadable frame in a directory (run as nobody)",
             ["analyze", locked_dir, "--fps", "110", "--out", nout], user="nobody", watch=NW, words=[one])

# --- files that are not what their name says
png_frame = os.path.join(frames, sorted(os.listdir(frames))[0])
impostor = os.path.join(d, "picture.avi")
shutil.copy(png_frame, impostor)
expect_error("a PNG named .avi", ["analyze", impostor, "--out", out], watch=W, words=["picture.avi"])
text = write(os.path.join(d, "text.avi"), "this is not a video\n" * 200)
expect_error("a text file named .avi", ["analyze", text, "--out", out], watch=W, words=["text.avi"])
mp4 = write(os.path.join(d, "notes.mp4"), "# a text file\n" * 50)
expect_error("a text file named .mp4", ["analyze", mp4, "--out", out], watch=W, words=["notes.mp4"])
empty = write(os.path.join(d, "empty.avi"), "")
expect_error("a zero-length .avi", ["analyze", empty, "--out", out], watch=W, words=["empty.avi"])
text_dir = os.path.join(d, "text_frames")
os.mkdir(text_dir)
for i in range(30):
    write(os.path.join(text_dir, f"frame_{i:05d}.png"), "not a png\n")
expect_error("a directory of text files named .png", ["analyze", text_dir, "--fps", "110", "--out", out], watch=W,
             words=["frame_00000.png"])
zero_dir = os.path.join(d, "zero_frames")
shutil.copytree(frames, zero_dir)
write(os.path.join(zero_dir, sorted(os.listdir(zero_dir))[40]), "")
expect_error("a zero-length frame in a directory", ["analyze", zero_dir, "--fps", "110", "--out", out], watch=W,
             words=["frame_00040"])
empty_dir = os.path.join(d, "no_frames")
os.mkdir(empty_dir)
write(os.path.join(empty_dir, "readme.txt"), "no frames here\n")
expect_error("a directory without frames", ["analyze", empty_dir, "--fps", "110", "--out", out], watch=W,
             words=["no_frames"])
expect_error("a pattern that matches no file",
             ["analyze", os.path.join(frames, "img_%05d.png"), "--fps", "110", "--out", out], watch=W,
             words=["img_%05d.png"])

# --- truncated and corrupt videos
trunc = os.path.join(d, "trunc.avi")
open(trunc, "wb").write(data[: len(data) // 2])
expect_error("an MJPG AVI cut in the middle", ["analyze", trunc, "--out", out], watch=W,
             words=["trunc.avi", "--allow-truncated"])
r = expect_ok("the cut AVI with --allow-truncated", ["analyze", trunc, "--out", out, "--allow-truncated"])
shutil.rmtree(out, ignore_errors=True)
head = os.path.join(d, "head.avi")
open(head, "wb").write(data[:4096])
expect_error("an MJPG AVI cut inside its first frames", ["analyze", head, "--out", out], watch=W, words=["head.avi"])
# Overwrite the entropy-coded data of frames in the middle (past their JPEG
# headers): FFmpeg's MJPEG decoder reports an error on each of them.
corrupt = os.path.join(d, "corrupt.avi")
buf = bytearray(data)
chunks = []  # the frames' "00dc" chunks of the movi list (the idx1 index after it names them too)
index = buf.rfind(b"idx1")
pos = buf.find(b"00dc")
while 0 <= pos < index:
    chunks.append(pos)
    pos = buf.find(b"00dc", pos + 8)
rng = random.Random(7)
bad = chunks[len(chunks) // 2: len(chunks) // 2 + 5]
for c in bad:
    size = int.from_bytes(buf[c + 4:c + 8], "little")
    lo, hi = c + 8 + min(700, size // 2), c + 8 + size - 4
    for k in range(lo, hi):
        buf[k] = rng.randrange(256)
open(corrupt, "wb").write(bytes(buf))
expect_error("an MJPG AVI with 5 frames overwritten mid-stream", ["analyze", corrupt, "--out", out], watch=W,
             words=["corrupt.avi"])
zeroed = os.path.join(d, "zeroed.avi")
buf = bytearray(data)
mid = chunks[len(chunks) // 2]
buf[mid + 8: mid + 8 + 200000] = bytes(min(200000, len(buf) - mid - 8))
open(zeroed, "wb").write(bytes(buf))
expect_error("an MJPG AVI with its second half zeroed", ["analyze", zeroed, "--out", out], watch=W,
             words=["zeroed.avi"])

# --- frame directories that mix sizes or bit depths
mixed = os.path.join(d, "mixed_size")
shutil.copytree(frames, mixed)
big = os.path.join(d, "big")
synth(big, fmt="png", width=200, height=150)
name = sorted(os.listdir(mixed))[50]
shutil.copy(os.path.join(big, name), os.path.join(mixed, name))
expect_error("frame directory with one frame of another size", ["analyze", mixed, "--fps", "110", "--out", out],
             watch=W, words=["size"])
deep = os.path.join(d, "tiff16")
synth(deep, fmt="tiff16")
mixed_depth = os.path.join(d, "mixed_depth")
shutil.copytree(frames, mixed_depth)
t16 = sorted(f for f in os.listdir(deep) if f.endswith(".tif"))[60]
shutil.copy(os.path.join(deep, t16), os.path.join(mixed_depth, t16))
expect_error("frame directory mixing 8-bit PNG and 16-bit TIFF frames",
             ["analyze", mixed_depth, "--fps", "110", "--out", out], watch=W, words=["bit depth"])

# --- options that are not finite or not in range
for label, extra, word in [("--fps nan", ["--fps", "nan"], "--fps"), ("--fps inf", ["--fps", "inf"], "--fps"),
                           ("--window-s inf", ["--window-s", "inf"], "--window-s"),
                           ("--window-s -0.2", ["--window-s", "-0.2"], "--window-s"),
                           ("--t0-s inf", ["--t0-s", "inf"], "--t0-s"),
                           ("--px-per-mm nan", ["--px-per-mm", "nan"], "--px-per-mm"),
                           ("--level inf", ["--level", "inf"], "--level"),
                           ("--plate-row -3", ["--plate-row", "-3"], "--plate-row"),
                           ("--rotate 45", ["--rotate", "45"], "--rotate"),
                           ("--roi outside the frame", ["--roi", "100,0,200,50"], "--roi"),
                           ("--roi not four numbers", ["--roi", "1,2,3"], "--roi")]:
    expect_error("analyze " + label, ["analyze", video, "--out", out, *extra], watch=W, words=[word])

finish(d)
