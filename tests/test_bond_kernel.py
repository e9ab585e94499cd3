"""The vectorised bond kernels (SSE2, AVX2, AVX-512, chosen at run time) against the scalar one.

They repeat the scalar kernel's floating-point operations in the same order, so the tolerance is
zero: after a short bonded compression with creep, neck growth, pressure melting, fractures and
contacts of broken bonds, positions, velocities, bond state and the energy ledger must be
bit-identical. Each kernel the CPU cannot run is skipped (the System reports the kernel it chose).
Both kernels relax a stress by a series where that is exact to round-off and by the closed form
elsewhere (bond.hpp, relax_ratio_cubic); the cases below run blocks of bonds that mix the two.
"""
import numpy as np
import pytest

import snowdem as sd

from bonded import CREEP_ONLY, bonded_chain, cube_packing as _packing, squeezed

# sse2-ahead: the SSE2 lanes in the AVX-512 kernel's order of work (each block's head formed one
# block ahead), so that this path is checked on every x86-64 machine
KERNELS = ("sse2", "sse2-ahead", "avx2", "avx512")


def _run(monkeypatch, kernel, threads=1, steps=600, **options):
    """A bonded cube squeezed by a fast plate; returns the kernel used and the final state."""
    monkeypatch.setenv("SNOWDEM_BOND_KERNEL", kernel)
    # a plate speed hard enough to break bonds within the run
    system, _ = squeezed(*_packing(), speed=2.0, temperature_c=-5, threads=threads, dt=4e-7, **options)
    system.run(steps)
    b = system.bond_arrays()
    e = system.energy()
    state = {"positions": np.array(system.positions), "velocities": np.array(system.velocities),
             "angular_velocities": np.array(system.angular_velocities), "forces": np.array(system.forces),
             "torques": np.array(system.torques), "orientations": np.array(system.orientations),
             "energy": np.array([e[k] for k in sorted(e)]), "max_creep_step": np.array([system.max_creep_step])}
    state.update({k: np.array(v) for k, v in b.items()})
    return system.bond_kernel, system.bond_counts(), state


def _relax_x(state, case, temperature_c=-5.0, dt=4e-7):
    """x = 2 M coef dt |s|^2 of each intact bond in tension (no pressure-melting factor) at the
    end of a run, from its relaxed stress: an underestimate of the step's x by the step's own
    small relaxation."""
    sigma = state["normal_stress"][state["intact"].astype(bool)]
    sigma = sigma[sigma > 0]
    E = sd.ice.youngs_modulus(temperature_c)
    dtp = dt * case.get("time_scale", 1.0)
    return 2.0 * E * dtp * sd.ice.neck_creep_rate(sigma, temperature_c) / sigma


def _assert_identical(a, b):
    for k in a:
        assert a[k].shape == b[k].shape, k
        assert a[k].tobytes() == b[k].tobytes(), f"{k} differs: max |diff| {np.max(np.abs(a[k] - b[k]))}"


# creep made fast by the time scale, so that every branch of the creep update runs
# (relaxation, neck growth, the exp of a strongly compressed neck); weak bonds so that many
# break (tension, shear, compression) and their pairs then collide as contacts
CASES = {
    "creep": dict(time_scale=1e5),
    "creep_growth_factor": dict(time_scale=1e5, sintering_growth_factor=0.3),
    # necks that grow into their cap (grown_neck_radius of bond.hpp: the lanes past it)
    "creep_growth_cap": dict(time_scale=1e5, max_bond_radius_ratio=0.5),
    "fracture_nominal": dict(tensile_strength=2e4, compressive_strength=2e5, time_scale=1e3),
    "fracture_peripheral": dict(tensile_strength=2e4, compressive_strength=2e5, fracture_criterion="peripheral",
                                contact_law="hertz"),
    # multi-rate creep: the creep steps span 7 (5) steps, the steps between skip creep, pressure
    # melting and growth
    "creep_interval": dict(time_scale=1e5, creep_interval=7),
    "fracture_interval": dict(tensile_strength=2e4, compressive_strength=2e5, time_scale=1e3, creep_interval=5),
    # broken bonds heal and lasting contacts sinter new bonds (the bond list grows in the run)
    "healing": dict(tensile_strength=2e4, compressive_strength=2e5, time_scale=1e3,
                    physics={"bond_formation": True}, bond_formation_time=2e-3),
}


@pytest.mark.parametrize("case", sorted(CASES))
@pytest.mark.parametrize("kernel", KERNELS)
def test_vector_kernels_are_bit_identical_to_the_scalar_one(monkeypatch, kernel, case):
    name, counts, state = _run(monkeypatch, kernel, **dict(CASES[case]))
    if name != kernel:
        pytest.skip(f"this CPU runs {name}, not {kernel}")
    ref_name, ref_counts, ref = _run(monkeypatch, "scalar", **dict(CASES[case]))
    assert ref_name == "scalar"
    if not case.startswith("creep"):
        assert ref_counts["broken"] > 10  # the fracture and contact paths ran
    if case == "healing":
        assert ref_counts["healed"] > 0 and ref_counts["formed"] > 0
    if case == "creep":  # both branches of the creep update, side by side
        x = _relax_x(ref, CASES[case])
        assert (x < 0.5e-4).any() and (x >= 1e-4).any(), (x.min(), x.max())
        assert ref["max_creep_step"][0] >= x.max()  # the kernels' own largest x
    if case == "creep_growth_cap":  # necks grew into the cap within the run
        _, radii, _ = _packing()
        p = ref["pairs"]
        rcap = 0.5 * np.minimum(radii[p[:, 0]], radii[p[:, 1]])
        start = squeezed(*_packing(), speed=2.0, temperature_c=-5, dt=4e-7, **CASES[case])[0]
        assert ((start.bond_arrays()["radius"] < rcap) & (ref["radius"] == rcap)).sum() >= 5
    assert counts == ref_counts
    _assert_identical(state, ref)


def test_vector_kernel_bit_identical_on_two_threads(monkeypatch):
    # the threads share out the chunks of bonds (test_chunked_threads.py); the result does not
    # depend on the thread count
    case = CASES["fracture_nominal"]
    name, _, state = _run(monkeypatch, "auto", threads=2, **dict(case))
    if name == "scalar":
        pytest.skip("no vectorised kernel on this CPU")
    _, _, ref = _run(monkeypatch, "scalar", threads=2, **dict(case))
    _assert_identical(state, ref)
    _, _, one = _run(monkeypatch, "auto", threads=1, **dict(case))
    for k in ("positions", "velocities", "angular_velocities", "normal_stress", "radius"):
        assert state[k].tobytes() == one[k].tobytes(), k


@pytest.mark.parametrize("options", [dict(bond_damping_ratio=0.1), dict(physics={"creep": False}),
                                     dict(physics={"rotation": False}), dict(creep_integrator="implicit")])
def test_laws_outside_the_vector_kernel_run_the_scalar_one(monkeypatch, options):
    monkeypatch.delenv("SNOWDEM_BOND_KERNEL", raising=False)
    pos, radii, bonds = _packing(n_side=3)
    sample = sd.Sample(pos, radii, bonds=bonds, bond_radii=np.full(len(bonds), 0.5 * radii.min()))
    system = sd.System(sample, temperature_c=-5, **options)
    assert system.bond_kernel == "scalar"
    system.run(5)  # and it runs
    assert np.isfinite(system.positions).all()


@pytest.mark.parametrize("threads", [2, 3])
@pytest.mark.parametrize("kernel", KERNELS)
def test_short_bond_ranges_and_threads_without_any(monkeypatch, kernel, threads):
    # The bonds are stored in tiles of 8 and the kernels take blocks from multiples of their
    # width; a range of bonds (a chunk, chunks.hpp) ends inside a tile where the bonds end there,
    # and with fewer chunks than threads some threads get none. (Before the chunks, a thread's
    # own range could also start inside a tile.) Chains of 2 to 22 grains (1 to 21 bonds) held
    # stretched and creeping, the vector kernel against the scalar one at the same thread count,
    # bit for bit: a lane that updated a bond outside its range (or a bond twice) would change the
    # relaxation (so it did, before empty ranges returned at once).
    for n_grains in (2, 3, 4, 10, 14, 22):
        states = {}
        for k in (kernel, "scalar"):
            monkeypatch.setenv("SNOWDEM_BOND_KERNEL", k)
            s = bonded_chain(n_grains, threads=threads, physics=CREEP_ONLY)
            if k == kernel and s.bond_kernel != kernel:
                pytest.skip(f"this CPU runs {s.bond_kernel}, not {kernel}")
            s.fix(list(range(n_grains)))  # held, each bond at its own strain (2e-4 to 4e-4)
            strains = np.linspace(2e-4, 4e-4, n_grains - 1)
            s.positions[1:, 0] = np.cumsum(2 * 2.5e-3 * (1 + strains))
            s.time_scale = 1e5
            s.run(300)
            b = s.bond_arrays()
            states[k] = (np.array(s.positions), np.array(b["normal_stress"]), np.array(b["viscoplastic_normal_strain"]),
                         s.energy()["dissipated_creep"])
        vec, ref = states[kernel], states["scalar"]
        assert ref[2].min() > 0.0  # every bond crept
        for a, r in zip(vec, ref):
            assert np.array_equal(a, r), n_grains
