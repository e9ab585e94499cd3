"""Sample generation with the engine itself: gravitational deposition into the mould,
compaction to the target density, a final relaxation with the real ice contact law, and the
bond network (N_b, r_b / r_g), optionally aged by sintering at rest.

Why these stages (docs/samples.md):
* Deposition runs with soft Hertz contacts (E = 10 MPa): the packing geometry that gravity
  builds does not depend on the contact stiffness, and the soft contacts allow a 30x larger
  time step. Below a solid fraction of about 0.45 a frictional deposit cannot be loose enough,
  so grains then stick on first touch (cohesive deposition, the way falling snow builds loose
  layers); above it they deposit frictionless and densely.
* Compaction: a top plate lowers the deposit to the mould height, which sets the density
  (the number of grains follows from the target density and the mould volume). Weak
  deposition bonds break as the loose skeleton is crushed.
* The small overlaps left by the soft contacts (below 1 % of a radius up to ~520 kg/m^3, a few
  percent in the densest samples, where a packing this size cannot be denser without them) are
  kept as permanent flattening of the contacts: Systems built for tests use
  initial_overlap_plastic=True, so the sample starts stress free.
* Bonds: first a minimum spanning forest of the near-neighbour graph (closest pairs first,
  Kruskal), so every grain is bonded and no cluster splits off where neighbours allow; then the
  globally closest remaining pairs until N_b is reached; gaps up to max_bond_gap mean radii
  are bridged. All necks start at r_b = bond_ratio * mean grain radius. Bonds are
  virtual necks: no sintering overlap is built into the geometry.
"""
import math
import time

import numpy as np
from scipy.spatial import cKDTree

from . import _core
from ._provenance import provenance
from ._resources import check_memory, generation_bytes
from ._units import check_int
from .ice import neck_ratio, sintering_age
from .sample import DENSITY_RANGE, ICE_DENSITY, Sample, SampleSpec
from .system import MAX_THREADS, System

DEPOSITION_MODULUS = 1.0e7     # Pa, soft contacts for the packing stages
COHESIVE_BELOW = 0.47          # solid fraction under which deposition is cohesive
_SOFT = {"creep": False, "sintering_growth": False, "pressure_melting": False, "bond_aging": False}


def _initial_cloud(spec, rng, n):
    """Grains on a loose lattice above the mould floor, jittered, layer by layer."""
    rmax = spec.radius_max
    sp = 2.3 * rmax
    if spec.geometry == "cylinder":
        g = np.arange(-spec.radius + 1.2 * rmax, spec.radius - 1.2 * rmax + 1e-12, sp)
        xy = np.array([(x, y) for x in g for y in g if math.hypot(x, y) < spec.radius - 1.2 * rmax])
    else:
        gx = np.arange(-spec.width / 2 + 1.2 * rmax, spec.width / 2 - 1.2 * rmax + 1e-12, sp)
        gy = np.arange(-spec.depth / 2 + 1.2 * rmax, spec.depth / 2 - 1.2 * rmax + 1e-12, sp)
        xy = np.array([(x, y) for x in gx for y in gy])
    layers = int(math.ceil(n / len(xy)))
    pos = np.array([(x, y, 1.05 * rmax + k * sp) for k in range(layers) for (x, y) in xy])[:n]
    jitter = 0.5 * (sp - 2 * rmax) * 0.9
    pos[:, :2] += rng.uniform(-jitter, jitter, (n, 2))
    return pos


COMPACTION_SPEED = 0.1         # m/s: inertial number ~3e-3 at the stresses of compaction


def _soft_system(spec, pos, radii, friction, cohesive, threads):
    return System(Sample(pos, radii), contact_law="hertz", temperature_c=spec.temperature_c,
                  youngs_modulus=DEPOSITION_MODULUS, poisson_ratio=0.3, friction=friction, restitution=0.3,
                  local_damping=0.3, threads=threads, track_orientations=False,  # never read
                  physics={**_SOFT, "bond_formation": cohesive, "fracture": True},
                  bond_formation_time=0.0, bond_formation_radius_ratio=0.3,
                  # strong enough that a tall deposit does not collapse under its weight
                  # (solid fraction ~0.2-0.25), weak enough to be crushed by the compaction
                  bond_formation_strength_factor=0.5)


def _deposit(spec, pos, radii, mode, threads):
    friction = 0.0 if mode == "cohesive" else 0.5
    system = _soft_system(spec, pos, radii, friction, mode == "cohesive", threads)
    _add_mould(system, spec, friction)
    system.velocities[:, 2] = -0.5
    return system


def _add_mould(system, spec, friction):
    system.add_plate((0, 0, 0), (0, 0, 1), friction=friction, name="mould floor")
    if spec.geometry == "cylinder":
        system.add_confining_cylinder((0, 0, 0), (0, 0, 1), spec.radius, friction=friction, name="mould wall")
    else:
        for axis, half in ((0, spec.width / 2), (1, spec.depth / 2)):
            for sign in (1, -1):
                n = np.zeros(3)
                n[axis] = -sign
                p = np.zeros(3)
                p[axis] = sign * half
                system.add_plate(p, n, friction=friction, name="mould side")


def _settle(system, max_steps, chunk=1000, min_steps=3000, speed_tol=2e-3, strict=True):
    steps = 0
    while steps < max_steps:
        system.run(chunk)
        steps += chunk
        if steps >= min_steps and np.abs(system.velocities).max() < speed_tol:
            return steps
    if not strict:
        return steps
    raise RuntimeError(f"the packing did not come to rest within {max_steps} steps "
                       f"(largest grain speed {np.abs(system.velocities).max():.3g} m/s)")


def _morton_order(pos, cell):
    """Order grains along a Z-order curve of cells of the given size (memory locality)."""
    q = np.floor((pos - pos.min(axis=0)) / cell).astype(np.int64)
    q = np.clip(q, 0, (1 << 20) - 1)

    def spread(v):
        v = v & 0x1FFFFF
        v = (v | v << 32) & 0x1F00000000FFFF
        v = (v | v << 16) & 0x1F0000FF0000FF
        v = (v | v << 8) & 0x100F00F00F00F00F
        v = (v | v << 4) & 0x10C30C30C30C30C3
        v = (v | v << 2) & 0x1249249249249249
        return v

    code = spread(q[:, 0]) | (spread(q[:, 1]) << 1) | (spread(q[:, 2]) << 2)
    return np.argsort(code, kind="stable")


def max_overlap_ratio(positions, radii):
    """Largest overlap of two grains relative to the smaller radius (0 if none touch)."""
    tree = cKDTree(positions)
    pairs = tree.query_pairs(2 * radii.max(), output_type="ndarray")
    if len(pairs) == 0:
        return 0.0
    d = np.linalg.norm(positions[pairs[:, 1]] - positions[pairs[:, 0]], axis=1)
    ov = (radii[pairs[:, 0]] + radii[pairs[:, 1]] - d) / np.minimum(radii[pairs[:, 0]], radii[pairs[:, 1]])
    return float(max(0.0, ov.max()))


def bond_network(positions, radii, coordination, bond_ratio, max_gap):
    """Bonds for a packing: a minimum spanning forest of the near neighbours, then the closest pairs.

    Returns (bonds (m, 2), neck radii (m,)); raises ValueError when the neighbours within the
    gap limit cannot supply `coordination` bonds per grain.
    """
    n = len(radii)
    rmean = float(np.mean(radii))
    n_target = int(round(coordination * n / 2.0))
    if n_target == 0:
        return np.zeros((0, 2), np.int64), np.zeros(0)
    tree = cKDTree(positions)
    pairs = tree.query_pairs(2 * radii.max() + max_gap * rmean, output_type="ndarray")
    if len(pairs) == 0:
        raise ValueError(f"coordination = {coordination} cannot be reached: no grains lie within "
                         f"max_bond_gap = {max_gap} mean radii of each other")
    pairs = np.sort(pairs, axis=1)
    gap = np.linalg.norm(positions[pairs[:, 1]] - positions[pairs[:, 0]], axis=1) - radii[pairs[:, 0]] - radii[pairs[:, 1]]
    keep = gap <= max_gap * rmean
    pairs, gap = pairs[keep], gap[keep]
    available = len(pairs)
    if available < n_target:
        raise ValueError(
            f"coordination = {coordination} is beyond the available neighbours: grains within a gap of "
            f"max_bond_gap = {max_gap} mean radii offer at most N_b = {2 * available / n:.2f} bonds per grain "
            f"at this density; lower coordination or raise max_bond_gap")
    order = np.lexsort((pairs[:, 1], pairs[:, 0], gap))
    pairs, gap = pairs[order], gap[order]
    # 1) a minimum spanning forest of the near-neighbour graph (Kruskal, closest pairs first):
    # every grain bonded, and no clusters split off where the neighbours allow
    parent = np.arange(n)

    def find(a):
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    chosen = np.zeros(len(pairs), bool)
    picked = 0
    for k in range(len(pairs)):
        if picked >= n_target:
            break
        a, b = find(pairs[k, 0]), find(pairs[k, 1])
        if a != b:
            parent[a] = b
            chosen[k] = True
            picked += 1
    # 2) the globally closest remaining pairs up to N_b
    remaining = n_target - picked
    if remaining > 0:
        idx = np.flatnonzero(~chosen)[:remaining]
        chosen[idx] = True
    bonds = pairs[chosen]
    return bonds.astype(np.int64), np.full(len(bonds), bond_ratio * rmean)


def _age_bonds(positions, radii, bonds, neck, age, temperature_c, params=None):
    """Sinter the bonded sample at rest for `age` seconds: necks grow by the sintering law
    (ratios relative to the smaller grain, as in the engine) and touching unbonded grains
    sinter new necks. A bonds-only integration: nothing moves."""
    cap = np.minimum(radii[bonds[:, 0]], radii[bonds[:, 1]]) if len(bonds) else np.zeros(0)
    if len(bonds):
        t_eq = np.array([sintering_age(r / c, temperature_c, params) for r, c in zip(neck, cap)])
        neck = cap * np.minimum(1.0, neck_ratio(t_eq + age, temperature_c, params))
    tree = cKDTree(positions)
    pairs = np.sort(tree.query_pairs(2 * radii.max(), output_type="ndarray"), axis=1) if len(radii) > 1 else np.zeros((0, 2), int)
    if len(pairs):
        gap = np.linalg.norm(positions[pairs[:, 1]] - positions[pairs[:, 0]], axis=1) - radii[pairs[:, 0]] - radii[pairs[:, 1]]
        touching = pairs[gap <= 0.0]
        existing = {tuple(b) for b in np.sort(bonds, axis=1)} if len(bonds) else set()
        new = np.array([p for p in touching if tuple(p) not in existing], dtype=np.int64).reshape(-1, 2)
        if len(new):  # (generate_sample lists all bonds by grain afterwards)
            c = np.minimum(radii[new[:, 0]], radii[new[:, 1]])
            r_new = c * min(1.0, float(neck_ratio(age, temperature_c, params)))
            bonds = np.vstack([bonds.reshape(-1, 2), new])
            neck = np.concatenate([neck, r_new])
    return bonds, neck


def generate_sample(spec=None, *, progress=False, threads=0, **overrides):
    """Make a snow sample by gravitational deposition, compaction and bonding (see module doc).

    generate_sample(SampleSpec(density=408, coordination=3.0, bond_ratio=0.5, seed=1)) or
    generate_sample(density=408, coordination=3.0, ...). Returns a snowdem.Sample whose
    ``info`` holds the achieved density, N_b, r_b/r_g and the generation record.
    """
    if spec is None:
        spec = SampleSpec.from_dict(overrides)
    elif isinstance(spec, dict):
        spec = SampleSpec.from_dict({**spec, **overrides})
    elif isinstance(spec, SampleSpec):
        if overrides:
            spec = SampleSpec.from_dict({**spec.to_dict(), **overrides})
    else:
        raise TypeError(f"spec must be a snowdem.SampleSpec (or a dict of its fields), got {type(spec).__name__}")
    spec.validate()
    check_int(threads, "threads", 0, MAX_THREADS)
    t_start = time.perf_counter()
    n = spec.expected_grains()
    # refuse a sample too large for this machine before anything is allocated
    check_memory(generation_bytes(n), f"generating a sample of {n} grains")
    rng = np.random.default_rng(spec.seed)
    radii = spec.radius_min + rng.random(n) * (spec.radius_max - spec.radius_min)
    pos = _initial_cloud(spec, rng, n)
    phi_target = spec.density / ICE_DENSITY
    record = {"grains": n}

    def say(msg):
        if progress:
            print(f"[generate_sample] {msg}", flush=True)

    # 1) deposition: cohesive for loose targets, frictional otherwise; if a frictional deposit
    # comes out denser than the target, fall back to the cohesive one
    modes = ["cohesive"] if phi_target < COHESIVE_BELOW else ["frictional", "cohesive"]
    for mode in modes:
        dep = _deposit(spec, pos, radii, mode, threads)
        say(f"depositing {n} grains ({mode})")
        record["deposition"] = mode
        # landed: the compaction that follows removes what is left of the motion
        record["deposition_steps"] = _settle(dep, max_steps=400_000, speed_tol=2e-2)
        top = float(np.max(dep.positions[:, 2] + dep.radii))
        record["deposit_height"] = top
        record["deposit_solid_fraction"] = n * spec.mean_grain_volume() / (spec.area * top)
        if top >= spec.height * (1 - 1e-3):
            break
    else:
        raise ValueError(
            f"density = {spec.density} kg/m^3 cannot be reached: even the cohesive deposit is denser "
            f"(solid fraction {record['deposit_solid_fraction']:.3f}); the generator reaches about {DENSITY_RANGE}")

    # 2) compaction to the mould height: the cohesive deposit is crushed with its weak bonds;
    # a frictional deposit is compacted without friction so that dense targets are reachable
    if record["deposition"] == "cohesive":
        comp = dep
        phys = comp.physics
        phys.bond_formation = False
        comp.physics = phys
    else:
        comp = _soft_system(spec, dep.positions.copy(), radii, friction=0.0, cohesive=False, threads=threads)
        _add_mould(comp, spec, 0.0)
    plate = comp.add_plate((0, 0, top + 0.05 * spec.radius_min), (0, 0, -1), friction=0.0, name="compaction plate")
    travel = top + 0.05 * spec.radius_min - spec.height
    speed = COMPACTION_SPEED
    comp.set_wall_velocity(plate, (0, 0, -speed))
    steps = int(math.ceil(travel / (speed * comp.dt)))
    say(f"compacting {travel * 1e3:.1f} mm in {steps} steps")
    comp.run(steps)
    comp.set_wall_velocity(plate, (0, 0, 0))
    record["compaction_steps"] = steps
    record["compaction_overshoot_m"] = float(spec.height - comp.wall_point(plate)[2])
    # relax without gravity: the weak deposition skeleton would otherwise keep sagging below
    # the lid; the final, strong bond network carries the sample's weight in tests
    comp.local_damping = 0.5
    comp.gravity = (0.0, 0.0, 0.0)
    comp.velocities[:] = 0.0  # free rattlers would otherwise keep their speed (local damping
    comp.angular_velocities[:] = 0.0  # acts on forces), and the speeds are not part of a sample
    # a bounded relaxation: slow frictionless creeping of rattlers does not change the packing
    record["relaxation_steps"] = _settle(comp, max_steps=10_000, min_steps=2000, strict=False)
    record["relaxation_max_speed"] = float(np.abs(comp.velocities).max())
    record["deposition_bonds_broken"] = int(comp.bond_counts()["broken"])
    dep = comp

    pos = dep.positions.copy()
    record["max_overlap_ratio"] = max_overlap_ratio(pos, radii)

    # 4) reorder along a Z curve for memory locality, then bond
    order = _morton_order(pos, 2 * spec.radius_max)
    pos, radii = pos[order], radii[order]
    bonds, neck = bond_network(pos, radii, spec.coordination, spec.bond_ratio, spec.max_bond_gap)
    if spec.sintering_age > 0:
        t_c = spec.temperature_c if spec.sintering_temperature_c is None else spec.sintering_temperature_c
        bonds, neck = _age_bonds(pos, radii, bonds, neck, spec.sintering_age, t_c)
    if spec.geometry == "cylinder":
        mould = {"geometry": "cylinder", "centre_x": 0.0, "centre_y": 0.0, "radius": spec.radius,
                 "z_min": 0.0, "z_max": spec.height}
    else:
        mould = {"geometry": "box", "centre_x": 0.0, "centre_y": 0.0, "width": spec.width, "depth": spec.depth,
                 "z_min": 0.0, "z_max": spec.height}
    record["wall_time_s"] = time.perf_counter() - t_start
    sample = Sample(pos, radii, bonds if len(bonds) else None, neck if len(bonds) else None, spec=spec,
                    mould=mould, info={"generation": record, "version": _core.__version__,
                                       "provenance": provenance(threads_used=dep.threads)})
    # listed by first grain, then second: the bond kernel's blocks then share grains, and each
    # thread's bonds are the ones its own grains gather (listed by gap, as chosen, a paper-size
    # sample ran no faster on two threads than on one; sorted, x1.41: benchmarks/README.md, session 14)
    sample = sample.with_bonds_by_grain()[0]
    sample.info.update({"density": sample.density(), "coordination": sample.coordination(),
                        "bond_ratio": sample.bond_ratio()})
    say(f"done in {record['wall_time_s']:.1f} s: density {sample.info['density']:.1f} kg/m^3, "
        f"N_b {sample.info['coordination']:.3f}, r_b/r_g {sample.info['bond_ratio']:.3f}")
    return sample
