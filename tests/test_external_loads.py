"""Applied loads (System.external_forces / external_torques) written between calls take effect
in the next call, whichever way it steps: one run(), run() one step at a time, a Loader's
advance. The engine looks once per call whether any load is set and skips both arrays when none
is (system.hpp, note_external_loads), so a load written after steps without one must be seen."""
import numpy as np

import snowdem as sd


def _free_grain():
    return sd.System(sd.Sample(np.zeros((1, 3)), np.full(1, 2.5e-3)), gravity=(0, 0, 0), threads=1)


def test_a_force_set_after_unloaded_steps_accelerates_the_grain_as_f_over_m():
    for how in ("run", "run(1) calls"):
        s = _free_grain()
        s.run(5)  # steps with no load: the arrays are skipped
        assert np.array_equal(s.velocities[0], np.zeros(3))
        F = np.array([2e-3, -1e-3, 5e-4])
        s.external_forces[0] = F
        steps = 40
        if how == "run":
            s.run(steps)
        else:
            for _ in range(steps):
                s.run(1)
        # velocity Verlet from rest: the first half kick uses the force of the step before
        # (unloaded), every later half kick the load; the load's work is booked per step as
        # dt F . v at the half step
        a, h, dt = F / s.masses[0], 0.5 * s.dt, s.dt
        v, work = np.zeros(3), 0.0
        for k in range(steps):
            v = v + (h * a if k > 0 else 0.0)
            work += dt * F @ v
            v = v + h * a
        np.testing.assert_allclose(s.velocities[0], v, rtol=1e-12)
        np.testing.assert_allclose(s.velocities[0], a * (steps - 0.5) * dt, rtol=1e-12)
        np.testing.assert_allclose(s.energy()["external_work"], work, rtol=1e-9)
        # the load removed: one last half kick with it (the force of the step before), then
        # the grain goes on at constant velocity
        s.external_forces[0] = 0.0
        s.run(10)
        np.testing.assert_allclose(s.velocities[0], v + h * a, rtol=1e-12)
        v_free = s.velocities[0].copy()
        s.run(10)
        np.testing.assert_array_equal(s.velocities[0], v_free)


def test_a_torque_set_after_unloaded_steps_spins_the_grain():
    s = _free_grain()
    s.run(5)
    M = np.array([0.0, 0.0, 1e-6])
    s.external_torques[0] = M
    s.run(20)
    I = 0.4 * s.masses[0] * s.radii[0] ** 2  # solid sphere
    np.testing.assert_allclose(s.inertias[0], I, rtol=1e-12)
    # as for the force: the first half kick of the call still has the unloaded torque
    np.testing.assert_allclose(s.angular_velocities[0], M / I * 19.5 * s.dt, rtol=1e-12)


def _compressed(load_before_first_step, load):
    """A small unconfined compression; `load` on the top grain is set either before the System
    first steps or after one unloaded step, just before the Loader advances."""
    rng = np.random.default_rng(3)
    r = 2.5e-3
    pos = np.array([[x, y, z] for z in range(3) for y in range(2) for x in range(2)], float) * 2.02 * r
    pos += rng.uniform(-1e-5, 1e-5, pos.shape)
    s = sd.System(sd.Sample(pos, np.full(len(pos), r)), threads=1)
    top = int(np.argmax(pos[:, 2]))
    if load_before_first_step:
        s.external_forces[top] = load
    loader = sd.Loader(s, "unconfined", 40.0, pos[:, :2].mean(axis=0).tolist() + [0.0], 0.01,
                       sd.wall_material(0.2), sd.wall_material(0.2))
    if not load_before_first_step:
        s.run(1)
        s.external_forces[top] = load
    loader.advance_to_strain(0.002)
    return s


def test_a_load_set_between_calls_reaches_the_loader_steps():
    load = [0.0, 3e-3, -2e-2]
    late = _compressed(False, load)
    unloaded = _compressed(False, [0.0, 0.0, 0.0])
    # the load moved the grains (the Loader's loop saw it) ...
    assert not np.allclose(late.positions, unloaded.positions, rtol=0, atol=1e-12)
    # ... by as much as a load set from the start does, up to the one step it came later
    early = _compressed(True, load)
    drift = np.abs(early.positions - unloaded.positions).max()
    assert np.abs(late.positions - early.positions).max() < 0.2 * drift
