"""Bonded grains against elasticity and beam theory (bond law: paper eqs. 11-15, with the
constitutive matrix of eq. 13 corrected to sigma = E eps, tau = G gamma; docs/physics.md)."""
import numpy as np
import pytest

import snowdem as sd

from bonded import bonded_chain, relax_to_rest, section

R = 2.5e-3
RB = 0.5 * R
L = 2 * R
ELASTIC = {"creep": False, "fracture": False, "sintering_growth": False}


def _moduli():
    return sd.ice.youngs_modulus(-10.0), sd.ice.shear_modulus(-10.0)


def test_axial_stiffness_EA_over_L():
    s = bonded_chain(2, physics=ELASTIC, local_damping=0.7)
    s.fix(0)
    P = 0.02
    s.external_forces[1] = [P, 0, 0]
    assert relax_to_rest(s)
    E, _ = _moduli()
    A, _, _ = section(RB)
    k = P / (s.positions[1, 0] - L)
    assert k == pytest.approx(E * A / L, rel=1e-3)


def _kinematic_pair(v=(0, 0, 0), w=(0, 0, 0), steps=200):
    """Both grains kinematic: grain 1 moves with a prescribed velocity for `steps` steps."""
    s = bonded_chain(2, physics=ELASTIC)
    s.fix([0, 1])
    s.velocities[1] = v
    s.angular_velocities[1] = w
    s.run(steps)
    return s, steps * s.dt


def test_shear_stiffness_GA_over_L():
    v = 1e-4
    s, t = _kinematic_pair(v=(0, v, 0))
    _, G = _moduli()
    A, _, _ = section(RB)
    b = s.bond_arrays()
    u = v * t
    # shear force on the bond from the stored shear stress; and on the grains
    assert b["shear_stress"][0] * A / u == pytest.approx(G * A / L, rel=1e-3)
    assert abs(s.forces[1, 1]) / u == pytest.approx(G * A / L, rel=2e-3)


@pytest.mark.parametrize("kernel", ["scalar", "auto"])
def test_shear_force_acts_at_the_neck_between_unequal_grains(monkeypatch, kernel):
    # the neck sits at r_i / (r_i + r_j) of the centre distance from grain i, so a shear force F
    # turns grain i by l_i F and grain j by l_j F (fails if the lever is taken as half the distance)
    monkeypatch.setenv("SNOWDEM_BOND_KERNEL", kernel)
    ri, rj = 2e-3, 3e-3
    pos = np.array([[0.0, 0, 0], [ri + rj, 0, 0]])
    sample = sd.Sample(pos, np.array([ri, rj]), bonds=np.array([[0, 1]]), bond_radii=np.array([0.5 * ri]))
    s = sd.System(sample, temperature_c=-10.0, gravity=(0, 0, 0), dt=2e-8,
                  physics={"fracture": False, "sintering_growth": False})
    s.fix([0, 1])
    s.velocities[1] = [0, 1e-4, 0]
    s.run(50)
    Fy, d = s.forces[0, 1], s.positions[1, 0] - s.positions[0, 0]
    assert Fy > 0  # grain 0 is pulled after grain 1
    # neither grain turns, so the neck carries no bending or torsion moment: the torques are the
    # shear force times each grain's lever
    assert not np.any(s.angular_velocities)
    lever_i = ri / (ri + rj)
    assert s.torques[0, 2] == pytest.approx(lever_i * d * Fy, rel=1e-6)
    assert s.torques[1, 2] == pytest.approx((1 - lever_i) * d * Fy, rel=1e-6)


def test_torsion_stiffness_GJ_over_L():
    w = 0.05
    s, t = _kinematic_pair(w=(w, 0, 0))
    _, G = _moduli()
    _, _, J = section(RB)
    phi = w * t
    b = s.bond_arrays()
    M = b["torsion_stress"][0] * J / RB
    assert M / phi == pytest.approx(G * J / L, rel=1e-3)
    assert abs(s.torques[1, 0]) / phi == pytest.approx(G * J / L, rel=1e-3)


def test_bending_stiffness_EI_over_L():
    w = 0.05
    s, t = _kinematic_pair(w=(0, 0, w))
    E, _ = _moduli()
    _, I, _ = section(RB)
    phi = w * t
    b = s.bond_arrays()
    M = b["bending_stress"][0] * I / RB
    assert M / phi == pytest.approx(E * I / L, rel=1e-3)


def _cantilever(n_bonds, r, rb, load=None, moment=None, torque=None):
    s = bonded_chain(n_bonds + 1, r=r, rb_ratio=rb / r, physics=ELASTIC, local_damping=0.8)
    s.fix(0)  # clamped: grain 0 neither moves nor rotates
    if load is not None:
        s.external_forces[-1] = [0, 0, load]
    if moment is not None:
        s.external_torques[-1] = [0, -moment, 0]
    if torque is not None:
        s.external_torques[-1] = [torque, 0, 0]
    assert relax_to_rest(s, max_steps=3_000_000, vtol=1e-10)
    return s


@pytest.mark.parametrize("n_bonds", [10])
def test_cantilever_tip_load_euler_bernoulli(n_bonds):
    # chain of 11 grains, r = 2.5 mm, L = 10 x 5 mm = 5 cm between the clamp and the tip centres
    r, rb = R, 0.5 * R
    Lb = n_bonds * 2 * r
    E, G = _moduli()
    A, I, _ = section(rb)
    P = 1e-3
    s = _cantilever(n_bonds, r, rb, load=P)
    delta = s.positions[-1, 2]
    exact = P * Lb ** 3 / (3 * E * I)
    assert delta == pytest.approx(exact, rel=0.02)
    # the discrete chain: sum of bond rotations plus the bond shear springs (exact for the model)
    discrete = P * (2 * r) ** 3 / (E * I) * (n_bonds ** 3 / 3 - n_bonds / 12) + P * Lb / (G * A)
    assert delta == pytest.approx(discrete, rel=1e-3)


def test_cantilever_error_shrinks_with_refinement():
    # same beam (L = 5 cm, neck radius 0.5 mm), discretised by 5, 10 and 20 bonds
    Lb, rb = 0.05, 0.5e-3
    E, _ = _moduli()
    _, I, _ = section(rb)
    P = 1e-5
    errors = []
    for nb in (5, 10, 20):
        r = Lb / (2 * nb)
        s = _cantilever(nb, r, rb, load=P)
        errors.append(abs(s.positions[-1, 2] / (P * Lb ** 3 / (3 * E * I)) - 1))
    assert errors[0] > errors[1] > errors[2]
    assert errors[2] < 0.01


def test_cantilever_tip_moment_rotation():
    n, r, rb = 10, R, 0.5 * R
    E, _ = _moduli()
    _, I, _ = section(rb)
    M = 2e-6
    s = _cantilever(n, r, rb, moment=M)
    Lb = n * 2 * r
    # rotation of the tip grain: integrate its angular velocity history -> use the bond strains
    b = s.bond_arrays()
    theta = np.sum(b["bending_stress"] / E * (2 * r) / rb)  # sum of bond rotations
    assert theta == pytest.approx(M * Lb / (E * I), rel=1e-3)
    assert abs(s.positions[-1, 2]) == pytest.approx(M * Lb ** 2 / (2 * E * I), rel=0.02)


def test_twist_under_tip_torque():
    n, r, rb = 10, R, 0.5 * R
    _, G = _moduli()
    _, _, J = section(rb)
    T = 2e-6
    s = _cantilever(n, r, rb, torque=T)
    b = s.bond_arrays()
    twist = np.sum(b["torsion_stress"] / G * (2 * r) / rb)
    assert twist == pytest.approx(T * n * 2 * r / (G * J), rel=1e-3)


def test_axial_wave_speed_along_chain():
    # Free chain of N grains; lowest axial mode of the discrete chain:
    # omega_1 = 2 sqrt(k/m) sin(pi / (2 N)), k = E A / L; long-wave speed c = L sqrt(k/m).
    N = 40
    s = bonded_chain(N, physics=ELASTIC)
    E, _ = _moduli()
    A, _, _ = section(RB)
    m = s.masses[0]
    k = E * A / L
    omega = 2 * np.sqrt(k / m) * np.sin(np.pi / (2 * N))
    amp = 1e-3
    s.velocities[:, 0] = amp * np.cos(np.pi * (np.arange(N) + 0.5) / N)  # mode shape in velocity
    # period from the sign changes of the end grain's velocity
    crossings, prev, t_prev = [], s.velocities[0, 0], 0.0
    while len(crossings) < 5:
        s.run(5)
        v = s.velocities[0, 0]
        if (v > 0) != (prev > 0):
            crossings.append(s.time - 5 * s.dt * abs(v) / (abs(v) + abs(prev)))
        prev = v
    period = 2 * np.mean(np.diff(crossings))
    assert 2 * np.pi / period == pytest.approx(omega, rel=2e-3)
    c_model = omega / (np.pi / (N * L))
    c_continuum = L * np.sqrt(k / m)
    assert c_model == pytest.approx(c_continuum, rel=0.01)
