"""Bond fracture: maximum principal stress at the neck periphery against the tensile strength
of ice, minimum principal stress against its compressive strength (docs/physics.md)."""
import numpy as np
import pytest

import snowdem as sd

from bonded import bonded_chain

R = 2.5e-3
RB = 0.5 * R
L = 2 * R
SIGMA_T = 1.1e6


def _pull(v, direction=(1, 0, 0), physics=None, **kw):
    phys = {"creep": False, "sintering_growth": False} if physics is None else physics
    s = bonded_chain(2, physics=phys, **kw)
    s.fix([0, 1])
    s.velocities[1] = np.asarray(direction, float) * v
    peak = {"normal": 0.0, "shear": 0.0, "compression": 0.0}
    while s.bond_counts()["intact"] == 1 and s.step_count < 2_000_000:
        b = s.bond_arrays()
        peak["normal"] = max(peak["normal"], b["normal_stress"][0])
        peak["compression"] = min(peak["compression"], b["normal_stress"][0])
        peak["shear"] = max(peak["shear"], b["shear_stress"][0])
        s.run(1)
    return s, peak


@pytest.mark.parametrize("v", [1e-3, 1e-2, 1e-1])
def test_tension_breaks_at_tensile_strength_at_any_rate(v):
    s, peak = _pull(v)
    E = sd.ice.youngs_modulus(-10.0)
    increment = E * v * s.dt / L  # stress added per step
    assert s.bond_counts()["broken"] == 1
    assert SIGMA_T - increment <= peak["normal"] <= SIGMA_T
    b = s.bond_arrays()
    assert b["failure"][0] == 1  # tension
    assert b["broken_at"][0] == pytest.approx(s.physical_time, abs=2 * s.dt)


def test_bond_age_runs_while_intact_and_stops_at_fracture():
    # the age is derived (time since formation, to the fracture once broken), not summed per step
    s = bonded_chain(2, physics={"creep": False, "sintering_growth": False})
    s.run(50)
    assert s.bond_arrays()["age"][0] == pytest.approx(s.physical_time, rel=1e-12)
    s, _ = _pull(1e-1)
    b = s.bond_arrays()
    assert b["age"][0] == pytest.approx(b["broken_at"][0] - b["formed_at"][0], rel=1e-12)
    assert 0.0 < b["age"][0] <= s.physical_time
    s.run(100)
    assert s.bond_arrays()["age"][0] == b["age"][0]


def test_tension_with_creep_on_breaks_at_the_same_stress():
    # at -10 C and these rates creep relaxes a negligible part of 1.1 MPa before fracture
    s, peak = _pull(1e-2, physics={"creep": True, "sintering_growth": False})
    E = sd.ice.youngs_modulus(-10.0)
    assert peak["normal"] == pytest.approx(SIGMA_T, rel=2 * E * 1e-2 * s.dt / L / SIGMA_T + 1e-3)


def test_pure_shear_breaks_when_principal_stress_reaches_strength():
    s, peak = _pull(1e-2, direction=(0, 1, 0), physics={"creep": False, "sintering_growth": False, "rotation": False})
    assert s.bond_arrays()["failure"][0] == 2  # shear
    assert peak["shear"] == pytest.approx(SIGMA_T, rel=0.01)


def test_compression_breaks_at_compressive_strength():
    v = 1e-2
    s, peak = _pull(v, direction=(-1, 0, 0), compressive_strength=5e6)
    assert s.bond_arrays()["failure"][0] == 3
    increment = sd.ice.youngs_modulus(-10.0) * v * s.dt / L
    assert -5e6 <= peak["compression"] <= -5e6 + increment


def test_after_fracture_only_collision_forces():
    s, _ = _pull(1e-2)
    assert s.bond_counts()["broken"] == 1
    # moving apart: no force at all
    s.run(100)
    assert np.linalg.norm(s.forces[1]) == 0.0
    # pushed back together: repulsion only once the surfaces touch again (grains touched at
    # zero overlap when bonded, so contact resumes at the original distance)
    s.velocities[1] = [-1e-2, 0, 0]
    s.set_fixed(1, True)
    saw_push = False
    for _ in range(4000):
        s.run(1)
        d = s.positions[1, 0] - s.positions[0, 0]
        fx = s.forces[1, 0]
        if d > 2 * R:
            assert fx == 0.0
        elif d < 2 * R - 1e-7:
            assert fx > 0.0  # repulsive, never attractive
            saw_push = True
    assert saw_push


def test_fracture_releases_bond_energy_as_dissipation():
    s, _ = _pull(1e-2)
    e = s.energy()
    A = np.pi * RB ** 2
    E = sd.ice.youngs_modulus(-10.0)
    stored_at_break = 0.5 * SIGMA_T ** 2 / E * A * L
    assert e["dissipated_fracture"] == pytest.approx(stored_at_break, rel=0.01)
    assert e["stored_bonds"] == 0.0
