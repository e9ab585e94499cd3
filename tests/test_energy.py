"""Energy conservation of the integrator and the energy bookkeeping."""
import numpy as np
import pytest

import snowdem as sd


def _elastic_gas(dt_fraction, seed=3, n_side=3):
    """A few Hertz grains, frictionless and elastic, bouncing inside a closed box of plates."""
    rng = np.random.default_rng(seed)
    r = 2.5e-3
    g = np.arange(n_side) * 2.6 * r
    pos = np.array([[x, y, z] for x in g for y in g for z in g]) + 0.02 * r * rng.standard_normal((n_side ** 3, 3))
    s = sd.Sample(pos, np.full(len(pos), r))
    sysm = sd.System(s, contact_law="hertz", temperature_c=-10, gravity=(0, 0, -9.81), friction=0.0,
                     restitution=1.0, timestep_fraction=dt_fraction)
    lo, hi = pos.min(0) - 1.2 * r, pos.max(0) + 1.2 * r
    for axis in range(3):
        n = np.zeros(3)
        n[axis] = 1
        sysm.add_plate(lo, n, friction=0.0)
        sysm.add_plate(hi, -n, friction=0.0)
    sysm.velocities[:] = 0.5 * rng.standard_normal((len(pos), 3))
    sysm.set_dt(dt_fraction * sysm.critical_timestep())
    return sysm


def test_elastic_frictionless_energy_conserved_1e5_steps():
    # dt = 0.1 of the Rayleigh step: about 50 steps per collision at these speeds (0.5 m/s rms)
    sysm = _elastic_gas(0.1)
    e0 = sysm.total_energy()
    v0 = sysm.velocities.copy()
    sysm.run(100_000)
    e1 = sysm.total_energy()
    # the grains collided with each other and with the walls: velocities scrambled
    assert np.linalg.norm(sysm.velocities - v0) > 0.5 * np.linalg.norm(v0)
    assert abs(e1 - e0) / abs(e0) < 1e-4


def test_energy_error_second_order_in_dt():
    # Same physical time at three step sizes: the energy error falls as dt^2.
    errors = []
    fractions = [0.4, 0.2, 0.1]
    for f in fractions:
        sysm = _elastic_gas(f, seed=5, n_side=2)
        e0 = sysm.total_energy()
        T = 0.4 * 5000 * sysm.critical_timestep() / 1.0
        steps = int(round(T / sysm.dt))
        worst = 0.0
        for _ in range(50):
            sysm.run(steps // 50)
            worst = max(worst, abs(sysm.total_energy() - e0))
        errors.append(worst / abs(e0))
    orders = [np.log(errors[k] / errors[k + 1]) / np.log(2.0) for k in range(2)]
    assert all(1.6 < o < 2.6 for o in orders), (errors, orders)


def test_energy_balance_with_friction_and_damping():
    # Frictional, dissipative grains settling under gravity on a plate: the balance
    # (mechanical energy + dissipated - wall work) stays constant.
    rng = np.random.default_rng(9)
    r = 2.5e-3
    pos = np.column_stack([rng.uniform(0, 0.02, 40), rng.uniform(0, 0.02, 40), rng.uniform(0, 0.04, 40)])
    # spread to avoid overlaps
    pos = np.array([[i % 4, (i // 4) % 4, i // 16] for i in range(40)], float) * 2.3 * r + 0.05 * r * rng.random((40, 3))
    s = sd.Sample(pos, np.full(40, r))
    sysm = sd.System(s, contact_law="hertz", temperature_c=-10, friction=0.4, restitution=0.6)
    sysm.add_plate(pos.min(0) - [0, 0, 1.05 * r], (0, 0, 1), friction=0.4, restitution=0.6)
    b0 = sysm.energy_balance()
    sysm.run(40_000)
    e = sysm.energy()
    assert e["dissipated_friction"] > 0 and e["dissipated_contact_damping"] > 0
    drop = -(e["gravitational"] - sysm.energy()["gravitational"])
    scale = e["dissipated_friction"] + e["dissipated_contact_damping"]
    assert abs(sysm.energy_balance() - b0) < 0.03 * scale


@pytest.mark.parametrize("law", ["ice", "hertz"])
@pytest.mark.parametrize("time_scale", [1.0, 50.0])
@pytest.mark.parametrize("theta", [5.0, 20.0, 45.0, 70.0])
def test_oblique_frictional_impact_creates_no_energy(law, time_scale, theta):
    # A frictional grain hitting a plate obliquely, sticking or sliding, in real time or
    # time-scaled: the energy balance (kinetic + stored + dissipated) holds to the first-order
    # accuracy of the friction booking; before the fix of the sliding spring it gained up to 6 %.
    r = 2.5e-3
    s = sd.System(sd.Sample(np.array([[0, 0, r * 1.001]]), np.array([r])), contact_law=law, temperature_c=-10,
                  gravity=(0, 0, 0), time_scale=time_scale, friction=0.3)
    s.add_plate((0, 0, 0), (0, 0, 1), friction=0.3)
    v = 0.3 * time_scale
    s.velocities[0] = [v * np.sin(np.radians(theta)), 0, -v * np.cos(np.radians(theta))]
    s.set_dt(0.05 * s.critical_timestep())
    b0, k0 = s.energy_balance(), s.total_energy()
    s.run(20000)
    assert s.velocities[0, 2] > 0  # it rebounded
    assert abs(s.energy_balance() - b0) < 0.015 * k0
    assert s.total_energy() <= k0 * (1 + 1e-9)  # friction never gives energy back


@pytest.mark.parametrize("omega_dt", [1e-6, 2e-2])
def test_free_spin_orientation_follows_the_scheme_exactly(omega_dt):
    # the first-order update q += dt/2 (0, w) q, renormalised, turns a grain by 2 atan(|w| dt / 2)
    # per step about w. A slow spin takes the renormalisation's series (|e| < 1e-6), a fast one the
    # root; both must give that angle to round-off and keep |q| = 1.
    s = sd.System(sd.Sample(np.zeros((1, 3)), np.array([2.5e-3])), gravity=(0, 0, 0), threads=1)
    axis = np.array([1.0, 2.0, 2.0]) / 3.0
    dt = s.dt
    w = omega_dt / dt
    s.angular_velocities[0] = w * axis
    steps = 2000
    s.run(steps)
    q = s.orientations[0]
    angle = steps * 2.0 * np.arctan(0.5 * omega_dt)
    expected = np.concatenate([[np.cos(angle / 2)], np.sin(angle / 2) * axis])
    assert abs(np.linalg.norm(q) - 1.0) < 1e-14
    assert np.allclose(q, expected, rtol=0, atol=1e-12), (q, expected)


@pytest.mark.parametrize("threads", [1, 2])
def test_orientations_of_many_grains_each_follow_the_scheme(threads):
    # the update runs four grains at a time across each thread's share of grains, with a padded
    # last block: every grain, whichever lane or block it lands in, and whether its block mixes
    # slow spins (series) with a fast one (root), turns by exactly 2 atan(|w| dt / 2) per step
    n = 11
    rng = np.random.default_rng(3)
    pos = np.column_stack([np.arange(n) * 0.02, np.zeros(n), np.zeros(n)])  # far apart: no contacts
    s = sd.System(sd.Sample(pos, np.full(n, 2.5e-3)), gravity=(0, 0, 0), threads=threads)
    axes = rng.normal(size=(n, 3))
    axes /= np.linalg.norm(axes, axis=1)[:, None]
    omega_dt = np.full(n, 1e-6)
    omega_dt[[2, 9]] = 2e-2  # one fast grain in the first block, one in the padded last
    s.angular_velocities[:] = (omega_dt / s.dt)[:, None] * axes
    steps = 500
    s.run(steps)
    q = np.asarray(s.orientations)
    angle = steps * 2.0 * np.arctan(0.5 * omega_dt)
    expected = np.column_stack([np.cos(angle / 2), np.sin(angle / 2)[:, None] * axes])
    assert np.all(np.abs(np.linalg.norm(q, axis=1) - 1.0) < 1e-14)
    assert np.allclose(q, expected, rtol=0, atol=1e-12), np.abs(q - expected).max()


def test_untracked_orientations_change_no_trajectory_and_refuse_to_be_read():
    # orientations are output only: a bonded, rotating cluster runs bit for bit the same without
    # them, and reading them then raises (rather than returning the stale start values)
    from bonded import cube_packing

    pos, radii, bonds = cube_packing(n_side=3)
    sample = sd.Sample(pos, radii, bonds=bonds, bond_radii=np.full(len(bonds), 0.5 * radii.min()))
    runs = {}
    for track in (True, False):
        s = sd.System(sample, temperature_c=-5, dt=4e-7, threads=1, track_orientations=track)
        s.angular_velocities[:] = np.random.default_rng(1).normal(0, 50, (len(pos), 3))
        s.run(300)
        runs[track] = s
    for name in ("positions", "velocities", "angular_velocities", "forces", "torques"):
        assert np.asarray(getattr(runs[True], name)).tobytes() == np.asarray(getattr(runs[False], name)).tobytes(), name
    assert np.abs(np.asarray(runs[True].orientations)[:, 0] - 1.0).max() > 1e-6  # they did turn
    with pytest.raises(RuntimeError, match="track_orientations"):
        runs[False].orientations
