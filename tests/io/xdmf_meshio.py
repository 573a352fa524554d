#!/usr/bin/python3
# xdmf_meshio.py RECORD.xdmf RECORD.h5 - the record's XDMF 3 sidecar opens in
# meshio (its XDMF reader refused version 2) as a time series: the lattice as
# hexahedra over /lattice/xyz, one step per record row with its day, and on
# each step the cavity (1 at exactly that step's empty sites in /cavity/ijk)
# and the latest strain energy and TGF at or before the step, equal to the
# record's own /fields rows. Exit 0 when all hold, 1 otherwise, 77 (skip)
# when meshio or h5py is not installed.
import sys

try:
    import h5py
    import meshio
    import numpy as np
except ImportError as e:
    print(f"xdmf_meshio: skipped, {e.name} is not installed (Debian: python3-meshio, python3-h5py)")
    sys.exit(77)

xdmf, h5 = sys.argv[1], sys.argv[2]
fails = []
rec = h5py.File(h5, "r")
nx, ny, nz = (int(v) for v in rec.attrs["lattice_dims"])
steps = rec["series/step"][()]
days = rec["series/t_days"][()]
cav_steps = rec["cavity/steps"][()]
offsets, counts = rec["cavity/offsets"][()], rec["cavity/counts"][()]
ijk = rec["cavity/ijk"][()]

with meshio.xdmf.TimeSeriesReader(xdmf) as reader:
    points, cells = reader.read_points_cells()
    if points.shape != (nx * ny * nz, 3) or not np.array_equal(points, rec["lattice/xyz"][()]):
        fails.append(f"points {points.shape} are not /lattice/xyz")
    if len(cells) != 1 or cells[0].type != "hexahedron" or len(cells[0].data) != (nx - 1) * (ny - 1) * (nz - 1):
        fails.append(f"cells: {[(c.type, len(c.data)) for c in cells]}")
    if reader.num_steps != len(steps):
        fails.append(f"{reader.num_steps} steps, the record has {len(steps)} rows")
    for k in range(min(reader.num_steps, len(steps))):
        t, point_data, _ = reader.read_data(k)
        s = steps[k]
        if abs(t - days[k]) > 1e-12:
            fails.append(f"step {s}: time {t}, the record says day {days[k]}")
        mask = np.zeros(nx * ny * nz, dtype=np.uint8)
        e = int(np.flatnonzero(cav_steps == s)[-1])
        for i, j, kk in ijk[offsets[e]:offsets[e] + counts[e]]:
            mask[i + nx * (j + ny * kk)] = 1
        got = point_data.get("cavity")
        if got is None or not np.array_equal(got.reshape(-1), mask):
            fails.append(f"step {s}: the cavity attribute is not the {counts[e]} sites of /cavity/ijk")
        for name in ("strain_energy", "tgf"):
            fsteps = rec[f"fields/{name}_step"][()]
            slot = np.flatnonzero(fsteps <= s)
            got = point_data.get(name)
            if len(slot) == 0:
                continue
            want = rec[f"fields/{name}"][int(slot[-1])].reshape(-1)
            if got is None or not np.array_equal(got.reshape(-1), want):
                fails.append(f"step {s}: {name} is not /fields/{name} row {slot[-1]}")

for f in fails:
    print("FAIL:", f)
print(f"xdmf_meshio: {len(fails)} failure(s), {len(steps)} steps of {xdmf}")
sys.exit(1 if fails else 0)
