"""Sample generation: density, bonding, grain sizes, mould, overlaps, reproducibility, files."""
import h5py
import numpy as np
import pytest
from scipy import stats

import snowdem as sd
from snowdem.store import rewrite_checksum
from snowdem.generate import max_overlap_ratio

SMALL = dict(geometry="cylinder", radius=0.015, height=0.03)


@pytest.fixture(scope="module")
def samples():
    out = {}
    for rho in (300.0, 408.0, 511.0, 580.0, 600.0):
        out[rho] = sd.generate_sample(sd.SampleSpec(density=rho, coordination=3.0, bond_ratio=0.5, seed=7, **SMALL))
    return out


@pytest.mark.parametrize("rho", [300.0, 408.0, 511.0, 580.0, 600.0])
def test_density_within_one_percent(samples, rho):
    s = samples[rho]
    assert s.density() == pytest.approx(rho, rel=0.01)
    assert s.info["density"] == pytest.approx(s.density(), rel=1e-12)


@pytest.mark.parametrize("rho", [300.0, 408.0, 511.0, 580.0, 600.0])
def test_coordination_and_bond_ratio(samples, rho):
    s = samples[rho]
    assert s.coordination() == pytest.approx(3.0, rel=0.02)
    assert s.bond_ratio() == pytest.approx(0.5, rel=1e-9)
    # no isolated grains: every grain has a bond
    assert len(np.unique(s.bonds)) == s.n_grains


@pytest.mark.parametrize("rho", [300.0, 580.0])
def test_grains_inside_mould_and_overlaps_bounded(samples, rho):
    s = samples[rho]
    pos, r = s.positions, s.radii
    # grains touch the mould with the same flattening as they touch each other
    tol = max(0.01, s.info["generation"]["max_overlap_ratio"]) * r.max()
    assert np.all(np.hypot(pos[:, 0], pos[:, 1]) + r <= SMALL["radius"] + tol)
    assert np.all(pos[:, 2] - r >= -tol)
    assert np.all(pos[:, 2] + r <= SMALL["height"] + tol)
    # overlaps are the flattening left by compaction: tiny for loose samples, a few percent at
    # the densest (docs/samples.md); the record states the maximum
    ov = max_overlap_ratio(pos, r)
    assert ov == pytest.approx(s.info["generation"]["max_overlap_ratio"], rel=1e-6, abs=1e-12)
    assert ov < (0.03 if rho < 520 else 0.15)


def test_radii_follow_linear_distribution():
    # r = r_min + x (r_max - r_min), x uniform: a Kolmogorov-Smirnov test on ~750 grains
    s = sd.generate_sample(sd.SampleSpec(density=580.0, coordination=3.0, seed=11, radius=0.022, height=0.05))
    r = s.radii
    assert s.n_grains > 500
    assert r.min() >= 2.356e-3 and r.max() <= 2.604e-3
    p = stats.kstest((r - 2.356e-3) / (2.604e-3 - 2.356e-3), "uniform").pvalue
    assert p > 0.01
    assert r.mean() == pytest.approx(2.48e-3, rel=0.005)


def test_same_seed_same_sample_bit_for_bit():
    spec = sd.SampleSpec(density=408.0, seed=5, **SMALL)
    a, b = sd.generate_sample(spec), sd.generate_sample(spec)
    assert np.array_equal(a.positions, b.positions) and np.array_equal(a.bonds, b.bonds)
    c = sd.generate_sample(sd.SampleSpec(density=408.0, seed=6, **SMALL))
    assert not np.array_equal(a.positions[: min(a.n_grains, c.n_grains)], c.positions[: min(a.n_grains, c.n_grains)])


def _in_grain_order(bonds):
    b = np.asarray(bonds)
    return bool(np.array_equal(np.lexsort((b[:, 1], b[:, 0])), np.arange(len(b))))


def _listed_by_grain(bonds):  # as generate_sample lists them: first grain the lower, in grain order
    b = np.asarray(bonds)
    return bool(np.all(b[:, 0] < b[:, 1])) and _in_grain_order(b)


def test_bonds_listed_by_grain(samples):
    # the engine keeps a sample's bond order as its memory layout (docs/samples.md, step 7)
    for s in samples.values():
        assert s.n_bonds > 0 and _listed_by_grain(s.bonds)
    aged = sd.generate_sample(sd.SampleSpec(density=408.0, seed=5, sintering_age=86400.0, **SMALL))
    assert _listed_by_grain(aged.bonds)  # the necks sintered by the aging join the list in place


def test_box_geometry():
    s = sd.generate_sample(sd.SampleSpec(density=450.0, geometry="box", width=0.03, depth=0.025, height=0.03, seed=2))
    assert s.density() == pytest.approx(450.0, rel=0.01)
    assert np.all(np.abs(s.positions[:, 0]) + s.radii <= 0.015 * 1.001)
    assert np.all(np.abs(s.positions[:, 1]) + s.radii <= 0.0125 * 1.001)


@pytest.mark.parametrize("kwargs,match", [
    ({"density": 50.0}, "density"), ({"density": 900.0}, "density"), ({"radius": 0.005}, "radius"),
    ({"height": 0.01}, "height"), ({"geometry": "sphere"}, "geometry"), ({"coordination": 12.0}, "coordination"),
    ({"bond_ratio": 1.5}, "bond_ratio"), ({"seed": -1}, "seed"), ({"temperature_c": 3.0}, "temperature_c"),
    ({"radius_min": 3e-3, "radius_max": 2e-3}, "radius_max"),
    # grains so small that their volume underflows to zero (found by the thorough fuzz campaign:
    # a ZeroDivisionError before)
    ({"radius_min": 1e-110, "radius_max": 1e-110}, "radius_min"), ({"radius_min": 1e-100, "radius_max": 2e-100}, "radius_min"),
])
def test_invalid_specs_refused_before_work(kwargs, match):
    with pytest.raises(ValueError, match=match):
        sd.generate_sample(sd.SampleSpec(**{**SMALL, **kwargs}))


def test_unreachable_coordination_is_refused():
    with pytest.raises(ValueError, match="beyond the available neighbours"):
        sd.generate_sample(sd.SampleSpec(density=300.0, coordination=7.5, seed=1, **SMALL))


def test_density_field_mean_agrees_with_bulk(samples):
    s = samples[408.0]
    phi, vol = sd.local_solid_fraction(s)
    assert np.all(np.isfinite(vol)) and np.all(phi > 0) and np.all(phi < 1)
    field_mean = 917.0 * np.sum(phi * vol) / np.sum(vol)
    # mirror cells at the curved wall are bounded by tangent planes: small excess volume
    assert field_mean == pytest.approx(s.density(), rel=0.03)
    fig = sd.plot_density_slice(s)
    assert len(fig.axes[0].collections[0].get_array()) > 0


def test_sintering_age_grows_bonds():
    spec = sd.SampleSpec(density=408.0, seed=4, **SMALL)
    young = sd.generate_sample(spec)
    aged = sd.generate_sample(spec, sintering_age=3 * 86400.0)
    assert np.array_equal(young.positions, aged.positions)
    assert aged.bond_ratio() > young.bond_ratio()
    assert aged.coordination() >= young.coordination()
    # the first bonds grew by the sintering law
    cap = np.minimum(aged.radii[aged.bonds[0, 0]], aged.radii[aged.bonds[0, 1]])
    t0 = sd.ice.sintering_age(young.bond_radii[0] / cap, -10.0)
    assert aged.bond_radii[0] == pytest.approx(cap * sd.ice.neck_ratio(t0 + 3 * 86400.0, -10.0), rel=1e-9)


def test_save_load_round_trip(samples, tmp_path):
    s = samples[511.0]
    p = tmp_path / "s.h5"
    s.save(str(p))
    t = sd.Sample.load(str(p))
    assert np.array_equal(t.positions, s.positions) and np.array_equal(t.bonds, s.bonds)
    assert np.array_equal(t.bond_radii, s.bond_radii)
    assert t.spec == s.spec and t.mould == s.mould
    assert t.info["version"] == sd.__version__


def test_foreign_and_truncated_files_refused(samples, tmp_path):
    foreign = tmp_path / "foreign.h5"
    with h5py.File(foreign, "w") as f:
        f["x"] = np.arange(3)
    with pytest.raises(sd.StoreError, match="not a snowdem sample file"):
        sd.Sample.load(str(foreign))
    good = tmp_path / "good.h5"
    samples[300.0].save(str(good))
    data = good.read_bytes()
    trunc = tmp_path / "trunc.h5"
    trunc.write_bytes(data[: len(data) // 3])
    with pytest.raises(sd.StoreError, match=str(trunc.name)):
        sd.Sample.load(str(trunc))
    other = tmp_path / "other.h5"
    samples[300.0].save(str(other))
    with h5py.File(other, "a") as f:
        f.attrs["format_version"] = 99
    with pytest.raises(sd.StoreError, match="edited on purpose"):  # caught by the checksum header
        sd.Sample.load(str(other))
    rewrite_checksum(str(other))  # as if a snowdem writing format 99 had made it
    with pytest.raises(sd.StoreError, match="version 99"):
        sd.Sample.load(str(other))


def test_presets_exist():
    for name in ("paper_408", "paper_408_nb35", "paper_408_nb40", "paper_511", "paper_580", "small"):
        spec = sd.preset(name)
        spec.validate()
    assert sd.preset("paper_408").expected_grains() > 1500
    with pytest.raises(ValueError, match="preset"):
        sd.preset("nope")


def test_with_bonds_by_grain_lists_a_hand_made_sample_and_maps_its_bonds_back():
    # a hand-made sample with its bonds in random order: listed by grain, the same run to round-off
    # (the gather's summation order changes), each bond found again through the order returned
    from bonded import cube_packing, squeezed_sample

    pos, radii, bonds = cube_packing(n_side=4)
    shuffled = bonds[np.random.default_rng(7).permutation(len(bonds))]
    shuffled = shuffled[:, ::-1].copy()  # second grain first: kept as given
    assert not _in_grain_order(shuffled)
    given = sd.Sample(pos, radii, shuffled, np.linspace(1.0e-3, 1.2e-3, len(shuffled)))
    listed, order = given.with_bonds_by_grain()
    assert _in_grain_order(listed.bonds)
    assert np.array_equal(listed.bonds, shuffled[order]) and np.array_equal(listed.bond_radii, given.bond_radii[order])
    runs = []
    for sample in (given, listed):  # squeezed by a plate at 2 m/s: stresses of MPa within the run
        system, _ = squeezed_sample(sample, 2.0, temperature_c=-5, dt=4e-7, time_scale=1e3)
        system.run(600)
        runs.append(system)
    a, s = runs
    assert np.allclose(a.positions, s.positions, rtol=0, atol=1e-12 * np.abs(a.positions).max())
    sig_given, sig_listed = a.bond_arrays()["normal_stress"], s.bond_arrays()["normal_stress"]
    assert np.abs(sig_given).max() > 1e5  # loaded
    back = np.argsort(order)
    assert np.allclose(sig_listed[back], sig_given, rtol=0, atol=1e-9 * np.abs(sig_given).max())
    assert not np.allclose(sig_listed, sig_given, rtol=0, atol=1e-3 * np.abs(sig_given).max())  # the map matters
