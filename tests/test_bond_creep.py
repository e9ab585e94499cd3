"""Creep of bonds (eqs. 2-3, 10, 12), its stable integration, and neck growth (eq. 16).

A stretched bond between two held grains relaxes as the power-law Maxwell element
  d sigma/dt = -E C sigma^n  =>  sigma(t) = sigma0 [1 + (n-1) E C sigma0^(n-1) t]^(-1/(n-1)),
with C = (2/9) A(T) F the uniaxial coefficient of Glen's law (n = 3) times the neck creep
enhancement F (IceParams.neck_creep_enhancement).
"""
import math

import numpy as np
import pytest

import snowdem as sd

from bonded import CREEP_ONLY, bonded_chain, held_pair, maxwell_stress as _maxwell, relax_to_rest, section

R = 2.5e-3
RB = 0.5 * R
L = 2 * R
NO_GROWTH = CREEP_ONLY


def _held_pair(strain, temperature_c, physics=NO_GROWTH, **kw):
    return held_pair(strain, temperature_c, r=R, physics=physics, **kw)


@pytest.mark.parametrize("temperature_c", [-4.0, -10.0, -16.0])
@pytest.mark.parametrize("step_factor", [1, 100])
def test_relaxation_at_constant_strain_matches_closed_form(temperature_c, step_factor):
    E = sd.ice.youngs_modulus(temperature_c)
    C = sd.ice.neck_creep_rate(1.0, temperature_c)  # C * (1 Pa)^3
    strain = 4e-4  # about 3.6 MPa
    sigma0 = E * strain
    tau = 1.0 / (2 * E * C * sigma0 ** 2)  # relaxation time scale (s)
    s = _held_pair(strain, temperature_c)
    # held grains do not move, so the physical step is set through the time scale:
    # tau / 400 per step, or 100 times that
    steps = 400 // step_factor
    s.time_scale = step_factor * (tau / 400) / s.dt
    for _ in range(4):
        s.run(steps)
        sig = s.bond_arrays()["normal_stress"][0]
        assert sig == pytest.approx(_maxwell(sigma0, E, C, s.physical_time), rel=0.01)
    assert s.physical_time == pytest.approx(4 * tau, rel=1e-9)
    assert sig < 0.5 * sigma0  # relaxed appreciably
    e = s.energy()
    # the elastic energy released is booked as creep dissipation
    A = np.pi * RB ** 2
    released = 0.5 * (sigma0 ** 2 - sig ** 2) / E * A * L
    assert e["dissipated_creep"] == pytest.approx(released, rel=1e-6)


def test_explicit_update_diverges_where_stable_update_holds():
    # The paper's update (eq. 12 as printed: creep rate from the previous stress) is explicit:
    # sigma_1 = sigma_0 (1 - x) with x = E C dt sigma_0^2, which overshoots for x > 2 and then
    # grows without bound. The exact update stays on the closed-form curve at any step.
    temperature_c, strain = -4.0, 4e-4
    E = sd.ice.youngs_modulus(temperature_c)
    C = sd.ice.neck_creep_rate(1.0, temperature_c)
    sigma0 = E * strain
    dt_phys = 3.0 / (E * C * sigma0 ** 2)  # x = 3
    results = {}
    for integ in ("exact", "explicit"):
        s = _held_pair(strain, temperature_c, creep_integrator=integ)
        s.time_scale = dt_phys / s.dt
        history = []
        for _ in range(4):
            s.run(1)
            history.append(s.bond_arrays()["normal_stress"][0])
        results[integ] = np.array(history)
    exact = results["exact"]
    assert np.all(exact > 0) and np.all(np.diff(exact) < 0)
    t = dt_phys * np.arange(1, 5)
    np.testing.assert_allclose(exact, _maxwell(sigma0, E, C, t), rtol=1e-9)
    expl = results["explicit"]
    assert expl[0] == pytest.approx(-2 * sigma0, rel=1e-9)
    assert (not np.all(np.isfinite(expl))) or abs(expl[-1]) > 1e3 * sigma0


def test_implicit_sinh_law_converges_at_first_order():
    p = sd.ice.IceParams()
    p.creep_law = "sinh"
    temperature_c, strain = -4.0, 4e-4
    E = sd.ice.youngs_modulus(temperature_c)

    def run(steps, total_time):
        s = _held_pair(strain, temperature_c, ice=p, creep_integrator="implicit")
        s.time_scale = total_time / (steps * s.dt)
        s.run(steps)
        return s.bond_arrays()["normal_stress"][0]

    T = 20.0
    ref = run(4000, T)
    errs = [abs(run(k, T) - ref) for k in (10, 20, 40)]
    assert errs[0] > errs[1] > errs[2]
    assert 0.7 < math.log2(errs[0] / errs[1]) < 1.4 and 0.7 < math.log2(errs[1] / errs[2]) < 1.4


def test_constant_load_creeps_at_the_law_rate():
    # grain 1 pulled by a constant force; after the elastic response the bond lengthens at
    # L C sigma^n (power law).
    temperature_c = -4.0
    s = bonded_chain(2, temperature_c=temperature_c, physics=NO_GROWTH, local_damping=0.7)
    s.fix(0)
    A = np.pi * RB ** 2
    sigma = 3e5  # creeps at ~3e-4 1/s: the pair comes to rest elastically first
    s.external_forces[1] = [sigma * A, 0, 0]
    assert relax_to_rest(s, vtol=1e-7)
    s.time_scale = 1e4  # physical time 1e4 x faster; the motion stays quasi-static
    x0, t0 = s.positions[1, 0], s.physical_time
    s.run(20000)
    rate = (s.positions[1, 0] - x0) / (s.physical_time - t0) / L
    assert rate == pytest.approx(sd.ice.neck_creep_rate(sigma, temperature_c), rel=0.02)


@pytest.mark.parametrize("factor,interval", [(1.0, 1), (0.25, 1), (1.0, 8)])
def test_neck_growth_under_compression_follows_eq16(factor, interval):
    # held grains pushed together: the compressive stress relaxes by creep, and the creep
    # shortening L * d(eps_vp) flattens the neck: r_b^2 = R^2 - (sqrt(R^2 - r_b0^2) - f L dvp)^2,
    # f = sintering_growth_factor (1: all of the shortening); with multi-rate creep (interval 8)
    # the same in terms of the shortening gathered at each creep update
    temperature_c, strain = -4.0, -6e-4
    phys = dict(NO_GROWTH, sintering_growth=True)
    s = _held_pair(strain, temperature_c, physics=phys, sintering_growth_factor=factor, creep_interval=interval)
    E = sd.ice.youngs_modulus(temperature_c)
    s.time_scale = 2e4
    r0 = s.bond_arrays()["radius"][0]
    for _ in range(5):
        s.run(200)
        b = s.bond_arrays()
        dvp = b["viscoplastic_normal_strain"][0]
        expected = math.sqrt(R ** 2 - (math.sqrt(R ** 2 - r0 ** 2) + factor * L * dvp) ** 2)
        assert b["radius"][0] == pytest.approx(expected, rel=1e-9)
    assert b["radius"][0] > (1 + 0.002 * factor) * r0
    # stress follows the Maxwell law regardless of the area change (stress is per area)
    C = sd.ice.neck_creep_rate(1.0, temperature_c)
    assert b["normal_stress"][0] == pytest.approx(_maxwell(E * strain, E, C, s.physical_time), rel=0.01)


def test_growth_factor_zero_is_no_growth():
    s = _held_pair(-6e-4, -4.0, physics=dict(NO_GROWTH, sintering_growth=True), time_scale=2e4,
                   sintering_growth_factor=0.0)
    r0 = s.bond_arrays()["radius"][0]
    s.run(1000)
    assert s.bond_arrays()["viscoplastic_normal_strain"][0] < 0  # it crept
    assert s.bond_arrays()["radius"][0] == r0


def test_no_growth_in_tension():
    s = _held_pair(4e-4, -4.0, physics=dict(NO_GROWTH, sintering_growth=True), time_scale=2e3)
    r0 = s.bond_arrays()["radius"][0]
    s.run(1000)
    assert s.bond_arrays()["radius"][0] == r0


@pytest.mark.parametrize("x", [0.0, 1e-14, 1e-10, 1e-6, 3e-5, 9.99e-5, 1e-4, 1.01e-4, 1e-3, 0.5, 7.0])
def test_one_step_relaxation_matches_the_closed_form(x):
    # sigma = s_tr (1 + x)^(-1/2), x = 2 M C dt s_tr^2: the kernels' series below x = 1e-4 and the
    # closed form above it, against a 40-digit reference, to the last bits of a double
    from decimal import Decimal, getcontext

    from snowdem import _core

    getcontext().prec = 40
    M, s_tr, dt = 9.3e9, 2.0e5, 1e-6
    coef = x / (2.0 * M * dt * s_tr * s_tr)
    got = _core.relax_stress(_core.IceParams(), "exact", M, coef, dt, s_tr, s_tr)
    x_used = 2.0 * M * coef * dt * s_tr * s_tr  # x as the kernel rounds it
    ref = float(Decimal(s_tr) / (Decimal(1) + Decimal(x_used)).sqrt())
    assert got == pytest.approx(ref, rel=4e-16, abs=0.0)
    assert abs(got) <= s_tr  # never overshoots: creep only relaxes


@pytest.mark.parametrize("x", [0.0, 1e-14, 1e-10, 1e-6, 3e-5, 9.99e-5, 1e-4, 1.01e-4, 1e-3, 0.5, 7.0])
def test_released_energy_of_one_step_matches_the_closed_form(x):
    # the kernels' relax_cubic (bond.hpp): ratio r = (1 + x)^(-1/2), crept fraction 1 - r and
    # released e_tr^2 - e^2 = e_tr^2 x / (1 + x), x = k e_tr^2, against a 40-digit reference.
    # Below x = 1e-4 the fraction is the series and released e_tr^2 q (2 - q), to a few ulps; the
    # differences e_tr - r e_tr and e_tr^2 - (r e_tr)^2 of before lost all but log10(1 / x) digits
    # there (7e-3 relative at x = 1e-14). Above it q = 1 - r: within a few ulps of 1 over x.
    from decimal import Decimal, getcontext

    from snowdem import _core

    getcontext().prec = 40
    s2 = 4e-8
    k = x / s2
    ratio, fraction, released = _core.relax_cubic(k, s2)
    x_used = Decimal(k) * Decimal(s2)  # x as the kernel rounds it, before its own rounding
    r_ref = 1 / (1 + x_used).sqrt()
    assert ratio == pytest.approx(float(r_ref), rel=4e-16, abs=0.0)
    rel = 5e-16 if x < 1e-4 else 6e-16 / x
    assert fraction == pytest.approx(float(1 - r_ref), rel=rel, abs=0.0)
    assert released == pytest.approx(float(Decimal(s2) * x_used / (1 + x_used)), rel=rel, abs=0.0)


@pytest.mark.parametrize("d", [-1e-21, -1e-19, -1e-17, -1e-14, -1e-10, -1e-7, -1e-6, -3e-3])
@pytest.mark.parametrize("rcap", [2.5e-3, 1.2e-3])
def test_neck_growth_of_one_update_matches_eq16(d, rcap):
    # the kernels' grown_neck_radius (bond.hpp): r_new = sqrt(R^2 - (sqrt(R^2 - r_b^2) + d)^2),
    # capped at rcap (and R where the cap height is used up), against a 40-digit reference. The
    # increment r_new - r_b is kept to the rounding of the new radius (within one ulp; below half
    # an ulp it is lost, as any update of a stored double loses it): the form of before, through
    # h + d and R^2 - h_new^2, missed it by 1.1 and 2.1 ulps at d = -1e-17 and -1e-14 (1.2e-2 and
    # 2.2e-5 of the increment).
    from decimal import Decimal, getcontext

    from snowdem import _core

    getcontext().prec = 40
    R, rb = 2.5e-3, 1.1e-3
    r_new, f = _core.grown_neck_radius(rb, R, rcap, d)
    h_new = (Decimal(R) ** 2 - Decimal(rb) ** 2).sqrt() + Decimal(d)
    ref = min((Decimal(R) ** 2 - h_new ** 2).sqrt() if h_new > 0 else Decimal(R), Decimal(rcap))
    assert abs((Decimal(r_new) - Decimal(rb)) - (ref - Decimal(rb))) <= Decimal(math.ulp(float(ref)))
    assert f == pytest.approx(float(ref / Decimal(rb)), rel=4e-16, abs=0.0)
    assert rb <= r_new <= rcap


@pytest.mark.parametrize("temperature_c,strain", [(-20.0, -1e-4), (-20.0, -5e-4), (-0.5, -1e-4), (-0.5, -8e-4),
                                                  (-20.0, 1e-4)])
def test_pressure_melting_speeds_creep_as_the_warmer_ice(temperature_c, strain):
    # a compressed neck creeps with C(T) exp(Q/R (1/T - 1/T_eff)), T_eff = T + (dT_m/dp) |sigma|
    # kept 1 mK below the melting point; none in tension. Q of the regime (60 / 139 kJ/mol below /
    # above -10 C, ice.hpp). The factor is read back from one step of a held pair: its creep work
    # 0.5 sigma^2 / E x / (1 + x) A L gives the step's x = 2 E C f dt sigma^2. The cases: the
    # factor's series (-20 C, 0.9 MPa: exponent 7.7e-3; -0.5 C, 0.9 MPa: 1.5e-2), its exp (-20 C,
    # 4.6 MPa: 3.8e-2) and the cap (-0.5 C, 7.2 MPa, 0.53 K warmer: 0.11). Tolerance: the series
    # below an exponent of 0.02 is exact to its fifth power / 120 (2.7e-11).
    phys = {"creep": True, "fracture": False, "sintering_growth": False, "pressure_melting": True}
    s = _held_pair(strain, temperature_c, physics=phys)
    E, C = sd.ice.youngs_modulus(temperature_c), sd.ice.neck_creep_rate(1.0, temperature_c)
    s.time_scale = 10.0
    s.run(1)
    b = s.bond_arrays()
    A, L0 = np.pi * b["radius"][0] ** 2, b["length"][0]
    sigma0 = E * ((s.positions[1, 0] - s.positions[0, 0]) - L0) / L0  # the trial stress of the step
    y = 2.0 * s.energy()["dissipated_creep"] * E / (sigma0 ** 2 * A * L0)
    x = y / (1.0 - y)
    factor = x / (2.0 * E * C * s.dt * s.time_scale * sigma0 ** 2)
    T = temperature_c + 273.15
    Q = 60e3 if T < 263.15 else 139e3
    T_eff = min(T + 7.4e-8 * max(-sigma0, 0.0), 273.15 - 1e-3)
    assert factor == pytest.approx(math.exp(Q / 8.314462618 * (1.0 / T - 1.0 / T_eff)), rel=5e-11)
