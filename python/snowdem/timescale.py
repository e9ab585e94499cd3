"""Bridging time scales: choice of real-time or time-scaled integration, the dimensionless
numbers that justify it, and the rules that switch off physics a scene does not need.

Time scaling by S (docs/numerics.md): the plate and the grains move S times faster than in
the experiment, while every rate law (creep, sintering, bond formation, the velocity
dependence of friction, restitution and the tangential damping) sees physical time and
physical velocities. Forces are unchanged, so gravity keeps its physical weight; inertia is
exaggerated by S^2, which is harmless while the loading stays quasi-static. That is measured
by the inertial number I = strain_rate_eff * d * sqrt(rho_ice / p) (GDR MiDi 2004:
quasi-static below 1e-3), taken at a reference stress.
"""
from dataclasses import asdict, dataclass, field
import math
import numbers
import warnings

from numpy import bool_ as np_bool

from . import _core, ice

QUASI_STATIC_INERTIAL_NUMBER = 1e-3  # GDR MiDi (2004), Eur. Phys. J. E: quasi-static regime
#: inertial number the automatic choice aims at (an effective rate of 0.05 1/s for 5 mm grains).
#: Measured on the bonded 408 kg/m^3 'small' sample (nominal fracture criterion), the yield
#: strength of time-scaled runs against real time: at 0.05 1/s a mean difference of -0.3 % (at
#: 4e-2 1/s) and -0.6 % (4e-3 1/s) over 8 samples, single samples scattering by sd 0.5 % and
#: 3.7 %; 0.08 1/s: -2.3 %; 0.2 1/s: -8 % and -14 % (one sample)
#: (docs/numerics.md, validation/speed_accuracy.py, tests/test_time_scaling_accuracy.py)
AUTO_INERTIAL_NUMBER = 7.5e-5
#: stress at which the inertial number is judged (Pa): the low end of the strengths of the
#: snows studied (a few kPa at the ductile end, tens of kPa brittle); a choice, stated here
REFERENCE_STRESS = 10e3
#: particle-steps a run may cost before time scaling is used (about 10 min on 2 cores)
DEFAULT_BUDGET = 2.0e9
#: creep is switched off when the creep strain it could add at the tensile strength over the
#: whole test stays below this fraction of the elastic strain
CREEP_NEGLIGIBLE = 1e-3
#: multi-rate creep (creep_interval N) is judged accurate while (N - 1) x_max stays below this, x the
#: largest creep step per step of the run: the stresses then lie within 0.2 (N - 1) x_max = 2e-4 of
#: the largest per-step one (measured splitting error, tests/test_creep_interval.py), 15-30 times
#: below the yield bias the automatic time scaling accepts (AUTO_INERTIAL_NUMBER above; docs/numerics.md)
CREEP_INTERVAL_LIMIT = _core.creep_split_limit  # 1e-3, set in the engine (system.hpp)
#: creep_interval='auto' chooses N to keep (N - 1) x within this (half the limit: loads may rise
#: within one interval)
AUTO_CREEP_SPLIT_TARGET = _core.auto_creep_split_target


class TimeScalingWarning(UserWarning):
    """The chosen time scaling leaves the regime where it is valid."""


class CreepIntervalWarning(UserWarning):
    """Multi-rate creep (creep_interval > 1) ran with creep steps too large for its accuracy."""


@dataclass
class TimeScaling:
    scheme: str                 # "real-time" or "time-scaled"
    time_scale: float           # S
    strain_rate: float          # physical (1/s)
    effective_strain_rate: float
    physical_duration: float    # s
    inertial_number: float      # at REFERENCE_STRESS and the effective rate
    deborah_number: float       # creep relaxation time at the tensile strength / test duration
    estimated_steps: int
    estimated_particle_steps: float
    reasons: list = field(default_factory=list)
    valid: bool = True

    def to_dict(self):
        return asdict(self)


def inertial_number(strain_rate, grain_diameter, stress, density=917.0):
    """I = strain_rate * d * sqrt(rho / p)."""
    return strain_rate * grain_diameter * math.sqrt(density / max(stress, 1e-12))


def creep_relaxation_time(temperature_c, stress, params=None):
    """Time (s) for the power-law creep of a bond held at constant strain to halve a stress
    sigma: from sigma(t) = sigma0 [1 + 2 E C sigma0^2 t]^(-1/2), t_1/2 = 3 / (2 E C sigma0^2)."""
    E = ice.youngs_modulus(temperature_c, params)
    C = ice.neck_creep_rate(1.0, temperature_c, params)
    return 1.5 / (E * C * stress ** 2)


def choose_time_scaling(n_grains, dt, strain_rate, final_strain, temperature_c, grain_diameter,
                        time_scaling="auto", budget=DEFAULT_BUDGET, reference_stress=REFERENCE_STRESS,
                        tensile_strength=1.1e6, strict=False):
    """Pick the time scale S of a compression test (see module doc). time_scaling: "auto",
    "real-time" (S = 1) or a number S >= 1."""
    is_number = isinstance(time_scaling, numbers.Real) and not isinstance(time_scaling, (bool, np_bool))
    if not (is_number or isinstance(time_scaling, str)):
        raise TypeError(f"time_scaling must be 'auto', 'real-time' or a number >= 1, got {time_scaling!r} "
                        f"({type(time_scaling).__name__})")
    duration = final_strain / strain_rate
    reasons = []
    if (not is_number and time_scaling in ("real-time", "real", "none")) or (is_number and time_scaling == 1):
        S = 1.0
        reasons.append("real-time integration requested")
    elif is_number:
        time_scaling = float(time_scaling)
        if not (math.isfinite(time_scaling) and time_scaling >= 1):
            raise ValueError(f"time_scaling = {time_scaling!r} is not allowed: a number must be >= 1")
        S = float(time_scaling)
        reasons.append(f"time scale S = {S:g} requested")
    elif time_scaling == "auto":
        real_cost = duration / dt * n_grains
        if real_cost <= budget:
            S = 1.0
            reasons.append(f"real time affordable: {real_cost:.3g} particle-steps <= budget {budget:.3g}")
        else:
            rate_qs = AUTO_INERTIAL_NUMBER / (grain_diameter * math.sqrt(917.0 / reference_stress))
            S = max(1.0, rate_qs / strain_rate)
            reasons.append(f"real time would cost {real_cost:.3g} particle-steps > budget {budget:.3g}; "
                           f"scaled to the effective rate {rate_qs:.3g} 1/s (I = "
                           f"{AUTO_INERTIAL_NUMBER:g} at {reference_stress:g} Pa)")
            cost = real_cost / S
            if cost > budget > 0:
                S_budget = real_cost / budget
                reasons.append(f"even then {cost:.3g} particle-steps exceed the budget: S raised to {S_budget:.3g}")
                S = S_budget
    else:
        raise ValueError(f"time_scaling = {time_scaling!r} is not known: use 'auto', 'real-time' or a number >= 1")
    eff = strain_rate * S
    I = inertial_number(eff, grain_diameter, reference_stress)
    De = creep_relaxation_time(temperature_c, tensile_strength) / duration
    steps = duration / S / dt
    steps = int(math.ceil(steps)) if math.isfinite(steps) else steps  # inf: refused by the caller
    ts = TimeScaling(scheme="real-time" if S == 1.0 else "time-scaled", time_scale=S, strain_rate=strain_rate,
                     effective_strain_rate=eff, physical_duration=duration, inertial_number=I,
                     deborah_number=De, estimated_steps=steps, estimated_particle_steps=float(steps) * n_grains,
                     reasons=reasons)
    if S > 1.0 and I > QUASI_STATIC_INERTIAL_NUMBER * 1.0001:
        ts.valid = False
        msg = (f"time scale S = {S:.3g} gives an effective strain rate {eff:.3g} 1/s with inertial number "
               f"I = {I:.3g} > {QUASI_STATIC_INERTIAL_NUMBER:g} at {reference_stress:g} Pa: inertia may "
               f"distort the response (not quasi-static)")
        if strict:
            raise ValueError(msg)
        warnings.warn(msg, TimeScalingWarning, stacklevel=3)
    return ts


def physics_rules(strain_rate, final_strain, temperature_c, tensile_strength=1.1e6, bond_formation_time=1.0,
                  params=None):
    """Switches for a test: what cannot matter at this rate is turned off, with the reason.

    * creep (and pressure sintering, which is driven by creep) off when the creep strain at
      the tensile strength over the whole test is below CREEP_NEGLIGIBLE of the elastic strain;
    * bond formation and healing on when contacts can last ten formation times in the test.
    Returns (dict of switches, list of reasons).
    """
    duration = final_strain / strain_rate
    E = ice.youngs_modulus(temperature_c, params)
    creep_strain = ice.neck_creep_rate(tensile_strength, temperature_c, params) * duration
    ratio = creep_strain / (tensile_strength / E)
    sw = {"creep": True, "sintering_growth": True, "bond_formation": False, "bond_aging": False,
          "pressure_melting": True, "rotation": True, "fracture": True}
    reasons = []
    if ratio < CREEP_NEGLIGIBLE:
        sw["creep"] = False
        sw["sintering_growth"] = False
        reasons.append(f"creep off: at the tensile strength it adds {ratio:.2g} of the elastic strain over the "
                       f"test (< {CREEP_NEGLIGIBLE:g})")
    else:
        reasons.append(f"creep on: it adds {ratio:.3g} of the elastic strain at the tensile strength over the test")
    if duration >= 10 * bond_formation_time:
        sw["bond_formation"] = True
        reasons.append(f"bond formation and healing on: the test lasts {duration:.3g} s >= 10 formation times")
    else:
        reasons.append(f"bond formation off: the test lasts {duration:.3g} s < 10 formation times")
    return sw, reasons
