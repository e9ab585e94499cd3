"""Property-based robustness tests (hypothesis) of the public API: every generated input either
runs, with finite results, or is refused with a clear Python exception (ValueError, TypeError,
IndexError for an index out of range, MemoryError for a sample too large for this machine,
NumericalInstabilityError for a run that went numerically wrong) whose message names a
parameter. Never a segfault, a hang, a C++ abort or a silent NaN.

Profiles (docs/reliability.md):

* default -- part of the normal test run: a few cases per test, derandomized (the same cases
  every run), well under a minute on 2 cores.
* thorough -- more than 10,000 cases in all, random each run::

      SNOWDEM_FUZZ_PROFILE=thorough python -m pytest tests/test_fuzz.py -p no:cacheprovider

  ``python -m pytest -m slow tests/test_fuzz.py`` runs that campaign in a subprocess (so that a
  crash is reported as a failed test instead of killing pytest) and prints the outcome counts;
  with SNOWDEM_FUZZ_REPORT=<file.json> the counts per test and outcome are written there.

Crash handling: the cases run in-process (fast). A segfault or abort kills pytest loudly;
faulthandler (on in pytest) prints the Python stack, and with SNOWDEM_FUZZ_LOG=<file> every case
is written and flushed before it runs, so the last line names the culprit. A hang is turned
into a crash with a traceback by a watchdog (faulthandler.dump_traceback_later) after
WATCHDOG_S seconds in one case.
"""
import collections
import faulthandler
import json
import math
import os
import subprocess
import sys
import warnings

import h5py
import numpy as np
import pytest
from hypothesis import HealthCheck, assume, example, given, settings
from hypothesis import strategies as st

import snowdem as sd
from snowdem.system import PHYSICS_SWITCHES, SYSTEM_OPTIONS

PROFILE = os.environ.get("SNOWDEM_FUZZ_PROFILE", "default")
if PROFILE not in ("default", "thorough"):
    raise ValueError(f"SNOWDEM_FUZZ_PROFILE = {PROFILE!r}: choose 'default' or 'thorough'")
THOROUGH = PROFILE == "thorough"
WATCHDOG_S = 300.0

settings.register_profile("snowdem-fuzz-default", derandomize=True, deadline=None, database=None,
                          print_blob=True, suppress_health_check=list(HealthCheck))
settings.register_profile("snowdem-fuzz-thorough", derandomize=False, deadline=None, database=None,
                          print_blob=True, suppress_health_check=list(HealthCheck))
_PARENT = settings.get_profile(f"snowdem-fuzz-{PROFILE}")


def cases(default, thorough):
    """hypothesis settings with the number of cases of the active profile."""
    return settings(_PARENT, max_examples=thorough if THOROUGH else default)


# ---------------------------------------------------------------------------------------
# outcome accounting

OUTCOMES = collections.defaultdict(collections.Counter)
_LOG = open(os.environ["SNOWDEM_FUZZ_LOG"], "a") if os.environ.get("SNOWDEM_FUZZ_LOG") else None


@pytest.fixture(scope="module", autouse=True)
def _report():
    yield
    path = os.environ.get("SNOWDEM_FUZZ_REPORT")
    if path:
        total = collections.Counter()
        for c in OUTCOMES.values():
            total.update(c)
        with open(path, "w") as f:
            json.dump({"profile": PROFILE, "tests": {k: dict(v) for k, v in sorted(OUTCOMES.items())},
                       "total": dict(total), "cases": sum(total.values())}, f, indent=1, sort_keys=True)


def _short(obj, n=300):
    try:
        text = repr(obj)
    except Exception:  # noqa: BLE001
        text = f"<{type(obj).__name__}>"
    return text if len(text) <= n else text[:n] + "..."


def attempt(test, fn, names, case=None):
    """Run fn(); return (outcome, value). A refusal must be one of the clear exceptions and its
    message must name one of `names`; anything else fails the test."""
    if _LOG is not None:
        _LOG.write(f"{test}: {_short(case, 2000)}\n")
        _LOG.flush()
    faulthandler.dump_traceback_later(WATCHDOG_S, exit=True)
    value = None
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            value = fn()
        outcome = "ran"
    except sd.NumericalInstabilityError as e:
        outcome = "NumericalInstabilityError"
        assert "numerical blow-up" in str(e) or "stability limit" in str(e), str(e)
    except (MemoryError, IndexError, TypeError, ValueError) as e:
        outcome = next(c.__name__ for c in (MemoryError, IndexError, TypeError, ValueError) if isinstance(e, c))
        msg = str(e)
        assert any(n in msg for n in names), (
            f"{test}: {type(e).__name__} does not name a parameter ({', '.join(sorted(names))}): {msg!r}\n"
            f"case: {_short(case)}")
    finally:
        faulthandler.cancel_dump_traceback_later()
    OUTCOMES[test][outcome] += 1
    return outcome, value


def assert_finite_system(s, what):
    for name in ("positions", "velocities", "angular_velocities", "forces", "torques"):
        a = np.asarray(getattr(s, name))
        assert np.all(np.isfinite(a)), f"{what}: silent non-finite {name}"
    for k, v in s.energy().items():
        assert math.isfinite(v), f"{what}: silent non-finite energy term {k} = {v}"
    assert math.isfinite(s.dt) and s.dt > 0, f"{what}: dt = {s.dt}"


def assert_finite_result(r, what):
    for k, v in r.series.items():
        assert np.all(np.isfinite(np.asarray(v, float))), f"{what}: silent non-finite series {k}"
    for k in ("yield_strength", "peak_stress", "peak_strain"):
        assert math.isfinite(getattr(r, k)), f"{what}: {k} = {getattr(r, k)}"


# ---------------------------------------------------------------------------------------
# strategies

NAN, INF = float("nan"), float("inf")
_SPECIAL = [0.0, -0.0, -1.0, 1.0, 0.5, 2.0, 1e-320, 5e-324, 1e-300, 1e-30, 1e30, 1e300, 1.7e308, -1.7e308, NAN,
            INF, -INF, -1e-9]


class Opaque:
    def __repr__(self):
        return "Opaque()"


def nasty():
    """Values a caller might pass by mistake: special floats, other types, containers."""
    return st.one_of(
        st.sampled_from(_SPECIAL),
        st.floats(allow_nan=True, allow_infinity=True),
        st.integers(min_value=-2 ** 70, max_value=2 ** 70),
        st.booleans(), st.none(), st.text(max_size=4),
        st.lists(st.floats(-10, 10), max_size=4),
        st.sampled_from([np.float32(0.5), np.int64(3), np.float64(NAN), np.array([1.0, 2.0]), np.array(2.5),
                         complex(1, 1), Opaque(), {"a": 1}, b"\x00", (1, 2, 3)]),
    )


def bounded_nasty():
    """nasty() without integers large enough to mean a long run (for step counts, indices)."""
    return nasty().filter(lambda v: not isinstance(v, (int, np.integer)) or abs(int(v)) < 1000)


def perturbed(base, valid, max_changes=2):
    """The dict `base` with up to `max_changes` entries replaced by a plausible or a nasty value."""
    def change(keys):
        return st.fixed_dictionaries({k: pick(valid[k]) for k in keys}).map(lambda new: {**base, **new})

    return st.lists(st.sampled_from(sorted(valid)), max_size=max_changes, unique=True).flatmap(change)


def pick(valid):
    """A plausible value half of the time, a nasty one otherwise (one_of alone would weigh the
    valid branch as one of nasty()'s many)."""
    return st.booleans().flatmap(lambda good: valid if good else nasty())


R = 2.5e-3  # grain radius of the hand-made samples (m)


def column_sample(n=6, bonded=True):
    """A vertical column of n touching grains, neighbours bonded (a tiny test specimen)."""
    pos = np.zeros((n, 3))
    pos[:, 2] = R + 2 * R * np.arange(n)
    pos[:, 0] = 1e-5 * np.sin(np.arange(n))  # not perfectly aligned
    bonds = np.array([[k, k + 1] for k in range(n - 1)]) if bonded else None
    return sd.Sample(pos, np.full(n, R), bonds, np.full(n - 1, 0.5 * R) if bonded else None)


def cluster_sample():
    """2 x 2 x 3 grains on a cubic lattice, all neighbours bonded: 12 grains, 20 bonds."""
    pts = [(i, j, k) for k in range(3) for j in range(2) for i in range(2)]
    pos = np.array([(2 * R * i, 2 * R * j, R + 2 * R * k) for i, j, k in pts])
    bonds = [(a, b) for a in range(len(pts)) for b in range(a + 1, len(pts))
             if sum(abs(np.subtract(pts[a], pts[b]))) == 1]
    return sd.Sample(pos, np.full(len(pts), R), np.array(bonds), np.full(len(bonds), 0.5 * R))


# ---------------------------------------------------------------------------------------
# SampleSpec and generate_sample

SPEC_FIELDS = list(sd.SampleSpec.__dataclass_fields__)
SPEC_VALID = {
    "density": st.floats(150, 700), "radius_min": st.floats(1e-3, 3e-3), "radius_max": st.floats(1e-3, 3.5e-3),
    "geometry": st.sampled_from(["cylinder", "box", "sphere", "Cylinder"]), "radius": st.floats(0.005, 0.02),
    "height": st.floats(0.01, 0.03), "width": st.floats(0.01, 0.04), "depth": st.floats(0.01, 0.04),
    "coordination": st.floats(0, 9), "bond_ratio": st.floats(0, 1.2), "temperature_c": st.floats(-80, 2),
    "seed": st.integers(-5, 2 ** 64), "sintering_age": st.floats(0, 1e5),
    "sintering_temperature_c": st.one_of(st.none(), st.floats(-80, 2)), "max_bond_gap": st.floats(0, 1.5),
}
SPEC_NAMES = SPEC_FIELDS + ["SampleSpec", "mould", "grains"]


def _spec_overrides(data, max_fields=4):
    names = data.draw(st.lists(st.sampled_from(SPEC_FIELDS), max_size=max_fields, unique=True))
    return {n: data.draw(pick(SPEC_VALID[n]), label=n) for n in names}


@cases(200, 3000)
@given(st.data())
def test_sample_spec_validate(data):
    base = sd.preset("tiny").to_dict()
    over = _spec_overrides(data)
    attempt("SampleSpec.validate", lambda: sd.SampleSpec(**{**base, **over}).validate(), SPEC_NAMES, over)


@cases(60, 600)
@given(st.dictionaries(st.one_of(st.sampled_from(SPEC_FIELDS), st.text(max_size=6)), nasty(), max_size=5))
def test_sample_spec_from_dict(d):
    attempt("SampleSpec.from_dict", lambda: sd.SampleSpec.from_dict(d).validate(), SPEC_NAMES, d)


# the smallest valid moulds: 20-70 grains, generated in 1-4 s
SMALL_SPEC = {"density": st.floats(380, 600), "radius": st.floats(0.0100, 0.0110), "height": st.floats(0.0199, 0.021),
              "width": st.floats(0.0199, 0.022), "depth": st.floats(0.0199, 0.022), "coordination": st.floats(0, 3.0),
              "bond_ratio": st.floats(0.1, 0.9), "geometry": st.sampled_from(["cylinder", "box"]),
              "seed": st.integers(0, 1000), "temperature_c": st.floats(-30, -1), "sintering_age": st.sampled_from([0.0, 60.0])}


@cases(3, 60)
@given(base=st.fixed_dictionaries(SMALL_SPEC),
       over=st.one_of(st.just({}), st.dictionaries(st.sampled_from(SPEC_FIELDS), nasty(), min_size=1, max_size=1)),
       threads=st.sampled_from([1] * 6 + [0, -1, 1.5, "2", 10 ** 6]))
@example(base={"density": 408.0, "radius": 0.0100, "height": 0.0199, "width": 0.02, "depth": 0.02, "coordination": 2.5,
               "bond_ratio": 0.5, "geometry": "cylinder", "seed": 1, "temperature_c": -10.0, "sintering_age": 60.0},
         over={}, threads=1)
def test_generate_sample(base, over, threads):
    def go():
        s = sd.generate_sample(threads=threads, **{**base, **over})
        assert s.n_grains >= 20 and np.all(np.isfinite(s.positions))
        for k in ("density", "coordination", "bond_ratio"):
            assert math.isfinite(s.info[k]), k
        return s

    attempt("generate_sample", go, SPEC_NAMES + ["threads"], {**base, **over, "threads": threads})


@cases(30, 300)
@given(spec=st.one_of(nasty(), st.dictionaries(st.sampled_from(SPEC_FIELDS), st.floats(100, 700), max_size=2)),
       extra=st.dictionaries(st.sampled_from(["densty", "progress", "threads", "seed", "radius"]), nasty(), max_size=2))
def test_generate_sample_argument_types(spec, extra):
    # anything but a SampleSpec as the spec (a dict of fields is accepted), odd keywords; the
    # density override keeps every case from generating (slow): the argument handling is tested
    names = SPEC_NAMES + ["spec", "threads", "progress", "densty"]
    attempt("generate_sample(spec, ...)", lambda: sd.generate_sample(spec, density=50.0, **extra), names,
            (spec, extra))


# ---------------------------------------------------------------------------------------
# Sample arrays -> System -> a few steps

def _array_variants(base):
    """The base array, or a corrupted copy of it."""
    def corrupt(a, how, where, value):
        a = np.array(a, dtype=float, copy=True)
        if how == "value" and a.size:
            a.flat[where % a.size] = value
        elif how == "shape":
            a = a.reshape(-1)[: max(a.size - 1, 0)]
        elif how == "transpose" and a.ndim == 2:
            a = a.T
        elif how == "empty":
            a = a[:0]
        elif how == "extra":
            a = np.concatenate([a, a[:1]])
        elif how == "3d":
            a = a[None]
        elif how == "strings":
            return a.astype(str)
        elif how == "object":
            return np.array([Opaque()] * len(a), dtype=object)
        elif how == "list":
            return a.tolist()
        return a

    return st.one_of(st.just(base), st.builds(
        corrupt, st.just(base),
        st.sampled_from(["value", "value", "value", "shape", "transpose", "empty", "extra", "3d", "strings",
                         "object", "list"]),
        st.integers(0, 100), st.sampled_from(_SPECIAL + [1e6, -1e6, 1e-8, 7.0, 2.5e-3])))


SAMPLE_NAMES = ["positions", "radii", "bonds", "bond_radii", "grains", "overlap", "Sample", "max_initial_overlap"]


@cases(150, 1500)
@given(st.data())
def test_sample_arrays_then_system(data):
    n = data.draw(st.integers(1, 6), label="n")
    base = column_sample(n, bonded=n > 1)
    pos = data.draw(_array_variants(base.positions), label="positions")
    radii = data.draw(_array_variants(base.radii), label="radii")
    if n > 1:
        bonds = data.draw(st.one_of(st.just(base.bonds), st.just(None), _array_variants(base.bonds),
                                    st.sampled_from([np.array([[0, 2 ** 32 + 1]]), np.array([[0, -1]]),
                                                     np.array([[0, 0]]), np.array([[0, 1], [1, 0]]),
                                                     np.array([[0.5, 1.0]]), np.array([[0, 2 ** 40]]),
                                                     np.array([[0, 1]], dtype=np.uint64)])), label="bonds")
        bond_radii = data.draw(st.one_of(st.just(base.bond_radii), st.just(None), _array_variants(base.bond_radii)),
                               label="bond_radii")
    else:
        bonds = bond_radii = None
    law = data.draw(st.sampled_from(["ice", "hertz"]), label="contact_law")
    case = (pos, radii, bonds, bond_radii, law)

    def go():
        s = sd.Sample(pos, radii, bonds, bond_radii)
        sysm = sd.System(s, contact_law=law, threads=1)
        sysm.run(30)
        assert_finite_system(sysm, "Sample arrays")

    attempt("Sample -> System.run", go, SAMPLE_NAMES + ["dt", "temperature", "youngs_modulus", "time step"], case)


# ---------------------------------------------------------------------------------------
# System constructor options

SYSTEM_VALID = {
    "contact_law": st.sampled_from(["ice", "hertz", "lj"]), "temperature_c": st.floats(-80, 1),
    "gravity": st.tuples(st.floats(-20, 20), st.floats(-20, 20), st.floats(-20, 20)),
    "dt": st.one_of(st.none(), st.floats(1e-10, 2e-6)), "time_scale": st.floats(0.5, 100),
    "physics": st.dictionaries(st.sampled_from(PHYSICS_SWITCHES + ("magic",)), st.booleans(), max_size=4),
    "threads": st.integers(-1, 3),
    "timestep_fraction": st.floats(0.01, 1.1), "allow_unstable_timestep": st.booleans(),
    "skin": st.floats(-1e-3, 1e-3), "local_damping": st.floats(0, 1), "youngs_modulus": st.floats(1e5, 1e10),
    "poisson_ratio": st.floats(-1, 0.5), "density": st.floats(1, 1e4), "friction": st.floats(0, 2),
    "restitution": st.floats(0, 1), "indentation_time": st.floats(1e-3, 1e3),
    "tangential_spring_ratio": st.one_of(st.just(-1.0), st.floats(0, 2)),
    "tangential_damping_ratio": st.floats(0, 2), "ice_friction_law": st.booleans(),
    "restitution_reference_velocity": st.floats(0, 10), "creep_integrator": st.sampled_from(["exact", "implicit", "explicit", "rk4"]),
    "tensile_strength": st.floats(1e4, 1e8), "compressive_strength": st.floats(1e4, 1e8),
    "max_bond_radius_ratio": st.floats(0, 1), "bond_damping_ratio": st.floats(0, 1),
    "fracture_criterion": st.sampled_from(["nominal", "peripheral", "other"]),
    "bond_formation_time": st.floats(0, 10), "bond_formation_radius_ratio": st.floats(0, 1),
    "bond_formation_strength_factor": st.floats(0, 2), "sintering_growth_factor": st.floats(0, 2),
    "max_initial_overlap": st.floats(0, 1),
    "initial_overlap_plastic": st.booleans(), "max_speed": st.floats(0.1, 1000),
    "energy_check_interval": st.integers(-2, 5000), "creep_interval": st.integers(-1, 1200),
    "track_orientations": st.booleans(),
}
assert set(SYSTEM_VALID) == set(SYSTEM_OPTIONS) | {"contact_law", "temperature_c", "gravity", "dt", "time_scale",
                                                    "physics", "threads"}
SYSTEM_NAMES = list(SYSTEM_VALID) + ["ice", "sample", "System option", "physics switch", "temperature",
                                     "stability limit", "overlap"]


@cases(100, 2000)
@given(st.data())
def test_system_options_then_run(data):
    names = data.draw(st.lists(st.sampled_from(sorted(SYSTEM_VALID)), min_size=1, max_size=4, unique=True))
    kw = {"threads": 1}  # several threads on a loaded machine make every step slow
    kw.update({n: data.draw(pick(SYSTEM_VALID[n]), label=n) for n in names})
    sample = data.draw(st.sampled_from(["column", "cluster", "single"]), label="sample")
    s = {"column": column_sample(4), "cluster": cluster_sample(), "single": column_sample(1, bonded=False)}[sample]
    steps = data.draw(st.sampled_from([1, 20, 200]), label="steps")

    def go():
        sysm = sd.System(s, **kw)
        sysm.run(steps)
        assert_finite_system(sysm, "System options")

    attempt("System(options).run", go, SYSTEM_NAMES, kw)


@cases(20, 200)
@given(st.dictionaries(st.text(min_size=1, max_size=8), st.floats(0, 1), min_size=1, max_size=2))
def test_unknown_system_options(kw):
    assume(not set(kw) & set(SYSTEM_VALID) and not set(kw) & {"sample", "ice"})
    attempt("System(unknown options)", lambda: sd.System(column_sample(2), **kw), ["unknown System option"], kw)


ICE_FIELDS = sorted(k for k in dir(sd.ice.IceParams()) if not k.startswith("_"))


@cases(30, 600)
@given(st.data())
def test_ice_params(data):
    fields = data.draw(st.lists(st.sampled_from(ICE_FIELDS), min_size=1, max_size=3, unique=True))
    case = {}
    for f in fields:
        default = getattr(sd.ice.IceParams(), f)
        if isinstance(default, str):
            case[f] = data.draw(st.one_of(st.sampled_from(["power", "sinh", "cubic"]), nasty()), label=f)
        else:
            case[f] = data.draw(st.one_of(st.floats(0.5 * default, 2 * default) if default > 0 else st.floats(-1, 1),
                                          nasty()), label=f)
    law = data.draw(st.sampled_from(["ice", "hertz"]), label="contact_law")

    def go():
        p = sd.ice.IceParams()
        for f, v in case.items():
            setattr(p, f, v)
        sysm = sd.System(cluster_sample(), ice=p, contact_law=law, temperature_c=-5.0, physics={"bond_aging": True},
                         threads=1)
        sysm.run(50)
        assert_finite_system(sysm, "IceParams")

    attempt("System(ice=IceParams)", go, ICE_FIELDS + ["temperature", "creep_law"], case)


# ---------------------------------------------------------------------------------------
# System setters and walls, as random sequences of calls

def _ops():
    vec = pick(st.tuples(st.floats(-0.05, 0.05), st.floats(-0.05, 0.05), st.floats(-0.05, 0.05)))
    unit = pick(st.sampled_from([(0, 0, 1), (0, 0, -1), (1, 0, 0), (0, 0, 0), (0.3, 0.1, 1)]))
    small = pick(st.floats(0, 1))
    # planes below, above or beside the cluster, a cylinder around it; then some arguments spoilt
    plane = st.sampled_from([((0, 0, 0), (0, 0, 1)), ((0, 0, 0.016), (0, 0, -1)), ((-R, 0, 0), (1, 0, 0)),
                             ((0, 3 * R, 0), (0, -1, 0))])
    plate_args = plane.flatmap(lambda pn: perturbed(
        {"point": pn[0], "normal": pn[1], "velocity": (0.0, 0.0, 0.0), "friction": 0.2, "youngs_modulus": 0.0,
         "poisson_ratio": 0.3, "restitution": 1.0, "name": "p"},
        {"point": vec, "normal": unit, "velocity": vec, "friction": small, "youngs_modulus": st.sampled_from([0.0, 1e9, INF]),
         "poisson_ratio": small, "restitution": small, "name": st.text(max_size=3)}))
    cyl_args = perturbed({"point": (R, R, 0.0), "axis": (0, 0, 1), "radius": 0.0062, "friction": 0.2},
                         {"point": vec, "axis": unit, "radius": st.floats(0.003, 0.02), "friction": small})
    return st.one_of(
        st.builds(lambda a: ("add_plate", *a.values()), plate_args),
        st.builds(lambda a: ("add_confining_cylinder", *a.values()), cyl_args),
        st.tuples(st.just("set_dt"), pick(st.floats(1e-9, 2e-6)), st.booleans()),
        st.tuples(st.just("time_scale"), pick(st.floats(1, 50))),
        st.tuples(st.just("local_damping"), pick(st.floats(0, 1))),
        st.tuples(st.just("gravity"), vec),
        st.tuples(st.just("physics"), pick(st.dictionaries(st.sampled_from(PHYSICS_SWITCHES), st.booleans()))),
        st.tuples(st.just("fix"), pick(st.integers(-3, 15)), st.booleans()),
        st.tuples(st.just("set_wall_velocity"), pick(st.integers(-2, 4)), vec),
        st.tuples(st.just("wall_query"), pick(st.integers(-2, 4))),
        st.tuples(st.just("velocity"), st.integers(0, 11),
                  st.tuples(*[st.one_of(st.floats(-1, 1), st.sampled_from(_SPECIAL))] * 3)),
        st.tuples(st.just("run"), st.one_of(st.integers(-5, 300), bounded_nasty())),
        st.tuples(st.just("save_load"), st.booleans()),
        st.tuples(st.just("rebuild"),),
    )


SETTER_NAMES = SYSTEM_NAMES + ["point", "normal", "axis", "radius", "velocity", "material", "wall", "grain index",
                               "index", "steps", "name", "friction", "restitution", "poisson_ratio", "cylinder",
                               "plane", "incompatible function arguments", "state", "indices"]


def _apply(sysm, op):
    kind, args = op[0], op[1:]
    if kind == "add_plate":
        p, n, v, fr, E, nu, e, name = args
        sysm.add_plate(p, n, v, friction=fr, youngs_modulus=E, poisson_ratio=nu, restitution=e, name=name)
    elif kind == "add_confining_cylinder":
        p, a, rad, fr = args
        sysm.add_confining_cylinder(p, a, rad, friction=fr)
    elif kind == "set_dt":
        sysm.set_dt(args[0], allow_unstable=args[1])
    elif kind in ("time_scale", "local_damping", "gravity"):
        setattr(sysm, kind, args[0])
    elif kind == "physics":
        sysm.physics = args[0]
    elif kind == "fix":
        sysm.fix(args[0], args[1])
    elif kind == "set_wall_velocity":
        sysm.set_wall_velocity(args[0], args[1])
    elif kind == "wall_query":
        k = args[0]
        for f in (sysm.wall_force, sysm.wall_point, sysm.wall_velocity, sysm.wall_work, sysm.wall_name,
                  sysm.wall_contacts):
            f(k)
    elif kind == "velocity":
        sysm.velocities[args[0] % sysm.n_grains] = args[1]
        sysm.invalidate_forces()
    elif kind == "run":
        sysm.run(args[0])
    elif kind == "save_load":
        state = sysm.save_state()
        sysm.load_state(state if args[0] else state[: len(state) // 2])
    elif kind == "rebuild":
        sysm.rebuild_neighbors()


@cases(150, 1500)
@given(st.lists(_ops(), min_size=1, max_size=6), st.sampled_from(["ice", "hertz"]))
def test_system_setters(ops, law):
    sysm = sd.System(cluster_sample(), contact_law=law, threads=1, gravity=(0, 0, -9.81))
    poisoned = False  # the caller wrote a non-finite velocity: the next step must refuse it
    for op in ops:
        test = f"System.{op[0]}"
        outcome, _ = attempt(test, lambda: _apply(sysm, op), SETTER_NAMES, op)
        if outcome == "NumericalInstabilityError":
            return  # the run stopped with a clear error
        if op[0] == "velocity":  # non-finite, or so fast that the kinetic energy overflows
            v = sysm.velocities
            poisoned = not (np.all(np.isfinite(v)) and np.abs(v).max() < 1e100)
        if not poisoned:  # whatever was refused left the System usable, nothing turned NaN silently
            assert_finite_system(sysm, test)
    out, _ = attempt("System.run (after setters)", lambda: sysm.run(20), SETTER_NAMES, ops)
    if out == "ran":
        assert not poisoned, "a non-finite velocity ran silently"
        assert_finite_system(sysm, "after setters")


@cases(60, 600)
@given(st.data())
def test_load_state_damaged(data):
    """A damaged checkpoint state is refused or, if structurally sound, runs (or reports a blow-up)."""
    sysm = sd.System(cluster_sample(), threads=1)
    sysm.add_plate((0, 0, 0), (0, 0, 1))
    sysm.run(20)
    state = bytearray(sysm.save_state())
    how = data.draw(st.sampled_from(["flip", "flip", "truncate", "extend", "random", "zero"]), label="how")
    if how == "flip":
        for _ in range(data.draw(st.integers(1, 8), label="flips")):
            k = data.draw(st.integers(0, len(state) - 1), label="at")
            state[k] ^= 1 << data.draw(st.integers(0, 7), label="bit")
    elif how == "truncate":
        state = state[: data.draw(st.integers(0, len(state) - 1), label="length")]
    elif how == "extend":
        state += data.draw(st.binary(min_size=1, max_size=16), label="tail")
    elif how == "random":
        state = bytearray(data.draw(st.binary(max_size=len(state)), label="bytes"))
    elif how == "zero":
        k = data.draw(st.integers(0, len(state) - 8), label="at")
        state[k:k + 8] = b"\xff" * 8

    def go():
        sysm.load_state(bytes(state))
        sysm.run(10)
        assert_finite_system(sysm, "damaged state")

    attempt("System.load_state(damaged)", go, ["checkpoint", "state"], how)


# ---------------------------------------------------------------------------------------
# Loader

LOADER_NAMES = ["mode", "strain_rate", "centre", "radius", "plate", "cylinder", "z_bottom", "z_top", "ramp_strain",
                "strain", "material", "friction", "restitution", "poisson_ratio", "incompatible", "system"]


def _material():
    def make(fr, E, nu, e):
        m = sd.WallMaterial()
        for k, v in (("friction", fr), ("youngs_modulus", E), ("poisson_ratio", nu), ("restitution", e)):
            setattr(m, k, v)
        return m

    fl = st.one_of(st.floats(0, 1), st.sampled_from(_SPECIAL))
    return st.one_of(st.just(sd.wall_material()), st.builds(make, fl, st.one_of(st.just(0.0), st.floats(-1, 1e10), st.just(INF)),
                                                            fl, fl), nasty())


LOADER_VALID = {
    "mode": st.sampled_from(["unconfined", "confined", "squeeze"]), "strain_rate": st.floats(1e-3, 10),
    "centre": st.tuples(st.floats(-1e-3, 1e-3), st.floats(-1e-3, 1e-3), st.floats(-1e-3, 1e-3)),
    "radius": st.floats(1e-3, 0.02), "plate": _material(), "cylinder": _material(),
    "z_bottom": st.one_of(st.just(NAN), st.floats(-0.01, 0.01)), "z_top": st.one_of(st.just(NAN), st.floats(0.005, 0.04)),
    "ramp_strain": st.floats(0, 0.6), "target": st.floats(0, 2e-3),
}
LOADER_BASE = dict(mode="unconfined", strain_rate=1.0, centre=(R / 2, R / 2, 0.0), radius=0.008,
                   plate=sd.wall_material(), cylinder=sd.wall_material(), z_bottom=NAN, z_top=NAN, ramp_strain=5e-4,
                   target=5e-4)


@cases(60, 1000)
@given(st.data())
def test_loader(data):
    names = data.draw(st.lists(st.sampled_from(sorted(LOADER_VALID)), min_size=1, max_size=3, unique=True))
    kw = dict(LOADER_BASE)
    kw.update({n: data.draw(pick(LOADER_VALID[n]), label=n) for n in names})
    time_scale = data.draw(st.sampled_from([1.0, 100.0, 1e4]), label="time_scale")
    sysm = sd.System(cluster_sample(), threads=1, time_scale=time_scale)
    holder = {}

    def build():
        holder["l"] = sd.Loader(sysm, kw["mode"], kw["strain_rate"], kw["centre"], kw["radius"], kw["plate"],
                                kw["cylinder"], kw["z_bottom"], kw["z_top"])

    out, _ = attempt("Loader(...)", build, LOADER_NAMES, kw)
    if out != "ran":
        assert sysm.n_walls == 0, "a refused Loader left walls in the System"
        return
    loader = holder["l"]
    out, _ = attempt("Loader.ramp_strain", lambda: setattr(loader, "ramp_strain", kw["ramp_strain"]), LOADER_NAMES, kw)
    if out != "ran":
        return
    target = kw["target"]
    # a bounded amount of work: skip targets that need many steps (long runs are tested
    # elsewhere); the absurd ones (> 1e12 steps) must be refused, and are tried
    try:
        steps = (float(target) + 2 * float(kw["ramp_strain"])) / loader.strain_rate / (time_scale * sysm.dt)
    except (TypeError, ValueError, ZeroDivisionError, OverflowError):
        steps = 0.0  # refused
    if 3000 < steps <= 1e12:
        return

    def go():
        loader.advance_to_strain(target)
        assert_finite_system(sysm, "Loader.advance_to_strain")
        assert all(math.isfinite(v) for v in loader.state().values())
        f, e = loader.take_mean_forces()
        assert math.isfinite(f) and math.isfinite(e)

    attempt("Loader.advance_to_strain", go, LOADER_NAMES, kw)


# ---------------------------------------------------------------------------------------
# compression_test

CT_BASE = dict(mode="unconfined", strain_rate=4e-2, temperature_c=-10.0, final_strain=1e-3, record_every=5e-4,
               time_scaling=100.0, progress=False, threads=1, budget=3e5)
CT_VALID = {
    "mode": st.sampled_from(["unconfined", "confined", "triaxial"]), "strain_rate": st.floats(1e-9, 200),
    "temperature_c": st.floats(-60, 1), "final_strain": st.floats(0, 3e-3), "record_every": st.floats(0, 3e-3),
    "snapshot_strains": st.lists(st.floats(0, 3e-3), max_size=3),
    "time_scaling": st.one_of(st.sampled_from(["auto", "real-time", "fast"]), st.floats(0.5, 1e4)),
    "physics": st.one_of(st.just("auto"), st.dictionaries(st.sampled_from(PHYSICS_SWITCHES + ("magic",)), st.booleans(),
                                                          max_size=3)),
    "ramp_strain": st.floats(0, 0.6), "plate_friction": st.floats(-0.5, 2.5), "wall_friction": st.floats(-0.5, 2.5),
    "contact_law": st.sampled_from(["ice", "hertz", "quantum"]), "local_damping": st.one_of(st.none(), st.floats(0, 1)),
    "budget": st.floats(0, 1e6), "strict": st.booleans(), "threads": st.integers(-1, 2),
    "checkpoint": st.one_of(st.none(), st.integers(0, 5)), "checkpoint_every": st.floats(-1, 0.01),
    "tensile_strength": st.floats(1e4, 1e7), "bond_formation_time": st.floats(0, 10), "dt": st.floats(1e-12, 1e-6),
    "max_particle_steps": st.floats(1, 1e8),
}
CT_NAMES = list(CT_VALID) + SYSTEM_NAMES + ["sample", "inertial number", "particle-steps"]


def _estimated_particle_steps(sample, kw):
    """Cost of a case before running it (None if the arguments do not even get that far)."""
    from snowdem.timescale import choose_time_scaling

    try:
        dt = kw.get("dt") or 3e-7
        ts = choose_time_scaling(sample.n_grains, float(dt), float(kw["strain_rate"]), float(kw["final_strain"]),
                                 float(kw["temperature_c"]), 2 * R, time_scaling=kw["time_scaling"],
                                 budget=float(kw["budget"]))
        return ts.estimated_particle_steps
    except Exception:  # noqa: BLE001 - refused arguments cost nothing
        return None


@cases(40, 900)
@given(data=st.data())
def test_compression_test_arguments(data, tmp_path_factory):
    names = data.draw(st.lists(st.sampled_from(sorted(CT_VALID)), min_size=0, max_size=3, unique=True))
    kw = dict(CT_BASE)
    kw.update({n: data.draw(pick(CT_VALID[n]), label=n) for n in names})
    if kw.get("checkpoint") is not None and isinstance(kw["checkpoint"], int) and not isinstance(kw["checkpoint"], bool):
        if data.draw(st.booleans(), label="checkpoint as path"):
            kw["checkpoint"] = str(tmp_path_factory.mktemp("ck") / "ck.pkl")
    sample = data.draw(st.sampled_from(["column", "cluster"]), label="sample")
    s = column_sample(5) if sample == "column" else cluster_sample()
    cost = _estimated_particle_steps(s, kw)
    assume(cost is None or cost < 3e5)   # keep every case cheap

    def go():
        r = sd.compression_test(s, **kw)
        assert_finite_result(r, "compression_test")
        return r

    attempt("compression_test", go, CT_NAMES, kw)


# ---------------------------------------------------------------------------------------
# damaged files

@pytest.fixture(scope="module")
def good_files(tmp_path_factory):
    d = tmp_path_factory.mktemp("files")
    s = cluster_sample()
    s.save(str(d / "sample.h5"))
    r = sd.compression_test(s, final_strain=1e-3, record_every=5e-4, time_scaling=100, progress=False, threads=1,
                            snapshot_strains=(5e-4,), strain_rate=4e-2)
    sd.save_result(r, str(d / "result.h5"))
    return {"sample": (d / "sample.h5").read_bytes(), "result": (d / "result.h5").read_bytes()}


@cases(60, 600)
@given(data=st.data())
def test_damaged_files(data, good_files, tmp_path_factory):
    kind = data.draw(st.sampled_from(["sample", "result"]), label="kind")
    raw = bytearray(good_files[kind])
    how = data.draw(st.sampled_from(["truncate", "flip", "zero-block", "empty", "text"]), label="how")
    if how == "truncate":
        raw = raw[: data.draw(st.integers(0, len(raw) - 1), label="length")]
    elif how == "flip":
        for _ in range(data.draw(st.integers(1, 20), label="flips")):
            raw[data.draw(st.integers(0, len(raw) - 1))] ^= 0xFF
    elif how == "zero-block":
        k = data.draw(st.integers(0, len(raw) - 1), label="at")
        raw[k:k + 512] = bytes(len(raw[k:k + 512]))
    elif how == "empty":
        raw = bytearray()
    else:
        raw = bytearray(b"density = 408\n")
    path = tmp_path_factory.mktemp("bad") / f"{kind}.h5"
    path.write_bytes(bytes(raw))
    loader = data.draw(st.sampled_from([sd.load, sd.load_sample if kind == "sample" else sd.load_result]))

    def go():
        obj = loader(str(path))
        if isinstance(obj, sd.CompressionResult):
            for v in obj.series.values():
                np.asarray(v)
        return obj

    out, _ = attempt("load(damaged file)", go, [str(path)], how)
    assert out in ("ran", "ValueError"), out


# ---------------------------------------------------------------------------------------
# the thorough campaign, in a subprocess

@pytest.mark.slow
def test_thorough_campaign(tmp_path):
    """>= 10,000 cases of the thorough profile in a child pytest (a crash there fails this test)."""
    if THOROUGH:
        pytest.skip("already running the thorough profile")
    report = tmp_path / "fuzz-report.json"
    env = {**os.environ, "SNOWDEM_FUZZ_PROFILE": "thorough", "SNOWDEM_FUZZ_REPORT": str(report),
           "SNOWDEM_FUZZ_LOG": str(tmp_path / "cases.log")}
    r = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", __file__, "-m", "not slow"],
                       env=env, capture_output=True, text=True)
    tail = "\n".join(r.stdout.splitlines()[-40:])
    assert r.returncode == 0, f"thorough fuzzing failed (exit {r.returncode}):\n{tail}\n{r.stderr[-3000:]}\n" \
                              f"last case: {(tmp_path / 'cases.log').read_text().splitlines()[-1:]}"
    rep = json.loads(report.read_text())
    print(json.dumps(rep["total"], indent=1), rep["cases"])
    assert rep["cases"] >= 10_000
    assert set(rep["total"]) <= {"ran", "ValueError", "TypeError", "IndexError", "MemoryError",
                                 "NumericalInstabilityError"}
