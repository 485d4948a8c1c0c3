#!/usr/bin/python3
"""selfcharge DEM run -> LAMMPS data file (atom_style sphere) + dt.

Usage: checkpoint_to_lammps.py RUN_DIR OUT.data
RUN_DIR holds a `selfcharge dem` checkpoint.h5 (the grains' state) and a
finished dem.h5 of the same bed (radii, box, time step and kick speed: H5MD
particles/all/radius and box/edges, root attributes dt_s, kick_speed_m_s).
The Verlet skin is selfcharge's default, 0.3 mean radii ([neighbors]
skin_rel). Prints "dt_s skin_m vkick_m_s" on stdout for the run script.
"""
import os
import sys

import h5py
import numpy as np

run, out = sys.argv[1], sys.argv[2]
with h5py.File(os.path.join(run, "checkpoint.h5"), "r") as f:
    x = f["/state/position_m"][...]
    v = f["/state/velocity_m_s"][...]
    w = f["/state/angular_velocity_rad_s"][...]
with h5py.File(os.path.join(run, "dem.h5"), "r") as f:
    r = f["/particles/all/radius"][...]
    lx, ly = (float(e) for e in f["/particles/all/box/edges"][:2])
    dt, vkick = float(f.attrs["dt_s"]), float(f.attrs["kick_speed_m_s"])
skin = 0.3 * float(np.mean(r))
n = len(r)
zmax = max(float(np.max(x[:, 2] + r)) * 1.5, 0.05)
with open(out, "w") as o:
    o.write("selfcharge agitated bed\n\n%d atoms\n1 atom types\n\n" % n)
    o.write("0 %.17g xlo xhi\n0 %.17g ylo yhi\n0 %.17g zlo zhi\n\nAtoms # sphere\n\n" % (lx, ly, zmax))
    for i in range(n):
        o.write("%d 1 %.17g 2400 %.17g %.17g %.17g\n" % (i + 1, 2 * r[i], x[i, 0], x[i, 1], max(x[i, 2], 1e-9)))
    o.write("\nVelocities\n\n")
    for i in range(n):
        o.write("%d %.17g %.17g %.17g %.17g %.17g %.17g\n" % (i + 1, *v[i], *w[i]))
print("%.17g %.17g %.17g" % (dt, skin, vkick))
