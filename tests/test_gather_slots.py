"""The gather's fixed bond slots against its plain loops (System.bond_gather: "slots" / "lists").

With slots, each grain sums a fixed number of bond rows as first and as second grain (padded with
rows of signed zeros that leave every sum unchanged) and loops only over what the slots did not
hold; the sums keep their order, so the tolerance is zero. A face-centred cubic packing gives
up to nine bonds per grain and side, more than the slots hold, so both parts run; weak bonds
break and the broken pairs collide. In the jittered cube with healing, lasting contacts sinter
new bonds, so the bond list grows during the run (the padding rows move behind the new bonds).
SNOWDEM_GATHER_SLOTS = on | off forces a path.
"""
import numpy as np
import pytest

import snowdem as sd

from bonded import cube_packing, squeezed


def _fcc(cells=4, r=2.5e-3):
    """Grains of radius r on a face-centred cubic lattice (12 neighbours 1 um apart), bonded to them."""
    a = 2.0 * np.sqrt(2.0) * (r + 0.5e-6)  # nearest neighbours at 2 r + 1 um
    basis = np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]])
    cell = np.array([(i, j, k) for k in range(cells) for j in range(cells) for i in range(cells)], float)
    pos = ((cell[:, None, :] + basis[None, :, :]) * a).reshape(-1, 3)
    radii = np.full(len(pos), r)
    i, j = np.triu_indices(len(pos), 1)
    d = np.linalg.norm(pos[j] - pos[i], axis=1)
    keep = d < 1.05 * 2 * r
    return pos, radii, np.stack([i[keep], j[keep]], axis=1)


WEAK = dict(tensile_strength=2e4, compressive_strength=2e5, time_scale=1e3)


def _run(monkeypatch, mode, threads=1, steps=500, packing=_fcc, **options):
    monkeypatch.setenv("SNOWDEM_GATHER_SLOTS", mode)
    system, _ = squeezed(*packing(), speed=2.0, rb_ratio=0.4, temperature_c=-5, threads=threads, dt=4e-7, **options)
    system.run(steps)
    e = system.energy()
    state = {"positions": np.array(system.positions), "velocities": np.array(system.velocities),
             "angular_velocities": np.array(system.angular_velocities), "forces": np.array(system.forces),
             "torques": np.array(system.torques), "energy": np.array([e[k] for k in sorted(e)])}
    state.update({k: np.array(v) for k, v in system.bond_arrays().items()})
    return system.bond_gather, system.bond_counts(), state


def _assert_identical(a, b):
    for k in a:
        assert a[k].shape == b[k].shape, k
        assert a[k].tobytes() == b[k].tobytes(), f"{k} differs: max |diff| {np.max(np.abs(a[k] - b[k]))}"


@pytest.mark.parametrize("case", ["fracture", "healing"])
def test_slots_are_bit_identical_to_the_loops(monkeypatch, case):
    options = dict(WEAK)
    if case == "healing":  # new bonds are appended during the run
        options.update(physics={"bond_formation": True}, bond_formation_time=2e-3, packing=cube_packing, steps=600)
    else:  # beyond the slots (3) on a side, so the loops after them run too
        _, _, bonds = _fcc()
        assert max(np.bincount(bonds[:, 0]).max(), np.bincount(bonds[:, 1]).max()) >= 6
    name, counts, state = _run(monkeypatch, "on", **options)
    ref_name, ref_counts, ref = _run(monkeypatch, "off", **options)
    assert (name, ref_name) == ("slots", "lists")
    assert ref_counts["broken"] > 10  # broken pairs collide through the bond rows
    if case == "healing":
        assert ref_counts["formed"] > 0
    assert counts == ref_counts
    _assert_identical(state, ref)


def test_slots_on_two_threads_match_loops_on_one(monkeypatch):
    _, _, two = _run(monkeypatch, "on", threads=2, **WEAK)
    _, _, one = _run(monkeypatch, "off", threads=1, **WEAK)
    for k in ("positions", "velocities", "angular_velocities", "forces", "normal_stress", "radius"):
        assert two[k].tobytes() == one[k].tobytes(), k


def test_slots_where_there_are_bonds_enough(monkeypatch):
    monkeypatch.delenv("SNOWDEM_GATHER_SLOTS", raising=False)
    pos, radii, bonds = _fcc()
    r_b = 0.4 * radii[0]
    bonded = sd.System(sd.Sample(pos, radii, bonds=bonds, bond_radii=np.full(len(bonds), r_b)))
    assert bonded.bond_gather == "slots"
    assert sd.System(sd.Sample(pos, radii)).bond_gather == "lists"
    few = bonds[: len(pos) // 4 - 1]  # fewer than 0.5 bonds per grain: the slots would be mostly padding
    assert sd.System(sd.Sample(pos, radii, bonds=few, bond_radii=np.full(len(few), r_b))).bond_gather == "lists"
