"""Objectivity of the bond law: a bond carried round rigidly keeps its strains, turned with it.

The shear and bending strains are kept as vectors in the bond's plane and carried into the new
plane every step (bond.hpp, rotate_strains_into_plane: the length restored by a series where a
step turns the bond by little, by a division and a root where it turns further). For strains in
the plane of the turn this is exact, so a pair turned rigidly by an angle phi must end with the
forces and torques of an unturned pair, turned by phi -- to round-off, whatever the kernel.
Each case mixes pairs turned by 1e-4 and 9e-4 rad per step (the series) with pairs turned by
3e-3 rad per step (y = 9e-6, above the series' limit of 1e-6) in one vector block.
"""
import numpy as np
import pytest

import snowdem as sd

from bonded import CREEP_ONLY

R = 2.5e-3
DT = 1e-7
TURN_PER_STEP = (1e-4, 9e-4, 3e-3, 1e-4, 3e-3, 9e-4, 3e-3, 1e-4, 9e-4, 3e-3)  # rad, one per pair
STEPS = 2000


def _pairs(monkeypatch, kernel):
    """Ten bonded pairs of touching grains along x, 2 cm apart, held (fixed), each given a shear
    and a bending strain in the xy plane (the plane they will be turned in) for 50 steps; then at
    rest. Returns the system and the pairs' centres."""
    monkeypatch.setenv("SNOWDEM_BOND_KERNEL", kernel)
    n = len(TURN_PER_STEP)
    # stacked along z, so that every pair turns about an axis through the origin's x, y: the
    # turned positions then round alike (at x = 1 m their round-off alone moves the force by 1e-10)
    centres = np.column_stack([np.zeros(n), np.zeros(n), 0.02 * np.arange(n)])
    pos = np.repeat(centres, 2, axis=0)
    pos[0::2, 0] -= R
    pos[1::2, 0] += R
    bonds = np.column_stack([np.arange(0, 2 * n, 2), np.arange(1, 2 * n, 2)])
    sample = sd.Sample(pos, np.full(2 * n, R), bonds=bonds, bond_radii=np.full(n, 0.5 * R))
    system = sd.System(sample, temperature_c=-10, dt=DT, gravity=(0, 0, 0), physics=CREEP_ONLY)
    system.fix(list(range(2 * n)))
    system.velocities[1::2] = (0.0, 0.1, 0.0)  # shear along y
    # opposite spins about y bend the bond about y and add no shear (the two grains' contact
    # point velocities cancel); one grain's spin alone would shear it along z, out of the plane
    system.angular_velocities[0::2] = (0.0, -40.0, 0.0)
    system.angular_velocities[1::2] = (0.0, 40.0, 0.0)
    system.run(50)
    system.velocities[:] = 0.0
    system.angular_velocities[:] = 0.0
    return system, centres


def _turn(system, centres, steps):
    """Turn every pair rigidly about z through its centre by its TURN_PER_STEP, one step at a time
    (positions set by hand: the grains carry no velocity, so the bond sees the turn alone)."""
    start = np.array(system.positions)
    c = np.repeat(centres, 2, axis=0)
    theta = np.repeat(np.array(TURN_PER_STEP), 2)
    d = start - c
    for k in range(1, steps + 1):
        phi = k * theta
        cos, sin = np.cos(phi), np.sin(phi)
        system.positions[:, 0] = c[:, 0] + cos * d[:, 0] - sin * d[:, 1]
        system.positions[:, 1] = c[:, 1] + sin * d[:, 0] + cos * d[:, 1]
        system.positions[:, 2] = start[:, 2]
        system.run(1)
    return theta


def _rot_z(phi):
    c, s = np.cos(phi), np.sin(phi)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@pytest.mark.parametrize("kernel", ["scalar", "auto"])
def test_rigidly_turned_bond_keeps_its_forces_turned_with_it(monkeypatch, kernel):
    turned, centres = _pairs(monkeypatch, kernel)
    held, _ = _pairs(monkeypatch, kernel)
    theta = _turn(turned, centres, STEPS)
    held.run(STEPS)
    assert turned.bond_counts()["intact"] == len(TURN_PER_STEP)
    F_ref, T_ref = np.array(held.forces), np.array(held.torques)
    assert np.abs(F_ref[0::2, 1]).min() > 0.1 * np.abs(F_ref[0::2]).max()  # a shear force to turn
    for g in range(2 * len(TURN_PER_STEP)):
        rot = _rot_z(STEPS * theta[g])
        for got, ref in ((turned.forces[g], F_ref[g]), (turned.torques[g], T_ref[g])):
            expected = rot @ ref
            assert np.linalg.norm(got - expected) <= 1e-10 * np.linalg.norm(ref), (g, got, expected)


def test_turned_pairs_bit_identical_in_every_kernel(monkeypatch):
    # the vector kernel's series and its lane-by-lane root, against the scalar kernel's, in one block
    results = {}
    for kernel in ("scalar", "auto"):
        system, centres = _pairs(monkeypatch, kernel)
        _turn(system, centres, 200)
        results[kernel] = (system.bond_kernel, np.array(system.forces), np.array(system.torques))
    if results["auto"][0] == "scalar":
        pytest.skip("no vectorised kernel on this CPU")
    assert results["auto"][1].tobytes() == results["scalar"][1].tobytes()
    assert results["auto"][2].tobytes() == results["scalar"][2].tobytes()
