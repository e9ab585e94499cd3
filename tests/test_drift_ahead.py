"""The next step's drift done ahead, in the gather (System::step_with_noted_loads(drift_next)).

Inside one run() call (and inside the Loader's loop) every step but the last lets its gather also
do the next step's first half kick and drift, chunk by chunk while the grains are in cache. It
is the same arithmetic in the same order, so a run in one call must give the same bits as the same
steps taken one call at a time (where no step has a next one to drift for), with every feature
that the drift touches on: rotation and orientations, applied loads and their work, Cundall
damping, moving walls (which the step moves itself, not ahead), neighbour rebuilds, breaking
bonds, the energy checks (a step ending in one does not drift ahead) and two threads.
"""
import numpy as np
import pytest

import snowdem as sd
from bonded import cube_packing, squeezed

STATE = ("positions", "velocities", "angular_velocities", "forces", "torques", "orientations")
LEDGER = ("dissipated_creep", "dissipated_fracture", "dissipated_global_damping", "dissipated_friction",
          "dissipated_contact_damping", "external_work", "wall_work")


def _squeezed_cube(threads, load):
    # 343 grains (2 chunks of 256), weak bonds that break, creep sped up, damping, an energy check
    # every 50 steps, and an applied force and torque on one grain
    pos, radii, bonds = cube_packing(n_side=7)
    system, _ = squeezed(pos, radii, bonds, speed=2.0, temperature_c=-5, threads=threads, dt=4e-7,
                         tensile_strength=2e4, compressive_strength=2e5, time_scale=1e3, local_damping=0.05,
                         energy_check_interval=50)
    if load:
        system.external_forces[10] = [1e-3, 0.0, -2e-3]
        system.external_torques[10] = [0.0, 1e-6, 0.0]
    return system


def _same(a, b):
    for name in STATE:
        assert np.array_equal(np.asarray(getattr(a, name)), np.asarray(getattr(b, name))), name
    ea, eb = a.energy(), b.energy()
    for name in LEDGER:
        assert ea[name] == eb[name], name
    assert a.bond_counts() == b.bond_counts()
    assert a.step_count == b.step_count and a.time == b.time


@pytest.mark.parametrize("threads", [1, 2])
@pytest.mark.parametrize("load", [False, True])
def test_a_run_in_one_call_gives_the_bits_of_single_steps(threads, load):
    whole, single = _squeezed_cube(threads, load), _squeezed_cube(threads, load)
    whole.run(30)
    for _ in range(30):
        single.run(1)
    whole.run(420)  # over several energy checks and neighbour rebuilds
    for _ in range(420):
        single.run(1)
    assert whole.bond_counts()["broken"] > 0  # fracture ran in the fused steps
    if load:
        assert whole.energy()["external_work"] != 0.0
    _same(whole, single)


def test_the_loader_gives_the_bits_of_single_steps():
    # the Loader predicts where the plate will be after a step to know whether it steps again
    # (and so may drift ahead); one step per call never drifts ahead
    def build():
        rng = np.random.default_rng(5)
        r = 2.5e-3
        pos = np.array([[x, y, z] for z in range(4) for y in range(3) for x in range(3)], float) * 2.02 * r
        pos += rng.uniform(-1e-5, 1e-5, pos.shape)
        s = sd.System(sd.Sample(pos, np.full(len(pos), r)), threads=1, energy_check_interval=64)
        loader = sd.Loader(s, "unconfined", 4.0, pos[:, :2].mean(axis=0).tolist() + [0.0], 0.01,
                           sd.wall_material(0.2), sd.wall_material(0.2))
        return s, loader

    (a, la), (b, lb) = build(), build()
    for target in (0.001, 0.003):
        la.advance_to_strain(target)
        steps = 0
        while not lb.advance_towards(target, 1):
            steps += 1
        assert steps > 100
        _same(a, b)
        assert la.strain == lb.strain and la.strain >= target
    assert la.take_peak() == lb.take_peak()


def test_advance_towards_refuses_a_step_count_below_one():
    s = sd.System(sd.Sample(np.zeros((1, 3)), np.array([2.5e-3])), threads=1)
    loader = sd.Loader(s, "unconfined", 40.0, [0.0, 0.0, 0.0], 0.01, sd.wall_material(0.2), sd.wall_material(0.2))
    with pytest.raises(ValueError, match="max_steps = 0"):
        loader.advance_towards(0.01, 0)


def test_a_grain_too_fast_is_named_where_its_step_left_it():
    # the speed check runs at a step's end, after the gather has drifted the next step ahead: a
    # chunk with a grain above max_speed is not drifted (forces.cpp), so the grain the error names
    # stands where its step left it, as in a run of single steps -- here grain 300 of 600, in the
    # second chunk of 256, given 1.5 x max_speed after 5 steps
    n, r = 600, 2.5e-3
    pos = np.stack([np.arange(n) * 3 * r, np.zeros(n), np.zeros(n)], axis=1)
    systems = [sd.System(sd.Sample(pos, np.full(n, r)), gravity=(0, 0, -9.81), threads=2, max_speed=10.0)
               for _ in range(2)]
    for s in systems:
        s.run(5)
        s.velocities[300] = [0.0, 15.0, 0.0]
    fused, single = systems
    for s, steps in ((fused, 10), (single, 1)):
        with pytest.raises(sd.NumericalInstabilityError, match="grain 300 moves at") as err:
            s.run(steps)
        assert "step 6 " in str(err.value)
    chunk = slice(256, 512)  # grain 300's chunk: the step's own state in both
    for name in ("positions", "velocities"):
        assert np.array_equal(np.asarray(getattr(fused, name))[chunk], np.asarray(getattr(single, name))[chunk]), name
    # the other chunks were drifted ahead in the fused run (docs/numerics.md): gravity kicked them
    assert not np.array_equal(np.asarray(fused.velocities)[:256], np.asarray(single.velocities)[:256])
