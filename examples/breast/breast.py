#!/usr/bin/python3
"""breast.py - the shipped parametric breast: writes its HDF5 label volume,
measures a label volume's anthropometry, and makes a synthetic surface scan
from a bct record's skin (front only, rigidly misplaced, with sensor noise).

The shape is parametric, not imaged: a right breast mound on a torso slab
(muscle behind the chest wall y = 0, a subcutaneous layer over it), its
footprint and profile asymmetric, its front sheared down and laterally
(ptosis), so that the lower pole overhangs the inframammary fold. The
numbers and their sources are in examples/breast/README.md.

Frame (that of the mechanics plugin): mm, +x toward the patient's left
(medial for this right breast), +y anterior, +z superior; chest wall y = 0.

  breast.py labels --voxel-mm 5 --out breast.h5     # the label volume
  breast.py measure breast.h5                       # its anthropometry
  breast.py scan RECORD.h5 --seed 1 --out scan.ply  # a synthetic scan

numpy and h5py are Debian's (python3-numpy, python3-h5py). The scan's random
draws come from GSL's MT19937 (libgsl, through ctypes), seeded by --seed.
"""
import argparse
import ctypes
import ctypes.util
import json
import math
import os
import sys

import h5py
import numpy as np

AIR, FAT, GLAND, SKIN, MUSCLE = 0, 1, 2, 3, 4

# The shape, mm. Fitted to published standing anthropometry (README):
# nipple 101.5 mm lateral of the midline (half the internipple distance),
# sternal notch - nipple 198 mm, nipple - inframammary fold 77 mm along the
# skin, ptosis grade 2 (nipple 1-3 cm below the fold), about 400 ml.
STANDING = dict(
    muscle_mm=10.0,       # pectoralis major behind the chest wall (assumption)
    subcut_mm=10.0,       # subcutaneous fat + skin over the chest wall (assumption)
    height_mm=48.0,       # mound height above the subcutaneous layer, before the shear
    lateral_mm=75.0,      # footprint: nipple-axis to lateral edge
    medial_mm=62.0,       # ... to medial edge
    upper_mm=72.0,        # ... to upper edge
    lower_mm=60.0,        # ... to the inframammary fold
    upper_exp=0.9,        # profile (1 - r^2)^p: upper pole sloping
    lower_exp=0.45,       # lower pole full
    ptosis_mm=64.0,       # downward shear of the front (at the apex)
    lateral_shift_mm=8.0,  # the nipple points a little laterally
    gland_fraction=0.6,   # gland: the mound scaled by this about its base
    skin_mm=2.0,          # skin thickness (at least one voxel)
    fold_z_mm=0.0,        # the inframammary fold is z = 0
    midline_x_mm=101.5,   # sternum; nipple at x = 0
    notch_z_mm=160.0,     # sternal notch height
    margin_mm=35.0,       # torso around the footprint
)


def prone_coil(p):
    """The breast as a prone MRI in a breast coil shows it (a stand-in, not
    a mechanics result): hanging forward, so no downward shear and a longer
    projection, its base squeezed 12% by the coil's opening, the volume kept
    (the height grows by the inverse of the squeeze)."""
    q = dict(p)
    q.update(ptosis_mm=0.0, lateral_shift_mm=0.0, lateral_mm=p["lateral_mm"] * 0.88,
             medial_mm=p["medial_mm"] * 0.88, height_mm=p["height_mm"] / 0.88)
    return q


def centre_x(p):
    return p["lateral_shift_mm"]          # footprint axis; the nipple is at x = 0


def centre_z(p):
    return p["fold_z_mm"] + p["lower_mm"]


def mound(p, x, y, z):
    """Masks of the mound and its gland at points (x, y, z) (arrays, mm)."""
    yy = y - p["subcut_mm"]
    t = np.clip(yy / p["height_mm"], 0, None)
    # undo the shear: where this point sat before the front sagged
    x0 = x - centre_x(p) + p["lateral_shift_mm"] * t * t
    z0 = z - centre_z(p) + p["ptosis_mm"] * t * t
    a = np.where(x0 < 0, p["lateral_mm"], p["medial_mm"])
    b = np.where(z0 > 0, p["upper_mm"], p["lower_mm"])
    r2 = (x0 / a) ** 2 + (z0 / b) ** 2
    # the profile's exponent goes smoothly from the lower to the upper pole
    # (a jump at z0 = 0 would be a cliff in the surface at the sides)
    u = np.clip(0.5 + z0 / (0.6 * b), 0, 1)
    ex = p["lower_exp"] + (p["upper_exp"] - p["lower_exp"]) * u * u * (3 - 2 * u)
    h = p["height_mm"] * np.clip(1 - r2, 0, None) ** ex
    inside = (yy > 0) & (r2 < 1) & (yy <= h)
    g = p["gland_fraction"]
    hg = g * p["height_mm"] * np.clip(1 - r2 / (g * g), 0, None) ** ex
    gland = inside & (r2 < g * g) & (yy <= hg)
    return inside, gland


def grid(p, h):
    """Voxel counts and origin covering the breast with its torso margin."""
    lo = [centre_x(p) - p["lateral_mm"] - p["margin_mm"] - p["lateral_shift_mm"], -p["muscle_mm"],
          p["fold_z_mm"] - p["ptosis_mm"] * 0.45 - p["margin_mm"]]
    hi = [centre_x(p) + p["medial_mm"] + p["margin_mm"], p["subcut_mm"] + p["height_mm"] * 1.15 + h,
          centre_z(p) + p["upper_mm"] + p["margin_mm"]]
    n = [int(math.ceil((hi[a] - lo[a]) / h)) for a in range(3)]
    lo[1] = -math.ceil(p["muscle_mm"] / h) * h    # voxel faces on the chest wall y = 0
    n[1] = int(math.ceil((hi[1] - lo[1]) / h))
    return n, lo


def face_connected(mask, seed):
    """The voxels of mask joined to the seed voxel through faces. Tissue that
    touches the body only along an edge or at a corner (the lower pole's
    voxels at the fold) would hang on a hinge of the Kuhn tetrahedra, a
    mechanism without stiffness: the generator drops it."""
    reach = np.zeros_like(mask)
    reach[seed] = mask[seed]
    while True:
        g = reach.copy()
        g[1:, :, :] |= reach[:-1, :, :]
        g[:-1, :, :] |= reach[1:, :, :]
        g[:, 1:, :] |= reach[:, :-1, :]
        g[:, :-1, :] |= reach[:, 1:, :]
        g[:, :, 1:] |= reach[:, :, :-1]
        g[:, :, :-1] |= reach[:, :, 1:]
        g &= mask
        if (g == reach).all():
            return reach
        reach = g


def labels(p, h):
    """uint8 [nz][ny][nx] label volume and its origin (mm)."""
    n, org = grid(p, h)
    k, j, i = np.meshgrid(np.arange(n[2]), np.arange(n[1]), np.arange(n[0]), indexing="ij")
    x, y, z = org[0] + (i + 0.5) * h, org[1] + (j + 0.5) * h, org[2] + (k + 0.5) * h
    inside, gland = mound(p, x, y, z)
    lab = np.full(x.shape, AIR, np.uint8)
    lab[(y > 0) & (y <= p["subcut_mm"])] = FAT
    lab[inside] = FAT
    lab[gland] = GLAND
    lab[y < 0] = MUSCLE
    lab[(lab != AIR) & ~face_connected(lab != AIR, (0, 0, 0))] = AIR
    # skin: tissue within skin_mm of air, and always the outermost layer; the
    # cut faces of the torso are not skin (the body goes on there)
    tissue = (lab == FAT) | (lab == GLAND)
    air = np.pad(lab == AIR, 1, constant_values=False)
    grown = air.copy()
    for _ in range(max(1, int(round(p["skin_mm"] / h)))):
        g = grown.copy()
        for ax in range(3):
            g |= np.roll(grown, 1, ax) | np.roll(grown, -1, ax)
        grown = g
    lab[tissue & grown[1:-1, 1:-1, 1:-1]] = SKIN
    return lab, org


def write_labels(path, lab, org, h, p, posture, force):
    if os.path.exists(path) and not force:
        sys.exit(f"breast.py: {path} exists (--force replaces it)")
    with h5py.File(path, "w") as f:
        d = f.create_dataset("labels", data=lab, compression="gzip", compression_opts=9, shuffle=True,
                              track_times=False)
        d.attrs["voxel_mm"] = np.array([h, h, h])
        d.attrs["origin_mm"] = np.array(org, float)
        d.attrs["sternal_notch_mm"] = np.array([p["midline_x_mm"], p["subcut_mm"], p["notch_z_mm"]])
        d.attrs["midline_x_mm"] = p["midline_x_mm"]
        d.attrs["fold_z_mm"] = p["fold_z_mm"]
        d.attrs["subcut_mm"] = p["subcut_mm"]
        d.attrs["posture"] = posture
        d.attrs["source"] = ("bct examples/breast/breast.py: parametric, not imaged; fitted to published "
                             "standing anthropometry (examples/breast/README.md)")
        d.attrs["labels"] = "0 air, 1 fat, 2 gland, 3 skin, 4 muscle"
        d.attrs["parameters"] = json.dumps(p, sort_keys=True)


def sagittal_contour_mm(sl, y0, z0, h, nip, fold):
    """Skin length (mm) from the nipple round the lower pole to the fold in
    one sagittal slice sl[k][j] of the mound (origin y0, z0; voxel h): rays
    from the slice's centroid, each to where it first leaves the tissue,
    swept from the nipple's direction down and back to the fold's."""
    ks, js = np.nonzero(sl)
    c = np.array([y0 + (js.mean() + 0.5) * h, z0 + (ks.mean() + 0.5) * h])
    tn = math.atan2(nip[1] - c[1], nip[0] - c[0])
    tf = math.atan2(fold[1] - c[1], fold[0] - c[0])
    if tf > tn:
        tf -= 2 * math.pi
    pts = []
    for th in np.linspace(tn, tf, 721):
        d = np.array([math.cos(th), math.sin(th)])
        r = 0.0
        while True:
            q = c + (r + 0.1 * h) * d
            j, k = int(math.floor((q[0] - y0) / h)), int(math.floor((q[1] - z0) / h))
            if j < 0 or k < 0 or k >= sl.shape[0] or j >= sl.shape[1] or not sl[k, j]:
                break
            r += 0.1 * h
        pts.append(c + r * d)
    # the staircase: a running mean over a voxel's worth of rays
    pts = np.array(pts)
    w = max(1, int(len(pts) * h / (np.sum(np.hypot(*np.diff(pts, axis=0).T)) + 1e-9)))
    ker = np.ones(w) / w
    pts = np.stack([np.convolve(np.pad(pts[:, a], w, mode="edge"), ker, "same")[w:-w] for a in (0, 1)], 1)
    pts = np.concatenate([[nip], pts, [fold]])
    return float(np.sum(np.hypot(*np.diff(pts, axis=0).T)))


def measure(path):
    """The anthropometry of a label volume (mm, ml), as README lists it."""
    try:
        f = h5py.File(path, "r")
    except OSError as e:
        sys.exit(f"breast.py: {path}: cannot open as HDF5 ({e})")
    with f:
        if "labels" not in f:
            sys.exit(f"breast.py: {path}: no dataset \"labels\"")
        d = f["labels"]
        for key in ("voxel_mm", "origin_mm", "sternal_notch_mm", "midline_x_mm", "subcut_mm"):
            if key not in d.attrs:
                sys.exit(f"breast.py: {path}: labels has no attribute \"{key}\" (not written by breast.py labels)")
        lab = d[...]
        h = float(d.attrs["voxel_mm"][0])
        org = np.array(d.attrs["origin_mm"], float)
        notch = np.array(d.attrs["sternal_notch_mm"], float)
        mid = float(d.attrs["midline_x_mm"])
        subcut = float(d.attrs["subcut_mm"])
    nz, ny, nx = lab.shape
    yc = org[1] + (np.arange(ny) + 0.5) * h
    tissue = (lab == FAT) | (lab == GLAND) | (lab == SKIN)
    mound = tissue & (yc[None, :, None] > subcut)
    jt = np.nonzero(tissue.any(axis=(0, 2)))[0].max()   # the most anterior tissue layer
    top = np.nonzero(tissue[:, jt, :])
    kn, inn = int(round(top[0].mean())), int(round(top[1].mean()))
    nip = org + (np.array([inn, jt, kn]) + 0.5) * h
    nip[1] = org[1] + (jt + 1) * h                    # the skin's outer face
    base = mound[:, np.searchsorted(yc, subcut + 0.5 * h), :]
    bk, bi = np.nonzero(base)
    width = (bi.max() - bi.min() + 1) * h
    col = np.nonzero(mound[:, :, inn].any(axis=1))[0]
    fold_k = np.nonzero(base[:, inn])[0].min()         # lowest base voxel on the nipple's meridian
    fold_z = org[2] + fold_k * h                      # its lower face: the fold
    nimf = sagittal_contour_mm(tissue[:, :, inn] & (yc[None, :] > subcut), org[1], org[2], h,
                               np.array([nip[1], nip[2]]), np.array([subcut, fold_z]))
    lowest = org[2] + col.min() * h
    vol = mound.sum() * h ** 3 * 1e-3
    gland = (lab == GLAND).sum() * h ** 3 * 1e-3
    return {
        "voxel_mm": h,
        "nipple_mm": [round(float(v), 2) for v in nip],
        "sternal_notch_nipple_mm": round(float(np.linalg.norm(nip - notch)), 1),
        "nipple_midline_mm": round(mid - float(nip[0]), 1),
        "nipple_fold_skin_mm": round(nimf, 1),
        "ptosis_nipple_below_fold_mm": round(fold_z - float(nip[2]), 1),
        "lower_pole_below_fold_mm": round(fold_z - lowest, 1),
        "base_width_mm": round(float(width), 1),
        "base_height_mm": round(float((bk.max() - bk.min() + 1) * h), 1),
        "projection_mm": round(float(nip[1]), 1),
        "mound_volume_ml": round(float(vol), 1),
        "gland_volume_ml": round(float(gland), 1),
    }


def print_measures(m):
    for key, v in m.items():
        unit = "ml" if key.endswith("_ml") else "mm"
        print(f"{key:30s} {v} {unit}")


# ---- figure of the sections -------------------------------------------------

COLOURS = {AIR: (255, 255, 255), FAT: (246, 214, 120), GLAND: (226, 122, 150), SKIN: (150, 95, 60),
           MUSCLE: (170, 40, 40)}


def sections(args):
    """PNG of three sections through the nipple (sagittal, axial, frontal at
    mid-height of the mound), 2 px per mm, with a 50 mm bar and a legend."""
    try:
        from PIL import Image, ImageDraw
    except ImportError:
        sys.exit("breast.py: sections needs python3-pil (apt-get install python3-pil)")
    with h5py.File(args.file, "r") as f:
        lab = f["labels"][...]
        h = float(f["labels"].attrs["voxel_mm"][0])
        subcut = float(f["labels"].attrs.get("subcut_mm", 10.0))
        org = np.array(f["labels"].attrs["origin_mm"], float)
    tissue = lab != AIR
    jt = np.nonzero((tissue & (lab != MUSCLE)).any(axis=(0, 2)))[0].max()
    kn, inn = [int(round(v.mean())) for v in np.nonzero(tissue[:, jt, :])]
    jm = int((subcut + 20 - org[1]) / h)
    base = np.nonzero((tissue & (lab != MUSCLE))[:, int((subcut + 0.5 * h - org[1]) / h) + 1, :].any(axis=1))[0]
    kb = int(round(base.mean()))                    # the middle of the mound's base
    views = [("sagittal (x = nipple): y right, z up", lab[:, :, inn][::-1, :]),
             (f"axial (z = {org[2] + (kb + 0.5) * h:.0f} mm): x right, y up", lab[kb, :, :][::-1, :]),
             (f"frontal (y = {org[1] + (jm + 0.5) * h:.0f} mm): x right, z up", lab[:, jm, :][::-1, :])]
    px = 2.0 / 1.0                                  # pixels per mm
    tiles = []
    for title, sl in views:
        rgb = np.zeros(sl.shape + (3,), np.uint8)
        for v, c in COLOURS.items():
            rgb[sl == v] = c
        im = Image.fromarray(rgb).resize((int(sl.shape[1] * h * px), int(sl.shape[0] * h * px)), Image.NEAREST)
        tiles.append((title, im))
    W = sum(im.width for _, im in tiles) + 40 * (len(tiles) + 1)
    H = max(im.height for _, im in tiles) + 110
    out = Image.new("RGB", (W, H), (255, 255, 255))
    d = ImageDraw.Draw(out)
    x0 = 40
    for title, im in tiles:
        out.paste(im, (x0, 40))
        d.rectangle([x0 - 1, 39, x0 + im.width, 40 + im.height], outline=(0, 0, 0))
        name, axes = title.split(": ")
        d.text((x0, 8), name, fill=(0, 0, 0))
        d.text((x0, 22), axes, fill=(0, 0, 0))
        x0 += im.width + 40
    y = H - 50
    d.line([40, y, 40 + int(50 * px), y], fill=(0, 0, 0), width=3)
    d.text((40, y + 8), "50 mm", fill=(0, 0, 0))
    lx = 200
    for name, v in (("fat", FAT), ("gland", GLAND), ("skin", SKIN), ("muscle", MUSCLE)):
        d.rectangle([lx, y - 6, lx + 14, y + 8], fill=COLOURS[v], outline=(0, 0, 0))
        d.text((lx + 20, y - 4), name, fill=(0, 0, 0))
        lx += 90
    d.text((lx + 20, y - 4), f"{os.path.basename(args.file)}: {h:g} mm voxels; parametric, not imaged",
           fill=(0, 0, 0))
    if os.path.exists(args.out) and not args.force:
        sys.exit(f"breast.py: {args.out} exists (--force replaces it)")
    out.save(args.out, optimize=True)
    print(f"{args.out}: {W} x {H} px, 2 px per mm")


# ---- synthetic scan ---------------------------------------------------------

def gsl():
    """libgsl through ctypes: MT19937 seeded, uniform and gaussian draws."""
    cblas = ctypes.CDLL(ctypes.util.find_library("gslcblas") or "libgslcblas.so.0", mode=ctypes.RTLD_GLOBAL)
    lib = ctypes.CDLL(ctypes.util.find_library("gsl") or "libgsl.so.27")
    lib.gsl_rng_alloc.restype = ctypes.c_void_p
    lib.gsl_rng_alloc.argtypes = [ctypes.c_void_p]
    lib.gsl_rng_set.argtypes = [ctypes.c_void_p, ctypes.c_ulong]
    lib.gsl_rng_uniform.restype = ctypes.c_double
    lib.gsl_rng_uniform.argtypes = [ctypes.c_void_p]
    lib.gsl_ran_gaussian.restype = ctypes.c_double
    lib.gsl_ran_gaussian.argtypes = [ctypes.c_void_p, ctypes.c_double]
    lib.gsl_rng_free.argtypes = [ctypes.c_void_p]
    lib._cblas = cblas
    return lib


def record_skin(path, state):
    """Skin nodes (n x 3, mm) of the first outcome step of a record."""
    with h5py.File(path, "r") as f:
        if "outcome/skin" not in f:
            sys.exit(f"breast.py: {path}: no /outcome/skin (run with [mechanics] outcome = yes)")
        n = int(f["outcome/skin_counts"][0])
        o = int(f["outcome/skin_offsets"][0])
        col = 0 if state == "preop" else 3
        return np.array(f["outcome/skin"][o:o + n, col:col + 3], float)


def visible(pts, r):
    """Which points a camera in front (looking along -y) sees: those with no
    other point within r mm of their line of sight and more than r mm nearer
    the camera (the underside of the lower pole hides behind its front)."""
    keep = np.ones(len(pts), bool)
    xz = pts[:, [0, 2]]
    for lo in range(0, len(pts), 512):
        d2 = ((xz[lo:lo + 512, None, :] - xz[None, :, :]) ** 2).sum(-1)
        ahead = pts[None, :, 1] > pts[lo:lo + 512, None, 1] + r
        keep[lo:lo + 512] = ~((d2 < r * r) & ahead).any(axis=1)
    return keep


def rotation(axis, deg):
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) * c + s * K + (1 - c) * np.outer(a, a)


def scan(args):
    pts = record_skin(args.record, args.state)
    # front only: what a camera in front sees of the breast, not the chest wall
    front = pts[:, 1] > args.front_mm
    # the camera's window: not the cut faces of the torso slab at its edges
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    for a in (0, 2):
        front &= (pts[:, a] > lo[a] + args.edge_mm) & (pts[:, a] < hi[a] - args.edge_mm)
    pts = pts[front]
    if args.occlude_mm > 0:
        pts = pts[visible(pts, args.occlude_mm)]
    if len(pts) < 100:
        sys.exit(f"breast.py: {args.record}: only {len(pts)} skin points in front of y = {args.front_mm} mm")
    g = gsl()
    r = g.gsl_rng_alloc(ctypes.c_void_p.in_dll(g, "gsl_rng_mt19937").value)
    g.gsl_rng_set(r, args.seed)
    axis = [g.gsl_ran_gaussian(r, 1.0) for _ in range(3)]
    R = rotation(axis, args.rot_deg)
    d = np.array([g.gsl_ran_gaussian(r, 1.0) for _ in range(3)])
    t = d / np.linalg.norm(d) * args.shift_mm
    noise = np.array([[g.gsl_ran_gaussian(r, args.noise_mm) for _ in range(3)] for _ in range(len(pts))])
    g.gsl_rng_free(r)
    c = pts.mean(axis=0)
    out = (pts - c) @ R.T + c + t + noise
    if os.path.exists(args.out) and not args.force:
        sys.exit(f"breast.py: {args.out} exists (--force replaces it)")
    with open(args.out, "w") as f:
        f.write("ply\nformat ascii 1.0\n")
        f.write(f"comment synthetic scan of {os.path.basename(args.record)} ({args.state} skin), "
                f"y > {args.front_mm} mm, {args.edge_mm} mm in from the edges, "
                f"occlusion {args.occlude_mm} mm, rotation {args.rot_deg} deg, shift {args.shift_mm} mm, "
                f"noise {args.noise_mm} mm, GSL mt19937 seed {args.seed}\n")
        f.write(f"element vertex {len(out)}\nproperty float x\nproperty float y\nproperty float z\nend_header\n")
        for p in out:
            f.write(f"{p[0]:.4f} {p[1]:.4f} {p[2]:.4f}\n")
    with open(os.path.splitext(args.out)[0] + ".json", "w") as f:
        json.dump({"rotation": R.tolist(), "centre_mm": c.tolist(), "shift_mm": t.tolist(),
                   "noise_mm": args.noise_mm, "seed": args.seed}, f, indent=1)
    print(f"scan: {len(out)} of {len(front)} skin points (y > {args.front_mm} mm, seen from the front), "
          f"rotation {args.rot_deg} deg about ({R[2,1]-R[1,2]:.3f}, {R[0,2]-R[2,0]:.3f}, {R[1,0]-R[0,1]:.3f}) "
          f"through the centroid, shift ({t[0]:.2f}, {t[1]:.2f}, {t[2]:.2f}) mm, noise {args.noise_mm} mm "
          f"per axis -> {args.out}")


def regerr(args):
    """How far `bct surface compare`'s transform is from the inverse of the
    misplacement the scan was made with: rotation (deg) and the error at the
    scan's centroid (mm)."""
    with open(args.json) as f:
        mis = json.load(f)
    R, c, t = np.array(mis["rotation"]), np.array(mis["centre_mm"]), np.array(mis["shift_mm"])
    rows = []
    with open(args.compare) as f:
        for line in f:
            v = line.replace("|", " ").split()
            if line.strip().startswith("|") and len(v) == 4:
                rows.append([float(a) for a in v])
    if len(rows) != 3:
        sys.exit(f"breast.py: {args.compare}: no 3 x 4 transform (the output of bct surface compare)")
    M, m = np.array(rows)[:, :3], np.array(rows)[:, 3]
    E = M @ R
    ang = math.degrees(math.acos(max(-1.0, min(1.0, (np.trace(E) - 1) / 2))))
    moved = c + t
    err = np.linalg.norm(M @ moved + m - c)
    print(f"registration error: rotation {ang:.3f} deg, {err:.3f} mm at the scan's centroid")


def main():
    ap = argparse.ArgumentParser(prog="breast.py", description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog="example:\n  examples/breast/breast.py labels --voxel-mm 5 --out breast.h5\n"
                                        "  examples/breast/breast.py measure breast.h5")
    sub = ap.add_subparsers(dest="cmd", required=True)
    a = sub.add_parser("labels", help="write the HDF5 label volume")
    a.add_argument("--voxel-mm", type=float, default=5.0, help="voxel edge, mm (default 5)")
    a.add_argument("--posture", choices=["standing", "prone-coil"], default="standing",
                   help="standing: the shape of the anthropometry; prone-coil: as a prone MRI in a coil shows it")
    a.add_argument("--out", required=True, help="HDF5 file to write")
    a.add_argument("--force", action="store_true", help="replace an existing file")
    m = sub.add_parser("measure", help="print a label volume's anthropometry")
    m.add_argument("file")
    m.add_argument("--json", action="store_true", help="JSON instead of a table")
    s = sub.add_parser("scan", help="a synthetic surface scan from a record's skin")
    s.add_argument("record", help="bct record (.h5) with an outcome")
    s.add_argument("--state", choices=["preop", "healed"], default="preop", help="which skin of the record (preop)")
    s.add_argument("--front-mm", type=float, default=5.0,
                   help="keep skin points with y above this, mm (5: the breast and the torso skin, not the chest wall)")
    s.add_argument("--occlude-mm", type=float, default=3.0,
                   help="hide points behind others as seen from the front, within this line-of-sight radius, mm "
                        "(3; 0: off)")
    s.add_argument("--edge-mm", type=float, default=15.0,
                   help="drop points this close to the skin's x and z extent (the torso's cut faces), mm (15)")
    s.add_argument("--rot-deg", type=float, default=8.0, help="rigid misplacement: rotation, deg (8)")
    s.add_argument("--shift-mm", type=float, default=20.0, help="rigid misplacement: translation, mm (20)")
    s.add_argument("--noise-mm", type=float, default=1.5, help="sensor noise, sd per axis, mm (1.5)")
    s.add_argument("--seed", type=int, default=1, help="GSL seed (1)")
    s.add_argument("--out", required=True, help="PLY to write")
    s.add_argument("--force", action="store_true", help="replace an existing file")
    f = sub.add_parser("sections", help="PNG of three label sections through the nipple (python3-pil)")
    f.add_argument("file")
    f.add_argument("--out", required=True, help="PNG to write")
    f.add_argument("--force", action="store_true", help="replace an existing file")
    e = sub.add_parser("regerr", help="registration error of a compare against a scan's misplacement")
    e.add_argument("json", help="the scan's .json (written beside its PLY)")
    e.add_argument("compare", help="the text bct surface compare printed")
    args = ap.parse_args()
    if args.cmd == "labels":
        if not 0.5 <= args.voxel_mm <= 20:
            ap.error("--voxel-mm must be in [0.5, 20] mm")
        p = STANDING if args.posture == "standing" else prone_coil(STANDING)
        lab, org = labels(p, args.voxel_mm)
        write_labels(args.out, lab, org, args.voxel_mm, p, args.posture, args.force)
        nz, ny, nx = lab.shape
        print(f"{args.out}: {nx} x {ny} x {nz} voxels of {args.voxel_mm} mm, origin "
              f"({org[0]:.1f}, {org[1]:.1f}, {org[2]:.1f}) mm, {args.posture}; "
              + ", ".join(f"{n} {int((lab == v).sum())}" for n, v in
                          (("fat", FAT), ("gland", GLAND), ("skin", SKIN), ("muscle", MUSCLE))) + " voxels")
    elif args.cmd == "measure":
        if not os.path.exists(args.file):
            sys.exit(f"breast.py: {args.file}: no such file")
        mm = measure(args.file)
        if args.json:
            print(json.dumps(mm, indent=1))
        else:
            print_measures(mm)
    elif args.cmd == "sections":
        sections(args)
    elif args.cmd == "regerr":
        regerr(args)
    else:
        scan(args)


if __name__ == "__main__":
    main()
