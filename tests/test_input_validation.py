"""Bad input is refused before anything runs, with the parameter, its value and the allowed range."""
import numpy as np
import pytest

import snowdem as sd


def _pair(r=2.5e-3):
    return sd.Sample(np.array([[0, 0, 0.0], [2.2 * r, 0, 0]]), np.full(2, r))


@pytest.mark.parametrize("radii,match", [([0.0, 1e-3], "radii"), ([-1e-3, 1e-3], "radii"),
                                         ([np.nan, 1e-3], "radii"), ([np.inf, 1e-3], "radii")])
def test_bad_radii(radii, match):
    with pytest.raises(ValueError, match=match):
        sd.Sample(np.zeros((2, 3)) + [[0, 0, 0], [1, 0, 0]], np.array(radii))


def test_bad_positions():
    with pytest.raises(ValueError, match="positions"):
        sd.Sample(np.array([[0, 0, np.nan], [1, 0, 0]]), np.full(2, 1e-3))
    with pytest.raises(ValueError, match="positions"):
        sd.Sample(np.zeros((2, 2)), np.full(2, 1e-3))
    with pytest.raises(ValueError, match="same length"):
        sd.Sample(np.zeros((3, 3)), np.full(2, 1e-3))


def test_overlapping_grains_refused():
    r = 2.5e-3
    s = sd.Sample(np.array([[0, 0, 0.0], [1.5 * r, 0, 0]]), np.full(2, r))
    with pytest.raises(ValueError, match="overlap"):
        sd.System(s, temperature_c=-10)


def test_bad_bonds():
    r = 2.5e-3
    pos = np.array([[0, 0, 0.0], [2 * r, 0, 0]])
    with pytest.raises(ValueError, match="bonds"):
        sd.Sample(pos, np.full(2, r), bonds=np.array([[0, 2]]), bond_radii=np.array([1e-3]))
    with pytest.raises(ValueError, match="bond_radii"):
        sd.Sample(pos, np.full(2, r), bonds=np.array([[0, 1]]), bond_radii=np.array([3e-3]))
    with pytest.raises(ValueError, match="bond_radii"):
        sd.Sample(pos, np.full(2, r), bonds=np.array([[0, 1]]))


@pytest.mark.parametrize("kwargs,match", [
    ({"dt": -1e-7}, "dt"), ({"dt": 0.0}, "dt"), ({"dt": float("nan")}, "dt"),
    ({"contact_law": "lj"}, "contact_law"), ({"temperature_c": 5.0}, "temperature_c"),
    ({"temperature_c": float("nan")}, "temperature_c"), ({"time_scale": 0.5}, "time_scale"),
    ({"friction": -0.1}, "friction"), ({"restitution": 1.5}, "restitution"),
    ({"local_damping": 1.0}, "local_damping"), ({"gravity": (0, 0, np.inf)}, "gravity"),
    ({"tensile_strength": 0.0}, "tensile_strength"), ({"creep_integrator": "rk4"}, "creep_integrator"),
    ({"physics": {"magic": True}}, "magic"), ({"threads": -1}, "threads"),
])
def test_bad_system_arguments(kwargs, match):
    with pytest.raises(ValueError, match=match):
        sd.System(_pair(), **kwargs)


def test_unknown_option_is_a_type_error():
    with pytest.raises(TypeError, match="unknown System option"):
        sd.System(_pair(), stiffness=3)


def test_timestep_above_stability_limit_refused():
    sysm = sd.System(_pair(), temperature_c=-10)
    crit = sysm.critical_timestep()
    with pytest.raises(ValueError, match="stability limit"):
        sysm.set_dt(1.5 * crit)
    with pytest.raises(ValueError, match="stability limit"):
        sd.System(_pair(), temperature_c=-10, dt=1.5 * crit)
    sysm.set_dt(1.5 * crit, allow_unstable=True)  # knowingly
    assert sysm.dt == pytest.approx(1.5 * crit)


def test_loader_arguments():
    sysm = sd.System(_pair(), temperature_c=-10)
    m = sd.wall_material()
    with pytest.raises(ValueError, match="mode"):
        sd.Loader(sysm, "squeeze", 1e-3, np.zeros(3), 0.01, m, m)
    with pytest.raises(ValueError, match="strain_rate"):
        sd.Loader(sysm, "unconfined", -1.0, np.zeros(3), 0.01, m, m)


# ---------------------------------------------------------------------------------------
# regressions: inputs that crashed, hung or went silently wrong before, found by tests/test_fuzz.py

def _cluster():
    r = 2.5e-3
    pos = np.array([(2 * r * i, 2 * r * j, r + 2 * r * k) for k in range(2) for j in range(2) for i in range(2)])
    bonds = np.array([(0, 1), (2, 3), (0, 2), (1, 3), (4, 5), (6, 7), (4, 6), (5, 7), (0, 4), (1, 5), (2, 6), (3, 7)])
    return sd.Sample(pos, np.full(8, r), bonds, np.full(len(bonds), 0.5 * r))


def test_refused_wall_leaves_no_half_made_wall():
    # the wall stayed in the System with no contact histories; the next wall segfaulted
    s = sd.System(_cluster(), threads=1)
    with pytest.raises(ValueError, match="restitution"):
        s.add_plate((0, 0, 0), (0, 0, 1), restitution=float("nan"))
    assert s.n_walls == 0
    s.add_plate((0, 0, 0), (0, 0, 1))
    with pytest.raises(ValueError, match="friction"):
        s.add_confining_cylinder((2.5e-3, 2.5e-3, 0), (0, 0, 1), 0.01, friction=-1)
    assert s.n_walls == 1
    s.run(50)


def test_refused_loader_leaves_no_plates():
    s = sd.System(_cluster(), threads=1)
    bad = sd.wall_material()
    bad.restitution = 0.0
    with pytest.raises(ValueError, match="cylinder material"):
        sd.Loader(s, "confined", 1.0, (2.5e-3, 2.5e-3, 0), 0.008, sd.wall_material(), bad)
    assert s.n_walls == 0
    with pytest.raises(ValueError, match="radius"):
        sd.Loader(s, "unconfined", 1.0, (0, 0, 0), 1e-320, sd.wall_material(), sd.wall_material())
    loader = sd.Loader(s, "unconfined", 5e-324, (0, 0, 0), 0.008, sd.wall_material(), sd.wall_material())
    with pytest.raises(ValueError, match="would take about inf steps"):  # was a hang
        loader.advance_to_strain(1e-3)
    with pytest.raises(ValueError, match="strain_rate"):
        sd.Loader(s, "unconfined", 1e300, (0, 0, 0), 0.008, sd.wall_material(), sd.wall_material())


@pytest.mark.parametrize("make,error,match", [
    (lambda: sd.Sample(np.array([[0, 0, 0.0], [1e300, 0, 0]]), np.full(2, 1e-3)), ValueError, "positions"),
    (lambda: sd.Sample(np.array([[0, 0, 0.0], [1, 0, 0]]), np.array([1e-300, 1e-3])), ValueError, "radii"),
    (lambda: sd.Sample(np.zeros((2, 3)) + [[0, 0, 0], [1, 0, 0]], np.full(2, 1e-3), np.array([[0, 2 ** 32 + 1]]),
                       np.array([1e-4])), ValueError, "bonds"),   # was truncated to the bond (0, 1)
    (lambda: sd.Sample(np.zeros((2, 3)) + [[0, 0, 0], [1, 0, 0]], np.full(2, 1e-3), np.array([[0.5, 1.0]]),
                       np.array([1e-4])), ValueError, "whole grain indices"),
    (lambda: sd.Sample(np.array([["a", "b", "c"]]), np.array([1e-3])), TypeError, "positions"),
    (lambda: sd.System(_pair(), threads=10 ** 9), ValueError, "threads"),
    (lambda: sd.System(_pair(), skin="a"), TypeError, "skin"),
    (lambda: sd.System(_pair(), time_scale=""), TypeError, "time_scale"),
    (lambda: sd.System(_pair(), restitution_reference_velocity=0.0), ValueError, "restitution_reference_velocity"),
    (lambda: sd.System(_pair(), tensile_strength=1e-320), ValueError, "tensile_strength"),
    (lambda: sd.System(_pair(), allow_unstable_timestep=0.0), TypeError, "allow_unstable_timestep"),
    (lambda: sd.System(_pair()).fix(float("inf")), TypeError, "grain index"),   # was OverflowError
    (lambda: sd.System(_pair()).add_plate((0, 0, -1), (0, 0, 1), youngs_modulus=-1.0), ValueError, "youngs_modulus"),
    # a denormal wall modulus gave the Hertz wall contact NaN energies (thorough fuzzing, session 13)
    (lambda: sd.System(_pair(), contact_law="hertz").add_plate((0, 0, -1), (0, 0, 1), youngs_modulus=1e-320),
     ValueError, r"youngs_modulus = .*\[1, 1e15\] Pa"),
    (lambda: sd.System(_pair()).add_plate((0, 0, -1), (0, 0, 1), youngs_modulus=float("nan")), ValueError,
     "youngs_modulus"),
    (lambda: setattr(sd.Physics(), "creep", 1.5), TypeError, "Physics.creep"),  # was taken as True
    (lambda: setattr(sd.ice.IceParams(), "creep_exponent", "3"), TypeError, "IceParams.creep_exponent"),
    (lambda: sd.SampleSpec(radius=1.8e276).validate(), ValueError, "radius"),       # was OverflowError
    (lambda: sd.generate_sample(3), TypeError, "spec"),                               # was AttributeError
])
def test_fuzz_regressions(make, error, match):
    with pytest.raises(error, match=match):
        make()


@pytest.mark.parametrize("field,value", [("youngs_modulus_ref", -1.0), ("creep_prefactor_cold", float("nan")),
                                         ("hardness_reference_time", 0.0), ("restitution_quasi_elastic", 2.0),
                                         ("shear_modulus_ref", 1.2e183)])
def test_ice_constants_are_checked(field, value):
    # NaN or out-of-range constants gave silent NaN energies or a NaN time step
    p = sd.ice.IceParams()
    setattr(p, field, value)
    with pytest.raises(ValueError, match="ice"):
        sd.System(_pair(), ice=p)


def test_runaway_step_is_a_blow_up_not_a_vector_error():
    # a grain thrown to 1e300 m reached the neighbour grid: std::length_error
    s = sd.System(_pair(), threads=1)
    s.fix(0)
    s.velocities[0] = (1.0, 0, 0)
    s.set_dt(1e300, allow_unstable=True)
    with pytest.raises(sd.NumericalInstabilityError, match="left the domain|blow-up"):
        s.run(2)


@pytest.mark.parametrize("kwargs,error,match", [
    ({"checkpoint": 3}, TypeError, "checkpoint"),    # os.path.exists(3) looked at file descriptor 3
    ({"snapshot_strains": 0.001}, TypeError, "snapshot_strains"),
    ({"time_scaling": True}, TypeError, "time_scaling"),  # was taken as real time
    ({"budget": "x"}, TypeError, "budget"),
    ({"record_every": 1e-308}, ValueError, "record_every"),  # was a 1e305-element array
    ({"final_strain": 1e-38, "record_every": 1e-38}, ValueError, "final_strain"),
    ({"tensile_strength": 1e-320}, ValueError, "tensile_strength"),  # was ZeroDivisionError
    ({"dt": 1e-300}, ValueError, "particle-steps"),  # would have run for ever
])
def test_compression_test_fuzz_regressions(kwargs, error, match):
    args = {"strain_rate": 4e-2, "final_strain": 1e-3, "record_every": 5e-4, "time_scaling": 100.0,
            "progress": False, "threads": 1, **kwargs}
    with pytest.raises(error, match=match):
        sd.compression_test(_cluster(), **args)


def test_numpy_time_scaling_is_a_number():
    r = sd.compression_test(_cluster(), strain_rate=4e-2, final_strain=1e-3, record_every=5e-4,
                            time_scaling=np.int64(100), progress=False, threads=1)
    assert r.settings["time_scaling"]["time_scale"] == 100.0
    from snowdem.timescale import choose_time_scaling

    ts = choose_time_scaling(10, 1e-310, 4e-3, 0.3, -10, 5e-3, time_scaling="real-time")  # was OverflowError
    assert ts.estimated_steps == float("inf")
