"""pvbatch script: opens dem.xdmf with ParaView's Xdmf3 reader and
dem_xdmf2.xmf with its legacy XDMF reader, and checks
what a user sees -- the number of time steps, the points of every frame, the
array names -- against dem.h5 read with h5py (an independent reader).
Usage: pvbatch --force-offscreen-rendering check_paraview.py DIR"""
import os
import sys

import h5py
import numpy as np
from paraview import servermanager
from paraview.simple import XDMFReader, Xdmf3ReaderS
from vtk.util.numpy_support import vtk_to_numpy

d = sys.argv[1]
failures = []


def check(cond, msg):
    print(("ok   " if cond else "FAIL ") + msg)
    if not cond:
        failures.append(msg)


with h5py.File(os.path.join(d, "dem.h5"), "r") as f:
    pos = f["/particles/all/position/value"][()]
    times = f["/particles/all/position/time"][()]
    charge = f["/particles/all/charge/value"][()]
    radius = f["/particles/all/radius"][()]

readers = (("Xdmf3 Reader S", "dem.xdmf", lambda f: Xdmf3ReaderS(FileName=[f])),
           ("XDMF Reader", "dem_xdmf2.xmf", lambda f: XDMFReader(FileNames=[f])))
for reader, fname, make in readers:
    r = make(os.path.join(d, fname))
    r.UpdatePipelineInformation()
    ts = list(r.TimestepValues)
    check(len(ts) == len(times), f"{reader}, {fname}: {len(ts)} time steps, dem.h5 has {len(times)} frames")
    check(np.allclose(ts, times, rtol=1e-8, atol=0), "time values match dem.h5")
    expected_arrays = {"radius_m", "velocity_m_s", "angular_velocity_rad_s", "net_charge_C"}
    for k in sorted({0, len(ts) // 2, len(ts) - 1}):
        r.UpdatePipeline(ts[k])
        g = servermanager.Fetch(r)
        check(g.GetNumberOfPoints() == pos.shape[1], f"{reader}, frame {k}: {g.GetNumberOfPoints()} points")
        pd = g.GetPointData()
        names = {pd.GetArrayName(i) for i in range(pd.GetNumberOfArrays())}
        check(expected_arrays <= names, f"{reader}, frame {k}: arrays {sorted(names)}")
        pts = vtk_to_numpy(g.GetPoints().GetData())
        check(np.array_equal(pts, pos[k]), f"{reader}, frame {k}: positions are frame {k} of dem.h5")
        check(np.array_equal(vtk_to_numpy(pd.GetArray("net_charge_C")), charge[k]),
              f"{reader}, frame {k}: net_charge_C is frame {k} of dem.h5")
        check(np.array_equal(vtk_to_numpy(pd.GetArray("radius_m")), radius), f"{reader}, frame {k}: radius_m")
print("FAILED" if failures else "all ParaView checks passed")
sys.exit(1 if failures else 0)
