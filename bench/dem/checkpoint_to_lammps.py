#!/usr/bin/python3
"""selfcharge DEM checkpoint.h5 -> LAMMPS data file (atom_style sphere) + dt.

Usage: checkpoint_to_lammps.py CHECKPOINT.h5 OUT.data
Prints "dt_s skin_m vkick_m_s" on stdout for the run script.
"""
import sys

import h5py
import numpy as np

ck, out = sys.argv[1], sys.argv[2]
with h5py.File(ck, "r") as f:
    x = f["/state/position_m"][...]
    v = f["/state/velocity_m_s"][...]
    w = f["/state/angular_velocity_rad_s"][...]
    r = f["/state/radius_m"][...]
    meta = f["/meta"].attrs
    dt = float(meta["dt_s"])
    lx, ly = float(meta["box_lx_m"]), float(meta["box_ly_m"])
    skin, vkick = float(meta["skin_m"]), float(meta["kick_speed_m_s"])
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
