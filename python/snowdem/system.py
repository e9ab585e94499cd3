"""The Python face of the C++ engine: System (a running simulation), Sample and Loader.

Arguments are checked here and again in C++ before anything runs; a bad value raises
ValueError (or TypeError) naming the parameter, its value and what is allowed.
"""
import math

import numpy as np

from . import _core
from ._resources import check_memory, system_bytes
from ._units import check_bool, check_int, check_number, check_str, kelvin

Physics = _core.Physics
WallMaterial = _core.WallMaterial
NumericalInstabilityError = _core.NumericalInstabilityError

#: options of System beyond the named keyword arguments, with their meaning
SYSTEM_OPTIONS = {
    "timestep_fraction": "default dt as a fraction of critical_timestep() (0, 1]",
    "allow_unstable_timestep": "accept a dt above the stability limit (for stability studies)",
    "skin": "Verlet skin (m); default 0.1 mean radius",
    "local_damping": "Cundall local damping coefficient [0, 1)",
    "youngs_modulus": "grain Young's modulus (Pa); default from the ice law at the temperature",
    "poisson_ratio": "grain Poisson ratio; default from the ice law",
    "density": "grain density (kg/m^3); default 917",
    "friction": "Coulomb friction of the Hertz law (or of the ice law when ice_friction_law=False)",
    "restitution": "restitution of the Hertz law (0, 1]",
    "indentation_time": "loading time (s) at which the hardness of the ice law is taken",
    "tangential_spring_ratio": "ice law: k_t / k_l (-1 = Mindlin ratio, default; 0 = eq. 9 as printed, purely viscous)",
    "tangential_damping_ratio": "ice law: c_t = 2 zeta sqrt(m* k_l)",
    "ice_friction_law": "ice law: friction from eq. 5 (True) or the constant `friction`",
    "restitution_reference_velocity": "impact speed (m/s) used for the ice-law stability limit",
    "creep_integrator": "'exact' (default), 'implicit' or 'explicit' (paper eq. 12, for comparison)",
    "creep_interval": "multi-rate creep: update the bonds' creep (with its pressure melting and neck growth) every N steps over the time since the last update, N in [1, 1000] (default 1 = every step), or 'auto': the run chooses N (up to AUTO_CREEP_INTERVAL_MAX) to keep (N - 1) x within half of creep_split_limit (docs/numerics.md)",
    "tensile_strength": "bond tensile strength (Pa)",
    "compressive_strength": "bond compressive strength (Pa)",
    "max_bond_radius_ratio": "cap of the neck radius relative to the smaller grain (0, 1]",
    "bond_damping_ratio": "bond dashpots as a fraction of critical damping per mode [0, 1]",
    "fracture_criterion": "'nominal' (default: mean neck stresses) or 'peripheral' (normal + bending, shear + torsion at the neck edge)",
    "bond_formation_time": "physical contact time (s) before a lasting contact sinters a bond",
    "bond_formation_radius_ratio": "smallest neck/grain radius ratio of a new bond (0: sintering law)",
    "bond_formation_strength_factor": "strength of new bonds relative to the ice strengths",
    "sintering_growth_factor": "fraction of a neck's creep shortening that grows it (eq. 16) [0, 1e6]; 1 = all (default), 1/F = bulk-ice creep",
    "max_initial_overlap": "largest allowed overlap of unbonded grains, fraction of the smaller radius",
    "initial_overlap_plastic": "initial overlaps are permanent flattening: contacts start at zero force",
    "max_speed": "grain speed (m/s) counted as a numerical blow-up",
    "energy_check_interval": "steps between energy-balance checks",
    "track_orientations": "integrate the grains' orientations (True, default); False skips them (output only: no force depends on them) and `orientations` then raises",
}


#: the physics switches of a run (snowdem.Physics), in a fixed order
PHYSICS_SWITCHES = ("creep", "sintering_growth", "bond_formation", "bond_aging", "pressure_melting",
                    "rotation", "fracture")


def _make_physics(physics):
    if physics is None:
        return _core.Physics()
    if isinstance(physics, _core.Physics):
        return physics
    if isinstance(physics, dict):
        p = _core.Physics()
        allowed = PHYSICS_SWITCHES
        for k, v in physics.items():
            if k not in allowed:
                raise ValueError(f"physics switch {k!r} is not known: choose from {', '.join(allowed)}")
            if not isinstance(v, (bool, np.bool_)):
                raise TypeError(f"physics switch {k} must be True or False, got {v!r}")
            setattr(p, k, bool(v))
        return p
    raise TypeError(f"physics must be a snowdem.Physics or a dict of switches, got {type(physics).__name__}")


def physics_dict(physics):
    """The switches of a Physics object as a plain dict (for records and files)."""
    return {k: bool(getattr(physics, k)) for k in PHYSICS_SWITCHES}


def _vector3(value, name):
    try:
        a = np.asarray(value)
        if a.dtype == bool or not (np.issubdtype(a.dtype, np.floating) or np.issubdtype(a.dtype, np.integer)):
            raise TypeError
        v = a.astype(float).reshape(3)
    except (TypeError, ValueError, OverflowError):
        raise ValueError(f"{name} = {value!r} is not allowed: it must be three numbers") from None
    if not np.all(np.isfinite(v)):
        raise ValueError(f"{name} = {value!r} is not allowed: it must be finite")
    return v


class System(_core.System):
    """A running DEM simulation of ice grains.

    Parameters
    ----------
    sample : snowdem.Sample
    contact_law : "ice" (paper eqs. 8-9, default) or "hertz" (Hertz-Mindlin, verification)
    temperature_c : run temperature in Celsius (below 0)
    gravity : (3,) m/s^2
    dt : time step (s); default ``timestep_fraction * critical_timestep()``
    time_scale : S >= 1; loading and dynamics run S times faster, rate laws see physical time
    physics : snowdem.Physics or dict of switches
    ice : snowdem.ice.IceParams with other constants
    threads : OpenMP threads (0 = automatic: one per 1,000 grains, at least one, at most all cores --
        a small sample's step is too short for two threads to pay)
    **options : see ``snowdem.system.SYSTEM_OPTIONS``
    """

    def __init__(self, sample, *, contact_law="ice", temperature_c=-10.0, gravity=(0.0, 0.0, -9.81),
                 dt=None, time_scale=1.0, physics=None, ice=None, threads=0, **options):
        if not isinstance(sample, _core.Sample):
            raise TypeError(f"sample must be a snowdem.Sample, got {type(sample).__name__}")
        unknown = sorted(map(str, set(options) - set(SYSTEM_OPTIONS)))
        if unknown:
            raise TypeError(f"unknown System option(s) {', '.join(unknown)}; known options: "
                            f"contact_law, temperature_c, gravity, dt, time_scale, physics, ice, threads, "
                            f"{', '.join(sorted(SYSTEM_OPTIONS))}")
        check_str(contact_law, "contact_law", ("ice", "hertz"))
        cfg = _core.SystemConfig()
        cfg.contact_law = contact_law
        cfg.temperature = kelvin(temperature_c)
        cfg.gravity = _vector3(gravity, "gravity")
        if dt is not None:
            dt = check_number(dt, "dt", "s")
            if not math.isfinite(dt) or dt <= 0:
                raise ValueError(f"dt = {dt!r} s is not allowed: the time step must be a finite number > 0")
            cfg.dt = dt
        cfg.time_scale = check_number(time_scale, "time_scale")
        cfg.physics = _make_physics(physics)
        if ice is not None:
            if not isinstance(ice, _core.IceParams):
                raise TypeError(f"ice must be a snowdem.ice.IceParams, got {type(ice).__name__}")
            cfg.ice = ice
        cfg.threads = check_int(threads, "threads", 0, MAX_THREADS)
        for k, v in options.items():
            if k == "creep_interval" and isinstance(v, str):
                if v != "auto":
                    raise ValueError(f"creep_interval = {v!r} is not allowed: it must be a whole number of steps in "
                                     f"[1, 1000] or 'auto'")
                cfg.creep_interval_auto = True  # the run chooses N, up to AUTO_CREEP_INTERVAL_MAX
                cfg.creep_interval = AUTO_CREEP_INTERVAL_MAX
                continue
            setattr(cfg, k, v)  # the setters name the option in a type error
        # refuse a sample too large for this machine before the engine allocates it
        check_memory(system_bytes(sample.n_grains, sample.n_bonds),
                     f"a System of {sample.n_grains} grains and {sample.n_bonds} bonds")
        super().__init__(sample, cfg)
        self.temperature_c = float(temperature_c)
        self.sample = sample

    # checked setters: a wrong type raises TypeError naming the attribute --------------
    @property
    def time_scale(self):
        return _core.System.time_scale.fget(self)

    @time_scale.setter
    def time_scale(self, S):
        _core.System.time_scale.fset(self, check_number(S, "time_scale"))

    @property
    def local_damping(self):
        return _core.System.local_damping.fget(self)

    @local_damping.setter
    def local_damping(self, a):
        _core.System.local_damping.fset(self, check_number(a, "local_damping"))

    @property
    def gravity(self):
        return _core.System.gravity.fget(self)

    @gravity.setter
    def gravity(self, g):
        _core.System.gravity.fset(self, _vector3(g, "gravity"))

    @property
    def physics(self):
        return _core.System.physics.fget(self)

    @physics.setter
    def physics(self, p):
        """A snowdem.Physics or a dict of switches (the others keep their values)."""
        if isinstance(p, dict):
            current = physics_dict(self.physics)
            _make_physics(p)  # names an unknown switch or a non-bool value
            p = _make_physics({**current, **p})
        elif not isinstance(p, _core.Physics):
            raise TypeError(f"physics must be a snowdem.Physics or a dict of switches, got {type(p).__name__}")
        _core.System.physics.fset(self, p)

    def set_dt(self, dt, allow_unstable=False):
        """Fix the time step (s); refused above critical_timestep() unless allow_unstable."""
        return super().set_dt(check_number(dt, "dt", "s"), check_bool(allow_unstable, "allow_unstable"))

    def run(self, steps):
        """Advance the given number of time steps (Ctrl-C safe)."""
        return super().run(check_int(steps, "steps", 0))

    def set_wall_velocity(self, index, velocity):
        return super().set_wall_velocity(self._index(index, self.n_walls, "wall index"), _vector3(velocity, "velocity"))

    def set_fixed(self, index, fixed=True):
        """A fixed grain keeps its current (editable) velocities: a kinematic boundary grain."""
        return super().set_fixed(self._index(index, self.n_grains, "grain index"), check_bool(fixed, "fixed"))

    @staticmethod
    def _index(index, n, name):
        i = check_int(index, name)
        if not 0 <= i < n:
            raise IndexError(f"{name} {i} is out of range [0, {n})")
        return i

    # convenience -------------------------------------------------------------------
    def add_plate(self, point, normal, velocity=(0.0, 0.0, 0.0), friction=0.2, youngs_modulus=0.0,
                  poisson_ratio=0.3, restitution=1.0, name=""):
        """Add a rigid (or elastic) plane wall; returns its index."""
        return self.add_plane(_vector3(point, "point"), _vector3(normal, "normal"),
                              _vector3(velocity, "velocity"),
                              wall_material(friction, youngs_modulus, poisson_ratio, restitution),
                              check_str(name, "name"))

    def add_confining_cylinder(self, point, axis, radius, friction=0.2, youngs_modulus=0.0,
                               poisson_ratio=0.3, restitution=1.0, name=""):
        """Add a rigid cylinder that keeps the grains inside; returns its index."""
        return self.add_cylinder(_vector3(point, "point"), _vector3(axis, "axis"), check_number(radius, "radius", "m"),
                                 wall_material(friction, youngs_modulus, poisson_ratio, restitution),
                                 check_str(name, "name"))

    def total_energy(self):
        """Kinetic + potential + stored elastic energy (J)."""
        e = self.energy()
        return (e["kinetic_translational"] + e["kinetic_rotational"] + e["gravitational"]
                + e["stored_contacts"] + e["stored_bonds"])

    def energy_balance(self):
        """Total energy plus everything dissipated minus the work of the walls (J); constant
        up to integration error."""
        e = self.energy()
        diss = sum(v for k, v in e.items() if k.startswith("dissipated_"))
        return self.total_energy() + diss - e["wall_work"] - e["external_work"]

    def fix(self, indices, fixed=True):
        """Make grains kinematic: they keep the velocities they are given (boundary grains)."""
        idx = np.atleast_1d(np.asarray(indices, dtype=object))
        if idx.ndim != 1:
            raise TypeError(f"indices must be a grain index or a 1-d sequence of them, got {indices!r}")
        checked = [self._index(i, self.n_grains, "grain index") for i in idx]
        fixed = check_bool(fixed, "fixed")
        for i in checked:
            self.set_fixed(i, fixed)


#: most OpenMP threads a System may ask for
MAX_THREADS = 256

#: the longest interval creep_interval='auto' chooses: the bonded step's gain from fewer creep
#: updates levels off by N = 8-16 (benchmarks/README.md), while the error bound grows with N - 1
AUTO_CREEP_INTERVAL_MAX = 16


def wall_material(friction=0.2, youngs_modulus=0.0, poisson_ratio=0.3, restitution=1.0):
    """A wall material: grain-wall friction, stiffness (0 = rigid), restitution (Hertz law)."""
    m = _core.WallMaterial()
    m.friction = check_number(friction, "friction")
    m.youngs_modulus = check_number(youngs_modulus, "youngs_modulus", "Pa")
    m.poisson_ratio = check_number(poisson_ratio, "poisson_ratio")
    m.restitution = check_number(restitution, "restitution")
    return m


class Loader(_core.Loader):
    """Plate-driven compression of a System (unconfined or confined): a fixed bottom plate, a top
    plate driven down at `strain_rate` (physical, 1/s), and for confined tests a rigid cylinder of
    `radius` about `centre`. z_bottom / z_top: plate heights (m), NaN = at the lowest / highest
    grain surface."""

    def __init__(self, system, mode, strain_rate, centre, radius, plate, cylinder, z_bottom=float("nan"),
                 z_top=float("nan")):
        if not isinstance(system, _core.System):
            raise TypeError(f"system must be a snowdem.System, got {type(system).__name__}")
        check_str(mode, "mode", ("unconfined", "confined"))
        for name, m in (("plate", plate), ("cylinder", cylinder)):
            if not isinstance(m, _core.WallMaterial):
                raise TypeError(f"{name} must be a snowdem.WallMaterial (snowdem.wall_material()), got {type(m).__name__}")
        super().__init__(system, mode, check_number(strain_rate, "strain_rate", "1/s"), _vector3(centre, "centre"),
                         check_number(radius, "radius", "m"), plate, cylinder, check_number(z_bottom, "z_bottom", "m"),
                         check_number(z_top, "z_top", "m"))

    @property
    def ramp_strain(self):
        return _core.Loader.ramp_strain.fget(self)

    @ramp_strain.setter
    def ramp_strain(self, value):
        _core.Loader.ramp_strain.fset(self, check_number(value, "ramp_strain"))

    @property
    def strain_rate(self):
        return _core.Loader.strain_rate.fget(self)

    @strain_rate.setter
    def strain_rate(self, value):
        _core.Loader.strain_rate.fset(self, check_number(value, "strain_rate", "1/s"))

    def advance_to_strain(self, strain):
        """Advance the system until the axial strain reaches the target (Ctrl-C safe)."""
        return super().advance_to_strain(check_number(strain, "strain"))

    def advance_towards(self, strain, max_steps):
        """Advance at most `max_steps` steps towards the target strain; True once it is reached."""
        return super().advance_towards(check_number(strain, "strain"), check_int(max_steps, "max_steps", 1))
