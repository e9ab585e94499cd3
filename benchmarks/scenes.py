"""Benchmark scenes: loose packings of ice grains (radii 2.356-2.604 mm) in a box, compressed
by a top plate, unbonded or bonded (pairs closer than 1.05 x the sum of radii). Built on a
jittered cubic lattice so that 1e5 grains take seconds to set up; the same seed gives the same
scene."""
import numpy as np

import snowdem as sd

R_MIN, R_MAX = 2.356e-3, 2.604e-3


def packing(n, seed=1, spacing=1.0):
    """n grains on a jittered cubic lattice of pitch spacing * 2 r_max (solid fraction 0.45)."""
    rng = np.random.default_rng(seed)
    side = int(np.ceil(n ** (1 / 3)))
    pitch = spacing * 2 * R_MAX
    idx = np.array([(i, j, k) for k in range(side) for j in range(side) for i in range(side)])[:n]
    pos = idx * pitch + rng.uniform(-0.02, 0.02, (n, 3)) * pitch + R_MAX
    radii = R_MIN + rng.random(n) * (R_MAX - R_MIN)
    return pos, radii


def bonds_within(pos, radii, factor=1.05, max_per_grain=None):
    from scipy.spatial import cKDTree

    pairs = cKDTree(pos).query_pairs(2 * radii.max() * factor, output_type="ndarray")
    d = np.linalg.norm(pos[pairs[:, 1]] - pos[pairs[:, 0]], axis=1)
    keep = d < factor * (radii[pairs[:, 0]] + radii[pairs[:, 1]])
    return pairs[keep]


def scene(n, bonded, threads, seed=1):
    """A System with a fixed floor and a top plate moving down at 1 % per second of height."""
    pos, radii = packing(n, seed)
    if bonded:
        b = bonds_within(pos, radii)
        sample = sd.Sample(pos, radii, bonds=b, bond_radii=np.full(len(b), 0.5 * R_MIN))
    else:
        sample = sd.Sample(pos, radii)
    system = sd.System(sample, contact_law="ice", temperature_c=-10, threads=threads,
                       physics={"creep": bonded, "fracture": bonded}, track_orientations=False)  # as compression_test
    zlo, zhi = (pos[:, 2] - radii).min(), (pos[:, 2] + radii).max()
    system.add_plate((0, 0, zlo), (0, 0, 1), friction=0.2)
    top = system.add_plate((0, 0, zhi), (0, 0, -1), friction=0.2)
    system.set_wall_velocity(top, (0, 0, -0.01 * (zhi - zlo) * 100))  # strain rate 1 1/s
    return system
