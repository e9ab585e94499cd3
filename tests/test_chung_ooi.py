"""Chung & Ooi (2011) DEM benchmark tests at particle-impact level (Granular Matter 13:643-656,
DOI 10.1007/s10035-011-0277-0), with the Hertz-Mindlin law.

Inputs and reference values as collected in ../shared/reference/verification-cases.md from the
Kratos DEMApplication test suite (DEM3D_chung_ooi_tests, digitised paper curves) and the YADE
scripts of Angelidakis, Chareyre & Caulk (2023). Closed forms: Hertz impact theory
(t_c = 2.868 (m*^2 / (E*^2 R* v))^(1/5)) and rigid-body impulse theory for gross sliding.
"""
import numpy as np
import pytest

import snowdem as sd

from impact import hertz_closed_form, hertz_pair, record_impact


def _peak_overlap(system, dt, steps):
    system.set_dt(dt)
    x0 = system.radii.sum()
    best = 0.0
    for _ in range(steps):
        system.run(1)
        d = system.positions[1, 0] - system.positions[0, 0]
        best = max(best, x0 - d)
    return best


@pytest.mark.parametrize("material,E,nu,rho", [
    ("glass", 4.8e10, 0.20, 2800.0),      # Test 1, glass (reference F_max 10.70 kN, t_c 40.3-40.5 us)
    ("limestone", 2.0e10, 0.25, 2500.0),  # Test 1, limestone (closed form only)
])
def test_1_elastic_normal_impact_two_spheres(material, E, nu, rho):
    R, v = 0.010, 10.0
    sysm = hertz_pair(E, nu, rho, R)
    sysm.velocities[0] = [v, 0, 0]
    sysm.velocities[1] = [-v, 0, 0]
    m = rho * 4 / 3 * np.pi * R ** 3
    F_ref, d_ref, tc_ref = hertz_closed_form(E / (2 * (1 - nu ** 2)), R / 2, m / 2, 2 * v)
    dt = tc_ref / 2000
    t, F = record_impact(sysm, dt, 4000)
    tc = t[-1] - t[0] + dt
    assert F.max() == pytest.approx(F_ref, rel=0.01)
    assert tc == pytest.approx(tc_ref, rel=0.01)
    if material == "glass":
        # digitised paper curve (Kratos benchmark1_graph2.dat): 10.70 kN, contact ends ~40.48 us
        assert F.max() == pytest.approx(10.70e3, rel=0.01)
        assert tc == pytest.approx(40.48e-6, rel=0.01)
    # peak overlap on a fresh pair
    sysm = hertz_pair(E, nu, rho, R)
    sysm.velocities[0] = [v, 0, 0]
    sysm.velocities[1] = [-v, 0, 0]
    assert _peak_overlap(sysm, dt, 2200) == pytest.approx(d_ref, rel=0.01)
    # elastic: the spheres leave with their approach speed
    assert sysm.velocities[0, 0] == pytest.approx(-v, rel=1e-3)


@pytest.mark.parametrize("material,E,nu,rho,F_digitised", [
    ("Al alloy", 7.0e10, 0.30, 2699.0, 11.357e3),  # Test 2 (benchmark2_graph2.dat peak)
    ("Mg alloy", 4.0e10, 0.35, 1800.0, None),
])
def test_2_elastic_normal_impact_sphere_wall(material, E, nu, rho, F_digitised):
    R, v = 0.10, 0.2
    s = sd.Sample(np.array([[0.0, 0.0, R + 1e-7]]), np.array([R]))
    sysm = sd.System(s, contact_law="hertz", temperature_c=-10, gravity=(0, 0, 0), youngs_modulus=E,
                     poisson_ratio=nu, density=rho, friction=0.0)
    wall = sysm.add_plate((0, 0, 0), (0, 0, 1), friction=0.0)  # rigid
    sysm.velocities[0] = [0, 0, -v]
    m = rho * 4 / 3 * np.pi * R ** 3
    F_ref, d_ref, tc_ref = hertz_closed_form(E / (1 - nu ** 2), R, m, v)
    dt = tc_ref / 2000
    t, F = record_impact(sysm, dt, 4000, wall=wall)
    assert F.max() == pytest.approx(F_ref, rel=0.01)
    assert t[-1] - t[0] + dt == pytest.approx(tc_ref, rel=0.01)
    if F_digitised:
        assert F.max() == pytest.approx(F_digitised, rel=0.01)
        assert t[-1] - t[0] + dt == pytest.approx(727.5e-6, rel=0.01)
    assert sysm.velocities[0, 2] == pytest.approx(v, rel=1e-3)


@pytest.mark.parametrize("material,E,nu,rho", [("Al oxide", 3.8e11, 0.23, 4000.0),
                                               ("cast iron", 1.0e11, 0.25, 7000.0)])
@pytest.mark.parametrize("e", [0.2, 0.4, 0.6, 0.8, 1.0])
def test_3_normal_impact_restitution(material, E, nu, rho, e):
    # R = 2.5 mm, v = 3.9 m/s onto a rigid wall, mu = 0; rebound ratio = input e within 1e-3
    # (the absolute tolerance of Kratos' Chung_Ooi_test_3.py)
    R, v = 2.5e-3, 3.9
    s = sd.Sample(np.array([[0.0, 0.0, R + 1e-8]]), np.array([R]))
    sysm = sd.System(s, contact_law="hertz", temperature_c=-10, gravity=(0, 0, 0), youngs_modulus=E,
                     poisson_ratio=nu, density=rho, friction=0.0)
    sysm.add_plate((0, 0, 0), (0, 0, 1), friction=0.0, restitution=e)
    sysm.velocities[0] = [0, 0, -v]
    m = rho * 4 / 3 * np.pi * R ** 3
    _, _, tc = hertz_closed_form(E / (1 - nu ** 2), R, m, v)
    sysm.set_dt(tc / 1000)
    sysm.run(3000)
    assert sysm.velocities[0, 2] / v == pytest.approx(e, abs=1e-3)


# Test 4: Al oxide sphere, |v| = 3.9 m/s at angle theta from the normal, mu = 0.092, e_n = 0.98.
# Digitised tangential restitution e_t = v_t'/v_t (Kratos test4_data/paper_data/benchmark4_graph1_ref.dat,
# after Kharaz, Gorham & Salman 2001).
E_T_DIGITISED = [(5.17, 0.948), (10.16, 0.687), (14.99, 0.624), (20.06, 0.616), (25.05, 0.634),
                 (30.12, 0.684), (35.03, 0.737), (40.02, 0.781), (50.0, 0.845), (59.98, 0.893),
                 (69.96, 0.932), (80.02, 0.966), (85.01, 0.983)]


def _oblique_impact(theta_deg, mu=0.092, e=0.98, R=2.5e-3, v=3.9, E=3.8e11, nu=0.23, rho=4000.0):
    s = sd.Sample(np.array([[0.0, 0.0, R + 1e-8]]), np.array([R]))
    sysm = sd.System(s, contact_law="hertz", temperature_c=-10, gravity=(0, 0, 0), youngs_modulus=E,
                     poisson_ratio=nu, density=rho, friction=mu)
    sysm.add_plate((0, 0, 0), (0, 0, 1), friction=mu, restitution=e)
    th = np.radians(theta_deg)
    vt, vn = v * np.sin(th), v * np.cos(th)
    sysm.velocities[0] = [vt, 0, -vn]
    m = rho * 4 / 3 * np.pi * R ** 3
    _, _, tc = hertz_closed_form(E / (1 - nu ** 2), R, m, vn)
    sysm.set_dt(tc / 1000)
    sysm.run(2500)
    return sysm.velocities[0].copy(), sysm.angular_velocities[0].copy(), vt, vn


# Kratos' own Hertz-Mindlin DEM result for the same case (test4_data/
# benchmark4_dt_2e-08_tangential_restitution_coefficient_list_data.dat), theta in degrees.
E_T_KRATOS_DEM = {5: 0.85405519, 10: 0.71177037, 15: 0.63327158, 20: 0.62190916, 25: 0.63967775,
                  30: 0.68590534, 35: 0.74085308, 40: 0.78374858, 50: 0.84773964, 60: 0.89523584,
                  70: 0.93395496, 80: 0.96800427, 85: 0.98412447}


@pytest.mark.parametrize("theta,e_t_ref", E_T_DIGITISED)
def test_4_oblique_impact_tangential_restitution(theta, e_t_ref):
    vel, w, vt, vn = _oblique_impact(theta)
    e_t = vel[0] / vt
    # Against the digitised curve: 0.03 absolute (digitising plus the spread between codes).
    # Known deviation at 5.17 deg: the digitised point is 0.948, Hertz-Mindlin DEM gives less
    # (Kratos 0.854, snowdem 0.884): the no-slip tangential spring is stiffer than the
    # measured contact at the smallest angle. Tolerance 0.07 there, stated, not hidden.
    tol = 0.07 if theta < 7 else 0.03
    assert e_t == pytest.approx(e_t_ref, abs=tol)
    mu, e, R = 0.092, 0.98, 2.5e-3
    if np.tan(np.radians(theta)) >= 3.5 * mu * (1 + e) * 1.05:
        # gross sliding: rigid-body impulse theory, exact up to the finite contact time
        assert e_t == pytest.approx(1 - mu * (1 + e) * vn / vt, rel=0.01)
        assert abs(w[1]) == pytest.approx(2.5 * mu * (1 + e) * vn / R, rel=0.01)
    assert vel[2] / vn == pytest.approx(e, abs=2e-3)


@pytest.mark.parametrize("theta", sorted(E_T_KRATOS_DEM))
def test_4_oblique_impact_matches_kratos_dem(theta):
    vel, _, vt, _ = _oblique_impact(theta)
    assert vel[0] / vt == pytest.approx(E_T_KRATOS_DEM[theta], abs=0.035)


@pytest.mark.parametrize("omega0", [0.17498, 1.15470, 3.46410, 22.86010])
def test_7_opposite_spins_do_not_slip(omega0):
    # Two identical Al-alloy spheres (R = 0.1 m, +-0.2 m/s, mu = 0.4, e = 0.5) with opposite
    # spins omega0: the contact surfaces move together, so spins and tangential velocities are
    # unchanged (Kratos benchmark7_graph2.dat: final omega = initial omega).
    R = 0.1
    sysm = hertz_pair(7.0e10, 0.33, 2700.0, R, mu=0.4, e=0.5, gap=1e-6)
    sysm.velocities[0] = [0.2, 0, 0]
    sysm.velocities[1] = [-0.2, 0, 0]
    sysm.angular_velocities[0] = [0, omega0, 0]
    sysm.angular_velocities[1] = [0, -omega0, 0]
    sysm.set_dt(2e-7)
    sysm.run(6000)
    assert sysm.angular_velocities[0, 1] == pytest.approx(omega0, rel=1e-9)
    assert sysm.angular_velocities[1, 1] == pytest.approx(-omega0, rel=1e-9)
    assert abs(sysm.velocities[0, 2]) < 1e-12 and abs(sysm.velocities[0, 1]) < 1e-12
    assert sysm.velocities[0, 0] < 0  # rebounded


def _wall_impact(R, E, nu, rho, vn, vt, omega_y, mu, e):
    s = sd.Sample(np.array([[0.0, 0.0, R * (1 + 1e-6)]]), np.array([R]))
    sysm = sd.System(s, contact_law="hertz", temperature_c=-10, gravity=(0, 0, 0), youngs_modulus=E,
                     poisson_ratio=nu, density=rho, friction=mu)
    sysm.add_plate((0, 0, 0), (0, 0, 1), friction=mu, restitution=e)
    sysm.velocities[0] = [vt, 0, -vn]
    sysm.angular_velocities[0] = [0, omega_y, 0]
    m = rho * 4 / 3 * np.pi * R ** 3
    _, _, tc = hertz_closed_form(E / (1 - nu ** 2), R, m, vn)
    sysm.set_dt(tc / 1000)
    sysm.run(2500)
    return sysm.velocities[0].copy(), sysm.angular_velocities[0].copy()


@pytest.mark.parametrize("x", [8.0, 12.0, 20.0, 40.0])
def test_5_oblique_impact_gross_sliding(x):
    # Chung & Ooi test 5: steel sphere R = 10 um, v_n = 5 m/s, mu = 0.3, e = 1, tangential speed
    # x = V_st / (mu V_cn). In gross sliding (x >= 7 (1+e)/2) impulse theory gives the recoil
    # V'_st/(mu V_cn) = x - (1+e) and the spin R w'/(mu V_cn) = -(5/2)(1+e). (Reference curves
    # not read: the analytic branch is the check.)
    R, vn, mu, e = 1e-5, 5.0, 0.3, 1.0
    vel, w = _wall_impact(R, 2.08e11, 0.3, 7850.0, vn, x * mu * vn, 0.0, mu, e)
    assert vel[0] / (mu * vn) == pytest.approx(x - (1 + e), rel=0.01)
    assert w[1] * R / (mu * vn) == pytest.approx(2.5 * (1 + e), rel=0.01)  # +x slip spins the sphere about +y


@pytest.mark.parametrize("tan_theta", [3.0, 5.0, 10.0])
def test_6_impact_with_spin_gross_sliding(tan_theta):
    # Chung & Ooi test 6: Al-alloy sphere R = 0.1 m, v_n = 0.2 m/s, no tangential translation,
    # spin giving the contact point the speed v_t = v_n tan(theta); mu = 0.4, e = 0.5. With
    # chi = 3.5 mu (1+e) v_n / v_t < 1 the contact slides throughout, and the contact point's
    # tangential restitution is beta = -(v_t' - w' R ... ) / v_t = chi - 1 (Kratos' definition).
    R, vn, mu, e = 0.1, 0.2, 0.4, 0.5
    vt = vn * tan_theta
    chi = 3.5 * mu * (1 + e) * vn / vt
    assert chi < 1
    # contact point at -R z: u = v + w x (-R z) = (v_x - w_y R, ...); spin w_y = -vt / R gives u_x = vt
    vel, w = _wall_impact(R, 7.0e10, 0.33, 2700.0, vn, 0.0, -vt / R, mu, e)
    u_after = vel[0] - w[1] * R
    beta = -u_after / vt
    assert beta == pytest.approx(chi - 1, abs=0.01)
    assert vel[2] / vn == pytest.approx(e, abs=0.01)


def test_restitution_to_damping_map_round_trips_and_repeats_exactly():
    # the damping ratio solved for a restitution gives that restitution back when the impact is
    # integrated again; asked again (in another order), the kept answers are the same bit for bit
    # and still belong to their own restitution
    from snowdem import _core
    es = [0.3, 0.75, 0.5, 0.95, 0.1]
    first = [_core.hertz_beta_for_restitution(e) for e in es]
    assert all(b2 > b1 for b1, b2 in zip(sorted(first), sorted(first)[1:]))  # distinct
    for e, beta in zip(es, first):
        assert _core.hertz_restitution_for_beta(beta) == pytest.approx(e, abs=1e-9)
    again = {e: _core.hertz_beta_for_restitution(e) for e in reversed(es)}
    assert [again[e] for e in es] == first
    assert _core.hertz_beta_for_restitution(1.0) == 0.0
    with pytest.raises(ValueError, match="restitution"):
        _core.hertz_beta_for_restitution(0.0)
