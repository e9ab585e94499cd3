"""The creep interval chosen by the run (creep_interval='auto', docs/numerics.md "Multi-rate
creep"): after each creep update the next spans N = min(16, 2 N_last, floor(1 + 5e-4 / x)) steps,
x the update's largest creep step per step, so that (N - 1) x stays within half the accuracy
limit of multi-rate creep.

Verified here: the intervals a held, relaxing bond goes through are the rule's, computed from the
closed-form Maxwell stress, and its stress is the closed form at every update; on a squeezed cube
whose loads climb past the limit the interval falls to 1 and the largest (N - 1) x stays within
the limit where a fixed N = 8 exceeds it many times, with the plate force within the stated
bound of the per-step run's; a bond sintered inside an interval closes it, so that it creeps
from its formation on, like the per-step run's bond to the bit; two threads give the same bits as
one; a checkpoint between two updates resumes bit for bit; the laws it cannot steer by are
refused; a run whose loads jumped past the limit within an interval is reported.
"""
import math

import numpy as np
import pytest

import snowdem as sd
from snowdem.timescale import CREEP_INTERVAL_LIMIT

from bonded import CREEP_ONLY, bonded_chain, held_pair, maxwell_stress, resumed_beside_uninterrupted, squeezed_cube_force

T_C = -4.0
TARGET = 5e-4  # the rule's (N - 1) x, as docs/numerics.md states it (not read from the engine)


def test_held_bond_goes_through_the_rules_intervals_on_the_closed_form():
    E = sd.ice.youngs_modulus(T_C)
    C = sd.ice.neck_creep_rate(1.0, T_C)
    strain = 4e-4
    sigma0 = E * strain
    x0 = 1.2e-4  # creep step per step at the initial stress: the rule's first limit is 1 + 5e-4 / x0 = 5.17
    s = held_pair(strain, T_C, physics=CREEP_ONLY, creep_interval="auto")
    s.time_scale = x0 / (2 * E * C * sigma0 ** 2) / s.dt
    dtp = s.dt * s.time_scale
    expected_n, seen, trial = 1, [], sigma0
    while s.step_count < 40_000:
        n = s.creep_interval
        assert n == expected_n, (s.step_count, seen)
        s.run(n - 1)
        if n > 1:  # no update before the interval is full
            assert s.bond_arrays()["normal_stress"][0] == trial
        s.run(1)
        after = s.bond_arrays()["normal_stress"][0]
        assert after == pytest.approx(maxwell_stress(sigma0, E, C, s.physical_time), rel=1e-9)
        # the rule, from the trial stress of this update (at a fixed strain: what the last one left)
        x_step = 2 * E * C * dtp * trial ** 2
        limit = 1 + TARGET / x_step
        assert abs(limit - round(limit)) > 1e-9  # not on an integer, where rounding could decide
        expected_n = max(1, min(16, 2 * n, math.floor(limit)))
        seen.append(n)
        trial = after
    # it climbed 1, 2, 4 to the limit, then followed the relaxing stress up to the cap
    assert seen[:4] == [1, 2, 4, 5]
    assert seen[-1] == 16 and sorted(seen) == seen
    assert s.max_creep_split <= TARGET


def test_squeezed_cube_stays_within_the_limit_where_a_fixed_interval_does_not():
    ref, _, one = squeezed_cube_force(1)
    auto, _, s = squeezed_cube_force("auto")
    _, _, eight = squeezed_cube_force(8)
    assert one.max_creep_split == 0.0  # every step: nothing split
    assert eight.max_creep_split > 10 * CREEP_INTERVAL_LIMIT  # the loads climb past what N = 8 allows
    assert 0 < s.max_creep_split <= CREEP_INTERVAL_LIMIT
    assert s.creep_interval == 1  # at the end x per step is above the target: an update every step
    error = np.max(np.abs(auto - ref)) / np.max(np.abs(ref))
    assert 0 < error < 0.2 * s.max_creep_split  # the bound of docs/numerics.md
    _, _, early = squeezed_cube_force("auto", steps=80, every=80)
    assert early.creep_interval == 16  # while the bonds are barely loaded it runs at the cap


def _held_pair_beside_a_sintering_contact(creep_interval, steps_to_form):
    """A bond held at a normal strain of 1e-4 (x = 1e-5 per step, so 'auto' climbs to N = 16) and,
    far from it, two grains pressed together that sinter a bond after steps_to_form steps; all
    grains fixed."""
    r = 2.5e-3
    pos = np.array([[0, 0, 0], [2 * r, 0, 0], [0, 10 * r, 0], [2 * r * 0.9995, 10 * r, 0]])
    sample = sd.Sample(pos, np.full(4, r), bonds=np.array([[0, 1]]), bond_radii=np.array([0.5 * r]))
    E, C = sd.ice.youngs_modulus(T_C), sd.ice.neck_creep_rate(1.0, T_C)
    dt = sd.System(sample, temperature_c=T_C).dt
    S = 1e-5 / (2 * E * C * (E * 1e-4) ** 2) / dt
    s = sd.System(sample, temperature_c=T_C, gravity=(0, 0, 0), physics=dict(CREEP_ONLY, bond_formation=True),
                  creep_interval=creep_interval, time_scale=S, bond_formation_time=steps_to_form * dt * S)
    s.fix([0, 1, 2, 3])
    s.positions[1, 0] = 2 * r * (1 + 1e-4)
    s.invalidate_forces()
    return s


def test_a_bond_formed_within_an_interval_creeps_from_its_formation_on():
    runs = {}
    for interval in ("auto", 1):
        s = _held_pair_beside_a_sintering_contact(interval, steps_to_form=150.5)
        intervals = []
        while s.n_bonds == 1 and s.step_count < 1000:
            intervals.append(s.creep_interval)
            s.run(1)
        runs[interval] = (s, intervals)
    auto, intervals = runs["auto"]
    per_step, _ = runs[1]
    # both formed it in step 151; 'auto' was at N = 16 (updates in steps 15, 31, ..., 143, 159):
    # the bond came 8 steps into an interval
    assert auto.step_count == per_step.step_count == 151 and auto.n_bonds == 2
    assert intervals[15:] == [16] * (151 - 15)
    assert auto.creep_interval == 1  # the interval closed with the step, the new bond starts the rule afresh
    auto.run(1)
    per_step.run(1)
    a, b = auto.bond_arrays(), per_step.bond_arrays()
    assert np.isfinite(a["normal_stress"][1]) and a["normal_stress"][1] < 0  # the contact's compression
    # its first creep update spanned the one step it existed, as in the per-step run
    for field in ("normal_stress", "viscoplastic_normal_strain"):
        assert a[field][1] == b[field][1], field
    # the held bond, updated at the formation (8 steps early), stays on the per-step run's stress:
    # at a fixed strain the exact n = 3 update over two spans equals the two updates in turn, so
    # only round-off separates them
    assert a["normal_stress"][0] == pytest.approx(b["normal_stress"][0], rel=1e-9)


def test_two_threads_choose_the_same_intervals_and_bits():
    f1, _, a = squeezed_cube_force("auto", steps=1200, threads=1, every=1)
    f2, _, b = squeezed_cube_force("auto", steps=1200, threads=2, every=1)
    assert b.threads == 2
    assert f1.tobytes() == f2.tobytes()
    assert a.bond_arrays()["normal_stress"].tobytes() == b.bond_arrays()["normal_stress"].tobytes()
    assert a.creep_interval == b.creep_interval and a.max_creep_split == b.max_creep_split


def test_checkpoint_between_two_updates_resumes_bit_for_bit():
    def fresh():
        return held_pair(1e-4, T_C, physics=dict(CREEP_ONLY, sintering_growth=True), creep_interval="auto",
                         time_scale=2)

    s = fresh()
    s.run(40)
    assert s.creep_interval == 16  # by step 40 at the cap: saved after 43, in the middle of an interval
    a, b = resumed_beside_uninterrupted(fresh, 43, 50)
    assert (a.creep_interval, a.max_creep_split, a.max_creep_step) == (b.creep_interval, b.max_creep_split,
                                                                       b.max_creep_step)


@pytest.mark.parametrize("integrator", ["implicit", "explicit"])
def test_auto_needs_the_exact_cubic_update(integrator):
    with pytest.raises(ValueError, match=f"creep_interval = 'auto' needs creep_integrator = 'exact'.*'{integrator}'"):
        bonded_chain(2, creep_interval="auto", creep_integrator=integrator)
    p = sd.ice.IceParams()
    p.creep_exponent = 4.0
    with pytest.raises(ValueError, match=r"creep_interval = 'auto' .*n = 4"):
        bonded_chain(2, creep_interval="auto", ice=p)


def test_an_unknown_word_is_refused():
    with pytest.raises(ValueError, match=r"creep_interval = 'adaptive' is not allowed.*\[1, 1000\] or 'auto'"):
        bonded_chain(2, creep_interval="adaptive")


def test_a_run_beyond_the_limit_is_reported_for_auto_too():
    # in a brittle run the loads can jump within one interval (validation/creep_interval_pairs.py:
    # one of 24 seeds reached (N - 1) x = 1.02e-3): the check after compression_test then warns,
    # naming 'auto', or raises with strict=True
    from types import SimpleNamespace

    from snowdem.experiment import _check_creep_interval

    over = SimpleNamespace(settings={"max_creep_split": 1.5e-3})
    with pytest.warns(sd.CreepIntervalWarning, match=r"creep_interval = 'auto' ran with \(N - 1\) x up to 0.0015"):
        _check_creep_interval(over, "auto", strict=False)
    with pytest.raises(ValueError, match="creep_interval = 'auto'.*use creep_interval = 1"):
        _check_creep_interval(over, "auto", strict=True)
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error", sd.CreepIntervalWarning)
        _check_creep_interval(SimpleNamespace(settings={"max_creep_split": 0.9e-3}), "auto", strict=True)
