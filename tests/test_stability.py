"""Time steps above the stability limit are refused, or caught as blow-ups with a clear error,
for contacts, bonds and rotation."""
import numpy as np
import pytest

import snowdem as sd

from bonded import bonded_chain


def _run_expect_blowup(system, steps=20000):
    with pytest.raises(sd.NumericalInstabilityError) as err:
        system.run(steps)
    msg = str(err.value)
    assert "step" in msg and "dt =" in msg and "Likely cause" in msg
    return msg


def test_contact_step_above_limit_blows_up_and_below_is_stable():
    r = 2.5e-3
    pos = np.array([[0, 0, 0.0], [2 * r * 0.999, 0, 0]])
    # (a contact that separates bounds the growth of a mildly unstable step, so the clearly
    # unstable case is 2.5x the limit; at the default 0.2x the energy balance holds to ~1 %)
    for factor, unstable in ((0.2, False), (2.5, True)):
        s = sd.System(sd.Sample(pos, np.full(2, r)), contact_law="ice", temperature_c=-10,
                      gravity=(0, 0, 0), max_initial_overlap=0.01)
        # hold the pair in contact: push both towards each other
        s.external_forces[0] = [0.05, 0, 0]
        s.external_forces[1] = [-0.05, 0, 0]
        s.set_dt(factor * s.critical_timestep(), allow_unstable=True)
        if unstable:
            _run_expect_blowup(s)
        else:
            e0, b0 = s.energy()["stored_contacts"], s.energy_balance()
            s.run(50000)
            assert np.all(np.isfinite(s.positions))
            # stable: no energy is created (an instability would pump it in); the booking of
            # the plastic loss at ~10 steps per collision is accurate to some percent only
            assert s.energy_balance() - b0 < 0.03 * e0


@pytest.mark.parametrize("mode", ["axial", "rotation"])
def test_bond_step_above_limit_blows_up(mode):
    phys = {"creep": False, "fracture": False, "sintering_growth": False}
    if mode == "axial":
        phys["rotation"] = False
    s = bonded_chain(2, physics=phys)
    limit = s.critical_timestep()
    assert ("axial" in s.critical_mode) if mode == "axial" else ("rotation" in s.critical_mode or "bending" in s.critical_mode or "torsion" in s.critical_mode)
    s.velocities[1] = [1e-4, 2e-4, 0]
    s.angular_velocities[1] = [0, 0, 0.5]
    s.set_dt(1.3 * limit, allow_unstable=True)
    msg = _run_expect_blowup(s)
    assert "critical" in msg
    s2 = bonded_chain(2, physics=phys)
    s2.velocities[1] = [1e-4, 2e-4, 0]
    s2.angular_velocities[1] = [0, 0, 0.5]
    s2.set_dt(0.95 * limit)
    s2.run(20000)
    assert np.all(np.isfinite(s2.positions))


def test_nan_is_reported_not_propagated():
    r = 2.5e-3
    s = sd.System(sd.Sample(np.array([[0, 0, 0.0]]), np.array([r])), temperature_c=-10, gravity=(0, 0, 0))
    s.velocities[0] = [np.nan, 0, 0]
    msg = _run_expect_blowup(s, steps=10)
    assert "non-finite" in msg and "grain 0" in msg


@pytest.mark.parametrize("field", ["external_forces", "external_torques"])
@pytest.mark.parametrize("value", [float("nan"), float("inf")])
def test_a_non_finite_load_is_caught_in_the_step_it_enters(field, value):
    # the gather's kick sums every grain's squared speed and spin and 0 x its coordinates into one
    # probe per chunk (forces.cpp): a NaN or inf in one grain's velocity or spin -- here from a load
    # on the 300th of 600 grains, in its third chunk -- must still stop the run in that step,
    # naming the grain, before the bad value reaches a position
    n, r = 600, 2.5e-3
    pos = np.stack([np.arange(n) * 3 * r, np.zeros(n), np.zeros(n)], axis=1)
    s = sd.System(sd.Sample(pos, np.full(n, r)), gravity=(0, 0, 0), threads=2)
    s.run(5)
    getattr(s, field)[300] = [0.0, value, 0.0]
    with pytest.raises(sd.NumericalInstabilityError, match="grain 300 has a non-finite") as err:
        s.run(10)
    assert "step 6 " in str(err.value)
    assert np.all(np.isfinite(s.positions))
