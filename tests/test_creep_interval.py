"""Multi-rate creep (System option creep_interval = N): the bonds' creep, the pressure melting
that feeds it and the neck growth it drives are updated every N steps over the physical time
since the last update; elasticity, forces and fracture every step (docs/numerics.md).

Verified here: at a fixed strain the update over N steps is the closed-form Maxwell relaxation
(the exact update composes), under loading the scheme converges at first order in (N - 1) with
the error constant the docs state (a single bond, and the plate force of a squeezed bonded cube),
System.max_creep_step is the x of the first update, a checkpoint taken between two creep updates
resumes bit for bit (and one of the previous version loads), and bad values are refused. The vectorised kernels' bit-identity to the scalar one with
N > 1 is in test_bond_kernel.py, neck growth (eq. 16) with N > 1 in test_bond_creep.py.
"""
import struct

import numpy as np
import pytest

import snowdem as sd

from bonded import (CREEP_ONLY, bonded_chain, fnv1a, held_pair, maxwell_stress as _maxwell,
                    resumed_beside_uninterrupted, squeezed_cube_force)

R = 2.5e-3
RB = 0.5 * R
L = 2 * R
NO_GROWTH = CREEP_ONLY
T_C = -4.0


def _held_pair(strain, N, physics=NO_GROWTH, **kw):
    return held_pair(strain, T_C, r=R, physics=physics, creep_interval=N, **kw)


def test_held_bond_follows_the_closed_form_at_every_creep_update():
    E = sd.ice.youngs_modulus(T_C)
    C = sd.ice.neck_creep_rate(1.0, T_C)
    strain, N = 4e-4, 10
    sigma0 = E * strain
    tau = 1.0 / (2 * E * C * sigma0 ** 2)
    s = _held_pair(strain, N)
    s.time_scale = (tau / 100) / s.dt  # 400 steps span 4 tau
    for update in range(40):
        s.run(N - 1)  # between updates the strain and so the stress stand still
        between = s.bond_arrays()["normal_stress"][0]
        expected_before = _maxwell(sigma0, E, C, update * N * s.dt * s.time_scale)
        assert between == pytest.approx(expected_before, rel=1e-9)
        s.run(1)  # the update spans the N steps' physical time
        assert s.bond_arrays()["normal_stress"][0] == pytest.approx(_maxwell(sigma0, E, C, s.physical_time), rel=1e-9)
    sig = s.bond_arrays()["normal_stress"][0]
    assert sig < 0.5 * sigma0  # relaxed appreciably (sigma0 / 3 at 4 tau)
    released = 0.5 * (sigma0 ** 2 - sig ** 2) / E * np.pi * RB ** 2 * L
    assert s.energy()["dissipated_creep"] == pytest.approx(released, rel=1e-6)


def test_time_with_creep_switched_off_is_not_relaxed():
    # N = 4: updates in steps 4, 8, 12, 16 (counting from 1). Creep on for steps 1-2, off for
    # 3-12 (set_physics), on again from 13: the update of step 16 relaxes the 6 steps with creep
    # on (2 gathered before the switch, 4 after), none of the 10 without
    E = sd.ice.youngs_modulus(T_C)
    C = sd.ice.neck_creep_rate(1.0, T_C)
    strain = 4e-4
    sigma0 = E * strain
    s = _held_pair(strain, 4, time_scale=1e5)
    dt_phys = s.dt * s.time_scale
    s.run(2)
    s.physics = {"creep": False}
    s.run(10)
    assert s.bond_arrays()["normal_stress"][0] == pytest.approx(sigma0, rel=1e-12)  # nothing relaxed yet
    s.physics = {"creep": True}
    s.run(4)
    assert s.bond_arrays()["normal_stress"][0] == pytest.approx(_maxwell(sigma0, E, C, 6 * dt_phys), rel=1e-9)
    assert s.bond_arrays()["normal_stress"][0] != pytest.approx(_maxwell(sigma0, E, C, 16 * dt_phys), rel=1e-6)


def test_largest_creep_step_is_the_trial_stress_one():
    # x = 2 E C dt_phys s_tr^2 of the first update, over the N steps it spans; later updates of a
    # relaxing bond have smaller ones
    E = sd.ice.youngs_modulus(T_C)
    C = sd.ice.neck_creep_rate(1.0, T_C)
    strain, N = 4e-4, 10
    s = _held_pair(strain, N, time_scale=1e5)
    assert s.max_creep_step == 0.0
    s.run(N - 1)
    assert s.max_creep_step == 0.0  # no creep update yet
    s.run(1)
    x = 2 * E * C * N * s.dt * s.time_scale * (E * strain) ** 2
    assert s.max_creep_step == pytest.approx(x, rel=1e-9)
    s.reset_max_creep_step()
    s.run(N)
    assert 0 < s.max_creep_step < x
    assert np.isnan(_held_pair(strain, 1, creep_integrator="implicit").max_creep_step)


def _pulled_pair_history(N, steps=4000, record=16):
    """A bond stretched at a constant rate to 4e-4 over the run, with creep strong enough that the
    run spans one relaxation time at the final stress (x = 2 E C dt_phys sigma^2 = 2.5e-4 per step
    there). The normal stress every `record` steps (a multiple of every N used)."""
    E = sd.ice.youngs_modulus(T_C)
    C = sd.ice.neck_creep_rate(1.0, T_C)
    s = bonded_chain(2, temperature_c=T_C, physics=NO_GROWTH, creep_interval=N)
    s.fix([0, 1])
    dt = s.dt
    s.velocities[1, 0] = 4e-4 * L / (steps * dt)
    s.invalidate_forces()
    sigma_end = E * 4e-4
    s.time_scale = 1.0 / (2 * E * C * sigma_end ** 2) / (steps * dt)
    x_end = 2 * E * C * dt * s.time_scale * sigma_end ** 2
    hist = []
    for _ in range(steps // record):
        s.run(record)
        hist.append(s.bond_arrays()["normal_stress"][0])
    return np.array(hist), x_end


def test_loaded_bond_converges_at_first_order_in_the_interval():
    ref, x = _pulled_pair_history(1)
    assert x == pytest.approx(2.5e-4, rel=1e-9)
    assert ref[-1] < 0.95 * sd.ice.youngs_modulus(T_C) * 4e-4  # creep took a visible part of the load
    errs = {}
    for N in (2, 4, 8, 16):
        hist, _ = _pulled_pair_history(N)
        errs[N] = np.max(np.abs(hist - ref)) / np.max(np.abs(ref))
        # the error constant of docs/numerics.md: 0.2 (N - 1) x of the largest stress
        assert 0.15 < errs[N] / ((N - 1) * x) < 0.25, (N, errs[N])
    # first order: proportional to N - 1 (1, 3, 7, 15)
    for a, b in ((2, 4), (4, 8), (8, 16)):
        assert errs[b] / errs[a] == pytest.approx((b - 1) / (a - 1), rel=0.05)


def test_checkpoint_between_two_creep_updates_resumes_bit_for_bit():
    def fresh():
        return _held_pair(4e-4, 5, physics=dict(NO_GROWTH, sintering_growth=True), time_scale=1e4)

    resumed_beside_uninterrupted(fresh, 13, 12)  # saved with 3 steps of creep time pending


def test_checkpoint_of_the_previous_version_resumes_with_nothing_pending():
    # version 4 ended before the pending creep time and the largest creep step: the version-5
    # fixture's bytes without them, re-summed, resume as the version-5 bytes do, bit for bit (its
    # run had creep every step, so nothing was pending), and so as the version-5 build ran on (to
    # round-off since session 15, checkpoint_v5.assert_runs_on_as_recorded); since session 12 the
    # bond records of both are converted on reading (tests/checkpoint_v5.py)
    import checkpoint_v5

    ref = np.load(checkpoint_v5.FIXTURE)
    v5 = ref["state"].tobytes()
    magic, version = struct.unpack_from("<QI", v5)
    assert version == 5
    body = bytearray(v5[:-24])  # without the pending creep time, the largest creep step and the checksum
    struct.pack_into("<I", body, 8, 4)
    v4 = bytes(body) + struct.pack("<Q", fnv1a(body))
    b = checkpoint_v5.build()
    b.load_state(v4)
    assert b.max_creep_step == 0.0  # not in version 4
    b.run(checkpoint_v5.STEPS)
    a = checkpoint_v5.build()
    a.load_state(v5)
    a.run(checkpoint_v5.STEPS)
    from_v4, from_v5 = checkpoint_v5.record(b), checkpoint_v5.record(a)
    for k, v in from_v4.items():
        assert np.array_equal(v, from_v5[k]), k
    checkpoint_v5.assert_runs_on_as_recorded(from_v4, ref)


@pytest.mark.parametrize("value", [0, -3, 1001])
def test_interval_out_of_range_is_refused(value):
    with pytest.raises(ValueError, match=r"creep_interval = .*\[1, 1000\]"):
        bonded_chain(2, creep_interval=value)


def test_interval_that_is_not_an_integer_is_refused():
    with pytest.raises(TypeError, match="creep_interval"):
        bonded_chain(2, creep_interval=2.5)


@pytest.mark.parametrize("integrator", ["implicit", "explicit"])
def test_interval_needs_the_exact_update(integrator):
    with pytest.raises(ValueError, match=f"creep_interval = 4 needs creep_integrator = 'exact'.*'{integrator}'"):
        bonded_chain(2, creep_interval=4, creep_integrator=integrator)
    p = sd.ice.IceParams()
    p.creep_law = "sinh"
    with pytest.raises(ValueError, match="creep_interval = 4 .*sinh"):
        bonded_chain(2, creep_interval=4, ice=p)
    bonded_chain(2, creep_interval=1, creep_integrator=integrator)  # every step: any integrator


def test_plate_force_of_a_squeezed_bonded_cube_converges_at_first_order():
    ref, x_max, _ = squeezed_cube_force(1)
    assert x_max > 1e-3  # creep is strong in the most loaded bonds
    errs = {N: np.max(np.abs(squeezed_cube_force(N)[0] - ref)) / np.max(np.abs(ref)) for N in (2, 4, 8)}
    for N, e in errs.items():
        assert 0 < e < 0.2 * (N - 1) * x_max  # within the bound of docs/numerics.md (a single bond's)
    per_step = [errs[N] / (N - 1) for N in (2, 4, 8)]
    assert max(per_step) < 1.3 * min(per_step), errs  # proportional to N - 1
