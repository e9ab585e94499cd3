"""What every code of the peer comparison shares: the material, the time step, the packing file
and the physics check on final positions.

The packing comes from benchmarks/scenes.py (jittered cubic lattice from a seed) and is written
once to a plain text file that every code reads, so all codes run the identical grains and bonds.
"""
import json
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))  # benchmarks/, for scenes.py

import scenes  # noqa: E402
from host import cpu_model  # noqa: E402,F401  (for run.py and host_capacity.py)

# ---- the scene (SI units) ------------------------------------------------------------------
R_MIN, R_MAX = scenes.R_MIN, scenes.R_MAX
DENSITY = 917.0            # kg/m^3
YOUNG = 9.3e9              # Pa
POISSON = 0.3
FRICTION = 0.2             # grain-grain and grain-wall
RESTITUTION = 0.5          # normal (and, where a code has it, tangential) restitution
GRAVITY = 9.81             # m/s^2, along -z
DT = 4e-7                  # s, the same for every code (about 10 % of the Rayleigh step)
STRAIN_RATE = 1.0          # 1/s: the top plate moves down at STRAIN_RATE * height
BOND_FACTOR = 1.05         # bond pairs closer than 1.05 x the sum of radii
BOND_RADIUS = 0.5 * R_MIN  # snowdem neck radius (the other codes have their own bond sections)
SKIN = 0.1 * 0.5 * (R_MIN + R_MAX)  # Verlet skin, 0.1 mean radius (snowdem's default)


def bond_axial_stiffness(length):
    """k = E A / L of a neck of radius BOND_RADIUS over the bond length (N/m)."""
    return YOUNG * np.pi * BOND_RADIUS ** 2 / length


SPACING = 0.97             # lattice pitch / (2 r_max) handed to scenes.packing
GAP = 5e-8                 # m: the relaxation leaves every pair at least GAP / 2 apart


def relax(pos, radii, gap=GAP, iters=20000):
    """Remove the overlaps of a packing geometrically (no dynamics): a pair closer than the sum
    of radii + gap / 2 is pushed apart along its line of centres, each grain by half of what is
    missing to reach the sum of radii + gap, sweep after sweep until no such pair is left. Every
    code then starts from the same unstressed packing (no stored contact energy, nothing flies
    apart); grains touch only where gravity and the plates bring them together. Deterministic.
    Returns (positions, sweeps)."""
    from scipy.spatial import cKDTree

    pos = pos.copy()
    sweeps = 0
    while True:
        # candidate pairs (kept for many sweeps: grains move by well under a radius), then a
        # full check with a fresh tree at the end
        pr = cKDTree(pos).query_pairs(2 * radii.max() + 0.2 * radii.min(), output_type="ndarray")
        rs = radii[pr[:, 0]] + radii[pr[:, 1]]
        for _ in range(iters):
            dv = pos[pr[:, 1]] - pos[pr[:, 0]]
            d = np.sqrt(np.einsum("ij,ij->i", dv, dv))
            ex = rs + gap - d
            m = ex > 0.5 * gap
            if not m.any():
                break
            s = (0.5 * ex[m] / d[m])[:, None] * dv[m]
            np.add.at(pos, pr[m, 1], s)
            np.add.at(pos, pr[m, 0], -s)
            sweeps += 1
        full = cKDTree(pos).query_pairs(2 * radii.max() + gap, output_type="ndarray")
        d = np.linalg.norm(pos[full[:, 1]] - pos[full[:, 0]], axis=1)
        if not np.any(radii[full[:, 0]] + radii[full[:, 1]] + gap - d > 0.5 * gap):
            return pos, sweeps
        if sweeps > iters:
            raise RuntimeError(f"relax: overlaps left after {sweeps} sweeps")


def make_packing(n, seed, workdir):
    """Write grains_<n>.txt (x y z r per line) and bonds_<n>.txt (i j r0, 0-based) and a
    scene_<n>.json with the box, plate and counts. Returns the scene dict.

    The grains are scenes.packing(n, seed, spacing=SPACING) (jittered cubic lattice), with
    the initial overlaps removed by relax() (every pair at least 25 nm apart);
    bonds are scenes.bonds_within(..., 1.05) on the relaxed positions. The same (n, seed) gives
    the same files; an existing identical scene is reused."""
    meta = os.path.join(workdir, f"scene_{n}.json")
    if os.path.exists(meta):
        with open(meta) as f:
            sc = json.load(f)
        if (sc.get("seed"), sc.get("spacing"), sc.get("gap")) == (seed, SPACING, GAP) and \
                os.path.exists(sc["grains_file"]) and os.path.exists(sc["bonds_file"]):
            return sc
    pos0, radii = scenes.packing(n, seed, spacing=SPACING)
    pos, sweeps = relax(pos0, radii)
    bonds = scenes.bonds_within(pos, radii, BOND_FACTOR)
    bonds = bonds[np.lexsort((bonds[:, 1], bonds[:, 0]))]
    r0 = np.linalg.norm(pos[bonds[:, 1]] - pos[bonds[:, 0]], axis=1)
    os.makedirs(workdir, exist_ok=True)
    gfile = os.path.join(workdir, f"grains_{n}.txt")
    bfile = os.path.join(workdir, f"bonds_{n}.txt")
    np.savetxt(gfile, np.column_stack([pos, radii]), fmt="%.12e")
    np.savetxt(bfile, np.column_stack([bonds, r0]), fmt=["%d", "%d", "%.12e"])
    lo = (pos - radii[:, None]).min(axis=0)
    hi = (pos + radii[:, None]).max(axis=0)
    height = hi[2] - lo[2]
    vol_box = np.prod(hi - lo)
    solid = (4 / 3 * np.pi * radii ** 3).sum() / vol_box
    sc = {"grains": n, "seed": seed, "spacing": SPACING, "gap": GAP, "relax_sweeps": sweeps,
          "relax_max_shift": float(np.abs(pos - pos0).max()), "grains_file": gfile, "bonds_file": bfile,
          "bonds": int(len(bonds)), "bonds_per_grain": 2.0 * len(bonds) / n,
          "lo": lo.tolist(), "hi": hi.tolist(), "floor_z": float(lo[2]), "plate_z": float(hi[2]),
          "plate_velocity": -STRAIN_RATE * float(height), "solid_fraction": float(solid),
          "bond_length_min": float(r0.min()), "bond_length_max": float(r0.max()),
          "initial_touching_pairs_per_grain": float(touching_per_grain(pos, radii)[0]),
          "initial_pairs_within_1um_per_grain": float(touching_per_grain(pos, radii, gap=1e-6)[0])}
    with open(meta, "w") as f:
        json.dump(sc, f, indent=1)
    return sc


def load_packing(sc):
    g = np.loadtxt(sc["grains_file"], ndmin=2)
    b = np.loadtxt(sc["bonds_file"], ndmin=2)
    return g[:, :3], g[:, 3], b[:, :2].astype(np.int64), b[:, 2]


def touching_per_grain(pos, radii, bonds=None, gap=0.0):
    """(touching unbonded pairs per grain, max overlap / mean radius) from positions; with gap,
    pairs closer than the sum of radii + gap count as touching."""
    from scipy.spatial import cKDTree

    pairs = cKDTree(pos).query_pairs(2 * radii.max() + gap, output_type="ndarray")
    if len(pairs) == 0:
        return 0.0, 0.0
    d = np.linalg.norm(pos[pairs[:, 1]] - pos[pairs[:, 0]], axis=1)
    ov = radii[pairs[:, 0]] + radii[pairs[:, 1]] - d
    touch = ov > -gap
    if bonds is not None and len(bonds):
        n = len(radii)
        key = np.minimum(pairs[:, 0], pairs[:, 1]) * n + np.maximum(pairs[:, 0], pairs[:, 1])
        bkey = np.minimum(bonds[:, 0], bonds[:, 1]) * n + np.maximum(bonds[:, 0], bonds[:, 1])
        unb = ~np.isin(key, bkey)
    else:
        unb = np.ones(len(pairs), bool)
    mean_r = radii.mean()
    return (2.0 * np.count_nonzero(touch & unb) / len(radii),
            float(max(ov.max(), 0.0) / mean_r))


def physics_check(sc, final_pos, bonded):
    """Grain-grain checks on final positions (ordered as the input): touching unbonded pairs per
    grain, the largest overlap over the mean radius, the largest bond stretch (relative), and how
    far the grains moved (max displacement over the mean radius)."""
    pos0, radii, bonds, r0 = load_packing(sc)
    final_pos = np.asarray(final_pos, float)
    out = {}
    if final_pos.shape != pos0.shape or not np.all(np.isfinite(final_pos)):
        return {"error": f"final positions: shape {final_pos.shape} or not finite"}
    tpg, maxov = touching_per_grain(final_pos, radii, bonds if bonded else None)
    out["touching_unbonded_pairs_per_grain"] = tpg
    out["max_overlap_over_mean_radius"] = maxov
    out["max_displacement_over_mean_radius"] = float(
        np.linalg.norm(final_pos - pos0, axis=1).max() / radii.mean())
    if bonded and len(bonds):
        L = np.linalg.norm(final_pos[bonds[:, 1]] - final_pos[bonds[:, 0]], axis=1)
        out["max_bond_strain"] = float(np.abs(L / r0 - 1).max())
    return out


def creep_interval_arg(text):
    """A command-line creep_interval: a number of steps or 'auto'."""
    return text if text == "auto" else int(text)


def write_json(path, data):
    """A benchmark's results as JSON at path (its directory made if missing)."""
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    with open(path, "w") as f:
        json.dump(data, f, indent=1)
    print(f"written {path}")
