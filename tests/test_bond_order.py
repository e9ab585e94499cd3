"""The bond list's order (cpp/src/bond_order.cpp): at neighbour-list rebuilds the broken bonds are
moved behind the intact ones, so that the vectorised kernel skips them. Nothing a user sees may
depend on it beyond rounding: bond_arrays keeps the bonds' lasting order (the sample's), the same
bonds break in the same way, a checkpoint carries the order, and a state of the version before
(no order: every bond in its lasting place) still loads. That the kernels stay bit-identical to
the scalar one and the threads to one thread with the order changed is checked by
test_bond_kernel.py and test_chunked_threads.py, whose fracture cases compact their bonds.
"""
import struct

import numpy as np
import pytest

from bonded import cube_packing, fnv1a, resumed_beside_uninterrupted, squeezed

# weak bonds, so that a third of them break within a few hundred steps of a fast plate
WEAK = dict(speed=2.0, temperature_c=-5, dt=4e-7, tensile_strength=2e4, compressive_strength=2e5, time_scale=1e3)


def _squeezed_cube(monkeypatch, compaction, steps=600):
    monkeypatch.setenv("SNOWDEM_BOND_COMPACTION", compaction)
    pos, radii, bonds = cube_packing(n_side=8)
    system, _ = squeezed(pos, radii, bonds, **WEAK)
    system.run(steps)
    return system, bonds


def test_broken_bonds_go_last_and_the_bonds_keep_their_lasting_order(monkeypatch):
    on, bonds = _squeezed_cube(monkeypatch, "on")
    off, _ = _squeezed_cube(monkeypatch, "off")
    assert off.bond_compactions == 0 and off.broken_tail == (0, 0)
    counts = on.bond_counts()
    assert counts["broken"] > 0.3 * on.n_bonds  # a case where the order matters
    assert on.bond_compactions >= 2
    begin, end = on.broken_tail
    # the last compaction put every bond broken by then last: no more than are broken now
    assert end == on.n_bonds and 0 < end - begin <= counts["broken"]
    a, b = on.bond_arrays(), off.bond_arrays()
    expected = np.sort(np.asarray(bonds), axis=1)  # the sample's bonds, smaller grain first
    assert np.array_equal(a["pairs"], expected) and np.array_equal(b["pairs"], expected)
    # the same bonds broke, the same way
    assert np.array_equal(a["intact"], b["intact"]) and np.array_equal(a["failure"], b["failure"])
    # the rest to rounding: only the order in which each grain's bond forces are added changed
    r = np.mean(on.radii)
    assert np.max(np.abs(np.asarray(on.positions) - np.asarray(off.positions))) < 1e-12 * r
    for k in ("normal_stress", "shear_stress", "bending_stress", "radius"):
        assert np.allclose(a[k], b[k], rtol=0, atol=1e-9 * np.max(np.abs(b[k]))), k


def test_restored_after_a_compaction_runs_on_bit_for_bit(monkeypatch):
    monkeypatch.setenv("SNOWDEM_BOND_COMPACTION", "on")
    pos, radii, bonds = cube_packing(n_side=8)

    def fresh():
        return squeezed(pos, radii, bonds, **WEAK)[0]

    # the order itself comes back with the state (a tail the kernel skips alone would not change
    # the bits: the scalar code that runs a tail gives the kernel's)
    saved = fresh()
    saved.run(400)
    assert saved.bond_compactions >= 2 and saved.broken_tail != (0, 0)
    restored = fresh()
    restored.load_state(saved.save_state())
    assert (restored.bond_compactions, restored.broken_tail) == (saved.bond_compactions, saved.broken_tail)
    a, b = resumed_beside_uninterrupted(fresh, 400, 300)
    assert a.bond_compactions > saved.bond_compactions  # compacted after the save too
    assert b.bond_compactions == a.bond_compactions and b.broken_tail == a.broken_tail
    for k in ("positions", "velocities", "angular_velocities"):
        assert np.asarray(getattr(a, k)).tobytes() == np.asarray(getattr(b, k)).tobytes(), k
    assert np.array_equal(a.bond_arrays()["pairs"], b.bond_arrays()["pairs"])


# the order's fields at the end of a version-8 state, before the checksum: the slots' lasting
# indices (a count, then 4 bytes each), the tail's begin and end, and the count of compactions
def _order_bytes(n_bonds):
    return 8 + 4 * n_bonds + 8 + 8 + 8


def test_a_state_of_version_7_loads_with_every_bond_in_its_lasting_place(monkeypatch):
    monkeypatch.setenv("SNOWDEM_BOND_COMPACTION", "off")  # so the version-8 run's bonds are in place too
    pos, radii, bonds = cube_packing(n_side=4)
    a = squeezed(pos, radii, bonds, **WEAK)[0]
    a.run(300)
    v8 = a.save_state()
    assert struct.unpack_from("<I", v8, 8)[0] == 8
    body = bytearray(v8[:-8 - _order_bytes(a.n_bonds)])
    struct.pack_into("<I", body, 8, 7)
    v7 = bytes(body) + struct.pack("<Q", fnv1a(body))
    b = squeezed(pos, radii, bonds, **WEAK)[0]
    b.load_state(v7)
    assert b.broken_tail == (0, 0)
    a.run(200)
    b.run(200)
    for k in ("positions", "velocities", "angular_velocities"):
        assert np.asarray(getattr(a, k)).tobytes() == np.asarray(getattr(b, k)).tobytes(), k


@pytest.mark.parametrize("damage", ["repeated index", "index out of range", "tail past the end"])
def test_a_damaged_bond_order_is_refused(monkeypatch, damage):
    monkeypatch.setenv("SNOWDEM_BOND_COMPACTION", "on")
    pos, radii, bonds = cube_packing(n_side=4)
    a = squeezed(pos, radii, bonds, **WEAK)[0]
    a.run(100)
    state = a.save_state()
    nb = a.n_bonds
    body = bytearray(state[:-8])
    ids = len(body) - _order_bytes(nb) + 8  # the first lasting index
    if damage == "repeated index":
        struct.pack_into("<I", body, ids + 4, struct.unpack_from("<I", body, ids)[0])
    elif damage == "index out of range":
        struct.pack_into("<I", body, ids, nb)
    else:
        struct.pack_into("<Q", body, ids + 4 * nb + 8, nb + 1)
    damaged = bytes(body) + struct.pack("<Q", fnv1a(body))
    b = squeezed(pos, radii, bonds, **WEAK)[0]
    before = b.save_state()
    with pytest.raises(ValueError, match="checkpoint state is damaged: (bond indices|broken bonds' tail)"):
        b.load_state(damaged)
    assert b.save_state() == before  # the System is left as it was
