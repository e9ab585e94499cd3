"""compression_test: one deformation-controlled compression test of a snow sample.

The bottom plate is fixed, the top plate moves down at a constant (physical) strain rate; a
rigid cylinder confines the sample in "confined" tests. The time scaling and the physics
switches are chosen from the rate and temperature (timescale.py) unless given, and recorded
with every other setting in the result. Long runs show progress and can be checkpointed;
an interrupted run resumes from its last checkpoint to the same numbers.
"""
from collections.abc import Iterable, Mapping
import hashlib
import math
import os
import pickle
import sys
import time

import numpy as np

from . import _core, ice
from ._provenance import provenance
from ._units import check_bool, check_number, check_positive, check_range, check_str, kelvin
from .result import SERIES, CompressionResult
from .sample import Sample, infer_mould, mould_area
from .system import PHYSICS_SWITCHES, System, physics_dict, wall_material
from .timescale import (QUASI_STATIC_INERTIAL_NUMBER, REFERENCE_STRESS, DEFAULT_BUDGET, choose_time_scaling,
                        inertial_number, physics_rules)


class CheckpointError(ValueError):
    """A checkpoint file that cannot resume this run: unreadable, damaged, or written by another
    snowdem version or a run with other settings (a sweep then starts the run afresh)."""


CHECKPOINT_FORMAT = "snowdem-compression-checkpoint"
CHECKPOINT_VERSION = 1
#: Cundall local damping of time-scaled runs. Off: measured, it biases the strength upwards
#: (local damping 0.1 at S = 16 raised the yield strength by 21 % over the undamped run, which
#: is within 5 % of real time), because every grain moves one way under compression.
SCALED_RUN_DAMPING = 0.0
#: runs estimated above this many particle-steps are refused (about 200 days on 2 cores): an
#: accidental dt or time scaling that would make the run go on for ever
MAX_PARTICLE_STEPS = 1e13
#: most records (final_strain / record_every) and snapshots a test may ask for
MAX_RECORDS = 1_000_000


def _validate(sample, mode, strain_rate, temperature_c, final_strain, record_every, snapshot_strains,
              plate_friction, wall_friction, time_scaling="auto", physics="auto", ramp_strain=0.0, local_damping=None,
              budget=DEFAULT_BUDGET, strict=False, progress=None, checkpoint=None, checkpoint_every=0.01,
              max_particle_steps=MAX_PARTICLE_STEPS, system_options=None):
    if not isinstance(sample, _core.Sample):
        raise TypeError(f"sample must be a snowdem.Sample, got {type(sample).__name__}")
    _validate_arguments(mode, strain_rate, temperature_c, final_strain, record_every, snapshot_strains,
                        plate_friction, wall_friction, time_scaling, physics, ramp_strain, local_damping, budget,
                        strict, progress, checkpoint, checkpoint_every, max_particle_steps, system_options)
    if sample.n_bonds == 0:
        import warnings

        warnings.warn("the sample has no bonds: it behaves as a cohesionless granular packing", stacklevel=3)


def check_arguments(**settings):
    """Check compression_test settings without a sample (a sweep checks its points before any
    run): raises TypeError / ValueError naming the setting; unknown names are a TypeError."""
    import inspect

    from .system import SYSTEM_OPTIONS

    sig = inspect.signature(compression_test)
    known = set(sig.parameters) - {"sample", "system_options"}
    system_options = {k: v for k, v in settings.items() if k in SYSTEM_OPTIONS and k not in known}
    unknown = sorted(map(str, set(settings) - known - set(system_options)))
    if unknown:
        raise TypeError(f"unknown compression_test setting(s) {', '.join(unknown)}")
    a = sig.bind(None, **{k: v for k, v in settings.items() if k in known})
    a.apply_defaults()
    v = a.arguments
    _validate_arguments(v["mode"], v["strain_rate"], v["temperature_c"], v["final_strain"], v["record_every"],
                        v["snapshot_strains"], v["plate_friction"], v["wall_friction"], v["time_scaling"],
                        v["physics"], v["ramp_strain"], v["local_damping"], v["budget"], v["strict"], v["progress"],
                        v["checkpoint"], v["checkpoint_every"], v["max_particle_steps"], system_options)


def _validate_arguments(mode, strain_rate, temperature_c, final_strain, record_every, snapshot_strains,
                        plate_friction, wall_friction, time_scaling, physics, ramp_strain, local_damping, budget,
                        strict, progress, checkpoint, checkpoint_every, max_particle_steps, system_options):
    check_str(mode, "mode", ("unconfined", "confined"))
    check_range(strain_rate, "strain_rate", 1e-9, 100.0, "1/s")
    kelvin(temperature_c)
    check_range(final_strain, "final_strain", 1e-6, 0.9)
    check_range(record_every, "record_every", 0.0, final_strain, lo_open=True)
    n_records = (final_strain + 1e-12) / record_every  # as the targets are laid out below
    if n_records > MAX_RECORDS:
        raise ValueError(f"record_every = {record_every!r} is not allowed: it gives {n_records:.3g} "
                         f"records up to final_strain = {final_strain}, more than {MAX_RECORDS:,}")
    try:
        if isinstance(snapshot_strains, (str, bytes)) or not isinstance(snapshot_strains, Iterable):
            raise TypeError
        snapshot_strains = list(snapshot_strains)
    except TypeError:
        raise TypeError(f"snapshot_strains must be a sequence of strains, got {snapshot_strains!r}") from None
    if len(snapshot_strains) > MAX_RECORDS:
        raise ValueError(f"snapshot_strains holds {len(snapshot_strains)} strains, more than {MAX_RECORDS:,}")
    for e in snapshot_strains:
        check_range(e, "snapshot_strains", 0.0, final_strain)
    check_range(plate_friction, "plate_friction", 0.0, 2.0)
    check_range(wall_friction, "wall_friction", 0.0, 2.0)
    if isinstance(time_scaling, str):
        check_str(time_scaling, "time_scaling", ("auto", "real-time", "real", "none"))
    else:
        S = check_number(time_scaling, "time_scaling")
        if not (math.isfinite(S) and S >= 1):
            raise ValueError(f"time_scaling = {time_scaling!r} is not allowed: a number must be >= 1")
    if not (isinstance(physics, str) and physics == "auto") and not isinstance(physics, Mapping):
        raise TypeError(f"physics must be 'auto' or a dict of switches, got {physics!r}")
    check_range(ramp_strain, "ramp_strain", 0.0, 0.5, hi_open=True)
    if local_damping is not None:
        check_range(local_damping, "local_damping", 0.0, 1.0, hi_open=True)
    check_range(budget, "budget", 0.0, math.inf, "particle-steps")  # 0: always scale by the rule
    check_bool(strict, "strict")
    if progress is not None and not callable(progress):
        check_bool(progress, "progress")
    if checkpoint is not None and not isinstance(checkpoint, (str, os.PathLike)):
        raise TypeError(f"checkpoint must be a file path (str or os.PathLike) or None, got {checkpoint!r}")
    check_range(checkpoint_every, "checkpoint_every", 0.0, 1.0, lo_open=True)
    check_positive(max_particle_steps, "max_particle_steps")
    opts = system_options or {}
    if "tensile_strength" in opts:  # the same range as the System's
        check_range(opts["tensile_strength"], "tensile_strength", 1e-3, 1e12, "Pa")
    if "bond_formation_time" in opts:
        check_range(opts["bond_formation_time"], "bond_formation_time", 0.0, math.inf, "s")
    if "ice" in opts and not isinstance(opts["ice"], _core.IceParams):
        raise TypeError(f"ice must be a snowdem.ice.IceParams, got {type(opts['ice']).__name__}")


def _snapshot(system, loader):
    b = system.bond_arrays()
    return {"strain": float(loader.strain), "positions": system.positions.copy(), "radii": system.radii.copy(),
            "velocities": system.velocities.copy(), "bond_pairs": b["pairs"], "bond_normal_stress": b["normal_stress"],
            "bond_intact": b["intact"], "bond_radius": b["radius"],
            "bond_broken_at": b["broken_at"]}


def _estimate_unconfined_density(system, loader, mass, c):
    """Mass over an equivalent cylinder: for a uniformly filled disc <rho^2> = R^2 / 2."""
    pos = system.positions
    r = system.radii
    rho2 = (pos[:, 0] - c[0]) ** 2 + (pos[:, 1] - c[1]) ** 2
    R = math.sqrt(2.0 * rho2.mean()) + r.mean()  # uniform disc: <rho^2> = R^2 / 2
    H = loader.initial_height * (1 - loader.strain)
    return mass / (math.pi * R * R * H)


def compression_test(sample, mode="unconfined", strain_rate=4e-3, temperature_c=-10.0, final_strain=0.3, *,
                     record_every=0.001, snapshot_strains=(), time_scaling="auto", physics="auto", ramp_strain=5e-4,
                     plate_friction=0.3, wall_friction=0.1, contact_law="ice", local_damping=None,
                     budget=DEFAULT_BUDGET, strict=False, threads=0, progress=None, checkpoint=None,
                     checkpoint_every=0.01, max_particle_steps=MAX_PARTICLE_STEPS, **system_options):
    """Run one compression test and return a CompressionResult.

    Parameters (SI units; temperature in Celsius):
      sample            snowdem.Sample (generate_sample or hand-made)
      mode              "unconfined" or "confined"
      strain_rate       physical axial strain rate (1/s)
      final_strain      axial strain at which the test stops
      record_every      strain interval of the recorded series
      snapshot_strains  strains at which grains and bonds are stored (for pictures)
      time_scaling      "auto", "real-time" or a time scale S >= 1 (timescale.py)
      physics           "auto" (rules of timescale.physics_rules) or a dict of switches
      ramp_strain       the plate accelerates from rest over this strain (no start-up shock)
      local_damping     None: 0 in real time, SCALED_RUN_DAMPING when time-scaled
      strict            raise instead of warn when the time scaling or multi-rate creep (creep_interval)
                        leaves its valid regime
      progress          True / False: a progress bar (default: when stderr is a terminal); or a
                        callable progress(strain, final_strain), called after every record
      checkpoint        path of a checkpoint file: written every `checkpoint_every` strain and
                        on Ctrl-C; if it exists (same settings), the run resumes from it
      max_particle_steps  a run estimated above this cost (grains x steps) is refused
      **system_options  passed to snowdem.System (e.g. tensile_strength, ice=IceParams())
    """
    _validate(sample, mode, strain_rate, temperature_c, final_strain, record_every, snapshot_strains,
              plate_friction, wall_friction, time_scaling, physics, ramp_strain, local_damping, budget, strict,
              progress, checkpoint, checkpoint_every, max_particle_steps, system_options)
    if checkpoint is not None:
        checkpoint = os.fspath(checkpoint)
    t_wall0 = time.perf_counter()
    mould = getattr(sample, "mould", None) or infer_mould(sample.positions, sample.radii)
    if mode == "confined" and mould["geometry"] != "cylinder":
        raise ValueError("mode = 'confined' needs a cylindrical sample (mould geometry 'cylinder')")
    radius = mould["radius"] if mould["geometry"] == "cylinder" else math.sqrt(mould_area(mould) / math.pi)
    centre = np.array([mould.get("centre_x", 0.0), mould.get("centre_y", 0.0), 0.0])
    grain_d = 2.0 * float(np.mean(sample.radii))

    # physics switches
    tensile = system_options.get("tensile_strength", 1.1e6)
    t_form = system_options.get("bond_formation_time", 1.0)
    if physics == "auto":
        switches, physics_reasons = physics_rules(strain_rate, final_strain, temperature_c, tensile, t_form,
                                                  system_options.get("ice"))
    else:
        switches = {**physics_rules(strain_rate, final_strain, temperature_c, tensile, t_form)[0], **dict(physics)}
        physics_reasons = ["physics switches given by the user"]
    # orientations are never read here (no result holds them): not integrating them is 4-5 % of a step
    options = {"max_initial_overlap": 0.25, "initial_overlap_plastic": True, "track_orientations": False,
               **system_options}
    system = System(sample, contact_law=contact_law, temperature_c=temperature_c, physics=switches, threads=threads,
                    **options)
    scaling = choose_time_scaling(sample.n_grains, system.dt, strain_rate, final_strain, temperature_c, grain_d,
                                  time_scaling=time_scaling, budget=budget, tensile_strength=tensile, strict=strict)
    if not scaling.estimated_particle_steps <= max_particle_steps:
        raise ValueError(
            f"this run would take about {scaling.estimated_particle_steps:.3g} particle-steps "
            f"({scaling.estimated_steps:.3g} steps of dt = {system.dt:.3g} s for {sample.n_grains} grains), above "
            f"max_particle_steps = {max_particle_steps:.3g}: check dt, time_scaling = {time_scaling!r}, "
            f"strain_rate and final_strain (or raise max_particle_steps)")
    system.time_scale = scaling.time_scale
    damping = (SCALED_RUN_DAMPING if scaling.time_scale > 1 else 0.0) if local_damping is None else local_damping
    system.local_damping = damping
    plate = wall_material(friction=plate_friction)
    cyl = wall_material(friction=wall_friction)
    z_bottom = mould.get("z_min", float("nan")) if getattr(sample, "spec", None) is not None else float("nan")
    z_top = mould.get("z_max", float("nan")) if getattr(sample, "spec", None) is not None else float("nan")
    loader = _core.Loader(system, mode, strain_rate, centre, radius, plate, cyl, z_bottom, z_top)
    loader.ramp_strain = ramp_strain
    mass = float(system.masses.sum())

    settings = {
        "mode": mode, "strain_rate": strain_rate, "temperature_c": temperature_c, "final_strain": final_strain,
        "record_every": record_every, "snapshot_strains": list(snapshot_strains), "contact_law": contact_law,
        "ramp_strain": ramp_strain,
        "plate_friction": plate_friction, "wall_friction": wall_friction, "local_damping": damping,
        "dt": system.dt, "critical_timestep": system.critical_timestep(), "critical_mode": system.critical_mode,
        "time_scaling": scaling.to_dict(), "physics": physics_dict(system.physics),
        "physics_reasons": physics_reasons,
        # the ice constants (given or default) are recorded once, under "ice"
        "system_options": {k: (v if not hasattr(v, "__dict__") else repr(v)) for k, v in options.items()
                           if k != "ice"},
        "ice": ice.params_to_dict(system_options.get("ice")),
        "initial_density": loader.initial_density, "initial_height": loader.initial_height,
        "initial_area": loader.initial_area, "n_grains": int(sample.n_grains), "n_bonds": int(sample.n_bonds),
        "sample_spec": sample.spec.to_dict() if getattr(sample, "spec", None) is not None else None,
        "snowdem_version": _core.__version__, "build_info": _core.build_info, "threads": threads,
        "threads_used": system.threads, "budget": budget, "strict": strict,
        "provenance": provenance(threads_requested=threads, threads_used=system.threads),
    }

    series = {k: [] for k in SERIES}
    snapshots = []
    peak = (-np.inf, float("nan"))
    targets = sorted(set([*np.arange(record_every, final_strain + 1e-12, record_every).tolist(), final_strain,
                          *snapshot_strains]))
    snap_set = set(snapshot_strains)
    next_checkpoint = checkpoint_every
    start_index = 0
    wall_before = 0.0  # wall time of the earlier segments of a resumed run (to their last checkpoint)

    if checkpoint is not None and os.path.exists(checkpoint):
        ck = _read_checkpoint(checkpoint)
        if ck["settings_key"] != _settings_key(settings):
            raise CheckpointError(f"{checkpoint}: the checkpoint was written by a run with other settings; "
                                  "remove it or use another path")
        try:
            system.load_state(ck["state"])
            loader.load_state(ck["loader_state"])
        except (ValueError, TypeError) as e:
            raise CheckpointError(f"{checkpoint}: the checkpoint does not fit this run ({e})") from None
        series, snapshots, peak = ck["series"], ck["snapshots"], tuple(ck["peak"])
        start_index, next_checkpoint = ck["next_target"], ck["next_checkpoint"]
        wall_before = float(ck.get("wall_time_s", 0.0))  # absent in checkpoints of builds before 2026-12-14
        settings["resumed_from_checkpoint"] = True

    def record():
        st = loader.state()
        e = system.energy()
        # plate stresses averaged over the record interval (a load cell's reading)
        f_top, f_bottom = loader.take_mean_forces()
        A0 = loader.initial_area
        s_top = f_top / A0
        series["strain"].append(st["strain"])
        series["time"].append(st["time"])
        series["physical_time"].append(st["physical_time"])
        series["stress_top"].append(s_top)
        series["stress_bottom"].append(f_bottom / A0)
        series["stress_top_current"].append(s_top * (1.0 - st["strain"]) if mode == "unconfined" else s_top)
        series["density"].append(st["density"] if mode == "confined" else _estimate_unconfined_density(system, loader, mass, centre))
        bc = system.bond_counts()
        series["bonds_intact"].append(bc["intact"])
        series["bonds_broken"].append(bc["broken"])
        series["bonds_formed"].append(bc["formed"])
        series["bonds_healed"].append(bc["healed"])
        series["kinetic_energy"].append(e["kinetic_translational"] + e["kinetic_rotational"])
        series["stored_energy"].append(e["stored_contacts"] + e["stored_bonds"])
        series["dissipated_energy"].append(sum(v for k, v in e.items() if k.startswith("dissipated_")))
        series["wall_work"].append(e["wall_work"])
        series["inertial_number"].append(inertial_number(strain_rate * scaling.time_scale, grain_d,
                                                         max(s_top, 1.0)))

    # a callable is told the strain after every record (a sweep's worker, a notebook widget);
    # otherwise a bar, by default when stderr is a terminal
    report = progress if callable(progress) else None
    if report is not None:
        show = False
    else:
        show = progress if progress is not None else sys.stderr.isatty()
    bar = None
    if show:
        from tqdm.auto import tqdm

        # in per cent of strain, two decimals: a bare strain fraction showed as 0.0005000134423122314/0.1
        bar = tqdm(total=round(100 * final_strain, 2), unit="% strain", desc=f"{mode} {strain_rate:.0e} 1/s",
                   bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.2f}/{total:.2f} % strain [{elapsed}<{remaining}]",
                   leave=False)
    # targets whose record (and snapshot) is complete: a Ctrl-C may also fall after a record,
    # e.g. while a checkpoint is written, and the resumed run must not record that target again
    completed, completed_snapshots = start_index, len(snapshots)

    def elapsed():  # this segment's wall time and the earlier segments' of a resumed run
        return wall_before + time.perf_counter() - t_wall0

    try:
        for idx in range(start_index, len(targets)):
            target = targets[idx]
            loader.advance_to_strain(target)
            f, e_at = loader.take_peak()
            if f / loader.initial_area > peak[0]:
                peak = (f / loader.initial_area, e_at)  # instantaneous, for the record
            record()
            if target in snap_set:
                snapshots.append(_snapshot(system, loader))
            completed, completed_snapshots = idx + 1, len(snapshots)
            if bar is not None:
                bar.n = round(100 * min(loader.strain, final_strain), 2)
                bar.refresh()
            if report is not None:
                report(min(loader.strain, final_strain), final_strain)
            if checkpoint is not None and loader.strain >= next_checkpoint and idx + 1 < len(targets):
                next_checkpoint = loader.strain + checkpoint_every
                _write_checkpoint(checkpoint, system, loader, settings, series, snapshots, peak, idx + 1,
                                  next_checkpoint, elapsed())
    except KeyboardInterrupt:
        if checkpoint is not None:
            # the engine stops between whole steps, so the state is consistent: save it with
            # the records of the completed targets (a record cut off half-way is dropped); the
            # resumed run finishes the interrupted interval
            for v in series.values():
                del v[completed:]
            del snapshots[completed_snapshots:]
            _write_checkpoint(checkpoint, system, loader, settings, series, snapshots, peak, completed,
                              next_checkpoint, elapsed())
        raise
    finally:
        if bar is not None:
            bar.close()

    if checkpoint is not None and os.path.exists(checkpoint):
        os.remove(checkpoint)
    wall = elapsed()
    settings["timestep_reductions"] = system.timestep_reductions
    settings["steps"] = int(system.step_count)
    settings["final_dt"] = system.dt
    settings["max_creep_step"] = float(system.max_creep_step)  # of the creep updates; NaN unless exact n = 3 creep
    settings["max_creep_split"] = float(system.max_creep_split)  # largest (N - 1) x per step of the updates
    settings["final_creep_interval"] = int(system.creep_interval)  # the run's own choice with creep_interval='auto'
    result = CompressionResult(series={k: np.asarray(v) for k, v in series.items()}, settings=settings,
                               peak_stress=float(peak[0]), peak_strain=float(peak[1]), snapshots=snapshots,
                               wall_time=wall)
    _check_validity(result, scaling, strict)
    _check_creep_interval(result, options.get("creep_interval", 1), strict)
    return result


def _check_creep_interval(result, interval, strict):
    """Warn (or raise, if strict) when multi-rate creep ran with creep steps beyond its accuracy."""
    import warnings

    from .timescale import CREEP_INTERVAL_LIMIT, CreepIntervalWarning

    # (N - 1) x per step of the worst creep update, as the engine measured it
    split = result.settings["max_creep_split"]
    if not (split > CREEP_INTERVAL_LIMIT):
        return
    bound = f"stresses may be off by up to 0.2 (N - 1) x = {0.2 * split:.2g} of the largest"
    if interval == "auto":
        msg = (f"creep_interval = 'auto' ran with (N - 1) x up to {split:.3g} (x = 2 M C dt s^2 of a bond component, "
               f"per step), above {CREEP_INTERVAL_LIMIT:g}: the loads rose faster within one interval than it "
               f"followed, so {bound}; use creep_interval = 1 (docs/numerics.md, 'Multi-rate creep')")
    else:
        interval = int(interval)
        x = split / (interval - 1)
        msg = (f"creep_interval = {interval} ran with creep steps up to x = {x:.3g} per step (x = 2 M C dt s^2 of a "
               f"bond component): (creep_interval - 1) x = {split:.3g} is above {CREEP_INTERVAL_LIMIT:g}, so "
               f"{bound}; use creep_interval <= {max(1, int(1 + CREEP_INTERVAL_LIMIT / x))} (docs/numerics.md, "
               f"'Multi-rate creep')")
    if strict:
        raise ValueError(msg)
    warnings.warn(msg, CreepIntervalWarning, stacklevel=3)


def _check_validity(result, scaling, strict):
    """Warn (or raise, if strict) when a time-scaled run was not quasi-static at its peak."""
    if scaling.time_scale <= 1.0:
        return
    import warnings

    from .timescale import TimeScalingWarning

    k = int(np.argmax(result.series["stress_top"]))
    I_peak = float(result.series["inertial_number"][k])
    result.settings["inertial_number_at_peak"] = I_peak
    ke = np.asarray(result.series["kinetic_energy"])
    work = np.maximum(np.asarray(result.series["wall_work"]), 1e-300)
    result.settings["kinetic_to_work_at_end"] = float(ke[-1] / work[-1])
    if I_peak > QUASI_STATIC_INERTIAL_NUMBER:
        msg = (f"time-scaled run (S = {scaling.time_scale:.3g}) reached an inertial number {I_peak:.3g} at the peak "
               f"stress, above the quasi-static limit {QUASI_STATIC_INERTIAL_NUMBER:g}: reduce time_scaling")
        if strict:
            raise ValueError(msg)
        warnings.warn(msg, TimeScalingWarning, stacklevel=3)


def _settings_key(settings):
    # the threads change nothing in the numbers; the provenance (git revision, ...) of a resumed
    # run is recorded anew, while the build that the state bytes need is in build_info
    keep = {k: v for k, v in settings.items()
            if k not in ("threads", "threads_used", "resumed_from_checkpoint", "provenance")}
    return repr(sorted(keep.items(), key=lambda kv: kv[0]))


def _write_checkpoint(path, system, loader, settings, series, snapshots, peak, next_target, next_checkpoint,
                      wall_time):
    from .store import atomic_write

    state = system.save_state()
    payload = {"format": CHECKPOINT_FORMAT, "version": CHECKPOINT_VERSION, "snowdem_version": _core.__version__,
               "settings_key": _settings_key(settings), "state": state,
               "state_sha256": hashlib.sha256(state).hexdigest(),
               "loader_state": loader.save_state(),
               "series": {k: list(v) for k, v in series.items()}, "snapshots": snapshots, "peak": list(peak),
               "next_target": next_target, "next_checkpoint": next_checkpoint, "wall_time_s": wall_time}
    atomic_write(path, lambda f: pickle.dump(payload, f, protocol=pickle.HIGHEST_PROTOCOL), "checkpoint")


def _read_checkpoint(path):
    try:
        with open(path, "rb") as f:
            ck = pickle.load(f)
    except Exception as e:  # noqa: BLE001 - any unreadable file is reported the same way
        raise CheckpointError(f"{path}: not a readable snowdem checkpoint ({type(e).__name__}: {e})") from None
    if not isinstance(ck, dict) or ck.get("format") != CHECKPOINT_FORMAT:
        raise CheckpointError(f"{path}: not a snowdem compression-test checkpoint")
    if ck.get("version") != CHECKPOINT_VERSION or ck.get("snowdem_version") != _core.__version__:
        raise CheckpointError(f"{path}: checkpoint from another snowdem version ({ck.get('snowdem_version')}); "
                              f"this is {_core.__version__}")
    missing = [k for k in ("settings_key", "state", "state_sha256", "loader_state", "series", "snapshots", "peak",
                           "next_target", "next_checkpoint") if k not in ck]
    if missing:
        raise CheckpointError(f"{path}: the checkpoint is incomplete (no {', '.join(missing)})")
    state = ck.get("state")
    if not isinstance(state, bytes) or hashlib.sha256(state).hexdigest() != ck.get("state_sha256"):
        raise CheckpointError(f"{path}: the checkpoint is damaged (its state does not match its checksum)")
    return ck
