"""Run the peer scene in snowdem (in its own process, so that its memory is measured like the
peers'). Called by run.py:

    python snowdem_run.py CONFIG.json

CONFIG: scene (scene_<n>.json dict), bonded, threads, warmup, steps, contact_law, creep_interval
(optional, default 1), physics (optional, a key of PHYSICS_SETS, default "all"), out (JSON), final
(npy of final positions).
"""
import json
import sys
import time

import numpy as np

import common
import snowdem as sd


# The bond laws a run switches on. "all": the package's defaults (creep, neck growth by pressure
# sintering, pressure melting, rotation with torsion and bending, fracture). "bond": the bond that
# issue 8's bonded scene names -- normal, shear, torsion, bending, creep, and fracture -- without
# the two laws it does not name (neither has a counterpart in LAMMPS' harmonic bonds).
PHYSICS_SETS = {"all": {}, "bond": {"sintering_growth": False, "pressure_melting": False}}


def build(sc, bonded, threads, contact_law="hertz", creep_interval=1, physics="all", **system_options):
    """The peer scene as a snowdem System (Hertz law by default, or the ice law; creep_interval > 1
    or 'auto': multi-rate creep, docs/numerics.md; physics: a key of PHYSICS_SETS; system_options:
    more System options)."""
    pos, radii, bonds, r0 = common.load_packing(sc)
    if bonded:
        sample = sd.Sample(pos, radii, bonds=bonds, bond_radii=np.full(len(bonds), common.BOND_RADIUS))
    else:
        sample = sd.Sample(pos, radii)
    opts = dict(youngs_modulus=common.YOUNG, poisson_ratio=common.POISSON, density=common.DENSITY,
                friction=common.FRICTION, skin=common.SKIN)
    # no orientations: no force depends on them, and LAMMPS' and LIGGGHTS' sphere atoms carry none
    # (builds before 2026-12-14 have no such option: ab.py may compare against them)
    if "track_orientations" in sd.system.SYSTEM_OPTIONS:
        opts["track_orientations"] = False
    if contact_law == "hertz":
        opts["restitution"] = common.RESTITUTION
    if creep_interval != 1:
        opts["creep_interval"] = creep_interval
    system = sd.System(sample, contact_law=contact_law, temperature_c=-10, gravity=(0, 0, -common.GRAVITY),
                       dt=common.DT, threads=threads,
                       physics={"creep": bonded, "fracture": bonded, **PHYSICS_SETS[physics]}, **opts,
                       **system_options)
    wall = dict(friction=common.FRICTION, youngs_modulus=common.YOUNG, poisson_ratio=common.POISSON,
                restitution=common.RESTITUTION)
    system.add_plate((0, 0, sc["floor_z"]), (0, 0, 1), **wall)
    top = system.add_plate((0, 0, sc["plate_z"]), (0, 0, -1), **wall)
    system.set_wall_velocity(top, (0, 0, sc["plate_velocity"]))
    return system


def warmed_up(cfg):
    """The System of a child process of ab.py or host_capacity.py: cfg's scene_file, bonded,
    threads and creep_interval, run through cfg's warmup steps."""
    with open(cfg["scene_file"]) as f:
        sc = json.load(f)
    system = build(sc, cfg["bonded"], cfg["threads"], creep_interval=cfg["creep_interval"])
    system.run(cfg["warmup"])
    return system


def main(cfg_path):
    with open(cfg_path) as f:
        cfg = json.load(f)
    sc = cfg["scene"]
    bonded = cfg["bonded"]
    law = cfg.get("contact_law", "hertz")
    t_setup = time.perf_counter()
    system = build(sc, bonded, cfg["threads"], law, cfg.get("creep_interval", 1), cfg.get("physics", "all"))
    system.run(cfg["warmup"])
    setup_s = time.perf_counter() - t_setup
    t0 = time.perf_counter()
    system.run(cfg["steps"])
    loop = time.perf_counter() - t0
    e = system.energy()
    res = {"loop_seconds": loop, "steps": cfg["steps"], "setup_seconds": setup_s,
           "creep_interval": cfg.get("creep_interval", 1), "physics": cfg.get("physics", "all"),
           "final_creep_interval": int(system.creep_interval),  # the run's own choice with 'auto'
           "max_creep_split": float(system.max_creep_split),
           "dt": system.dt, "critical_timestep": system.critical_timestep(),
           "critical_mode": system.critical_mode,
           "kinetic_energy": e["kinetic_translational"] + e["kinetic_rotational"],
           "contacts_reported": int(system.n_contacts),
           "bonds_intact": int(system.bond_counts()["intact"]) if bonded else 0,
           "contact_law": law, "threads": cfg["threads"], "version": sd.__version__,
           "build_info": sd.build_info, "memory_bytes_reported": int(system.memory_bytes())}
    np.save(cfg["final"], np.asarray(system.positions))
    with open(cfg["out"], "w") as f:
        json.dump(res, f, indent=1)


if __name__ == "__main__":
    main(sys.argv[1])
