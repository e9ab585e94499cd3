"""Helpers for bonded-grain verification cases."""
import numpy as np

import snowdem as sd


def bonded_chain(n_grains, r=2.5e-3, rb_ratio=0.5, axis=0, temperature_c=-10.0, **kw):
    """A straight chain of touching grains along an axis, each neighbour pair bonded."""
    pos = np.zeros((n_grains, 3))
    pos[:, axis] = 2 * r * np.arange(n_grains)
    bonds = np.array([[k, k + 1] for k in range(n_grains - 1)])
    s = sd.Sample(pos, np.full(n_grains, r), bonds=bonds, bond_radii=np.full(len(bonds), rb_ratio * r))
    kw.setdefault("gravity", (0, 0, 0))
    return sd.System(s, temperature_c=temperature_c, **kw)


# switches for a bond that only creeps (no fracture, growth or pressure melting)
CREEP_ONLY = {"creep": True, "fracture": False, "sintering_growth": False, "pressure_melting": False}


def held_pair(strain, temperature_c=-10.0, r=2.5e-3, physics=CREEP_ONLY, **kw):
    """Two bonded grains of radius r held (fixed) at a normal strain of the bond."""
    s = bonded_chain(2, r=r, temperature_c=temperature_c, physics=physics, **kw)
    s.fix([0, 1])
    s.positions[1, 0] = 2 * r * (1 + strain)
    s.invalidate_forces()
    return s


def maxwell_stress(sigma0, E, C, t, n=3.0):
    """The power-law Maxwell element at a fixed strain: sigma0 [1 + (n-1) E C sigma0^(n-1) t]^(-1/(n-1))."""
    return sigma0 * (1 + (n - 1) * E * C * abs(sigma0) ** (n - 1) * t) ** (-1 / (n - 1))


def section(rb):
    return np.pi * rb ** 2, np.pi * rb ** 4 / 4, np.pi * rb ** 4 / 2  # A, I, J


def relax_to_rest(system, max_steps=400_000, chunk=2000, vtol=1e-9):
    """Damped dynamics until the grains are at rest (static equilibrium)."""
    for _ in range(max_steps // chunk):
        system.run(chunk)
        if np.abs(system.velocities).max() < vtol and np.abs(system.angular_velocities).max() < vtol * 1e3:
            return True
    return False


def cube_packing(n_side=6, seed=3):
    """A jittered cubic lattice of n_side^3 ice grains (radii 2.356-2.604 mm), bonded where closer
    than 1.05 x the sum of radii: positions, radii, bond pairs."""
    rng = np.random.default_rng(seed)
    r_min, r_max = 2.356e-3, 2.604e-3
    pitch = 2 * r_max
    idx = np.array([(i, j, k) for k in range(n_side) for j in range(n_side) for i in range(n_side)], float)
    pos = idx * pitch + rng.uniform(-0.02, 0.02, idx.shape) * pitch
    radii = r_min + rng.random(len(pos)) * (r_max - r_min)
    i, j = np.triu_indices(len(pos), 1)
    d = np.linalg.norm(pos[j] - pos[i], axis=1)
    keep = d < 1.05 * (radii[i] + radii[j])
    bonds = np.stack([i[keep], j[keep]], axis=1)
    return pos, radii, bonds


def squeezed(pos, radii, bonds, speed, rb_ratio=0.5, friction=0.2, **system_options):
    """A bonded packing between a floor and a top plate that moves down at `speed` (m/s), its bonds'
    neck radii rb_ratio x the smallest grain radius: the System and the top plate."""
    sample = sd.Sample(pos, radii, bonds=bonds, bond_radii=np.full(len(bonds), rb_ratio * radii.min()))
    return squeezed_sample(sample, speed, friction, **system_options)


def squeezed_sample(sample, speed, friction=0.2, **system_options):
    """squeezed() for a Sample as it is: the System and the top plate."""
    system = sd.System(sample, **system_options)
    pos, radii = np.asarray(sample.positions), np.asarray(sample.radii)
    zlo, zhi = (pos[:, 2] - radii).min(), (pos[:, 2] + radii).max()
    system.add_plate((0, 0, zlo), (0, 0, 1), friction=friction)
    top = system.add_plate((0, 0, zhi), (0, 0, -1), friction=friction)
    system.set_wall_velocity(top, (0, 0, -speed))
    return system, top


def squeezed_cube_force(creep_interval, steps=3000, threads=1, every=40):
    """A bonded cube of 125 grains squeezed at 0.5 m/s (-5 C, fracture off, so that the stresses
    climb to where creep is strong: x up to 2.6e-3 per step): the plate force every `every` steps,
    the largest x per step of the end state, and the System."""
    s, top = squeezed(*cube_packing(n_side=5), speed=0.5, temperature_c=-5, threads=threads, dt=4e-7,
                      creep_interval=creep_interval, physics={"fracture": False})
    force = []
    for _ in range(steps // every):
        s.run(every)
        force.append(s.wall_force(top)[2])
    sig = np.abs(s.bond_arrays()["normal_stress"])
    sig = sig[sig > 0]
    x = 2 * sd.ice.youngs_modulus(-5) * s.dt * sd.ice.neck_creep_rate(sig, -5) / sig
    return np.array(force), x.max(), s


def resumed_beside_uninterrupted(fresh, before, after):
    """A System from fresh() runs `before` steps, is saved, and runs `after` more; another from
    fresh() restores the save and runs the same `after` steps. Asserts the two agree bit for bit
    (bond stresses, viscoplastic strains, neck radii, creep energy); returns both."""
    a = fresh()
    a.run(before)
    state = a.save_state()
    a.run(after)
    b = fresh()
    b.load_state(state)
    b.run(after)
    for k in ("normal_stress", "viscoplastic_normal_strain", "radius"):
        assert a.bond_arrays()[k].tobytes() == b.bond_arrays()[k].tobytes(), k
    assert a.energy()["dissipated_creep"] == b.energy()["dissipated_creep"]
    return a, b


def fnv1a(data):
    """The 64-bit FNV-1a checksum that closes a System state (checkpoint.cpp): for tests that forge
    or damage a state and sum it again."""
    h = 0xcbf29ce484222325
    for byte in data:
        h = ((h ^ byte) * 0x100000001b3) & 0xFFFFFFFFFFFFFFFF
    return h
