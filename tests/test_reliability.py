"""Reliability: malformed and foreign files, a sweep killed at random moments, checkpoints that
restore every piece of state, samples too large for memory, full disks, and the provenance
recorded with every result (docs/reliability.md)."""
import errno
import json
import os
import pickle
import random
import signal
import subprocess
import sys
import textwrap
import time

import h5py
import numpy as np
import pytest

import snowdem as sd
import snowdem._resources as resources
from snowdem.store import StoreError, StoreWriteError, rewrite_checksum
from snowdem.sweep import _key, read_config

from interrupting import run_until_first_checkpoint

R = 2.5e-3


def cluster(nx=2, ny=2, nz=3):
    pts = [(i, j, k) for k in range(nz) for j in range(ny) for i in range(nx)]
    pos = np.array([(2 * R * i, 2 * R * j, R + 2 * R * k) for i, j, k in pts])
    bonds = [(a, b) for a in range(len(pts)) for b in range(a + 1, len(pts))
             if sum(abs(np.subtract(pts[a], pts[b]))) == 1]
    return sd.Sample(pos, np.full(len(pts), R), np.array(bonds), np.full(len(bonds), 0.5 * R))


KW = dict(strain_rate=4e-2, final_strain=1e-3, record_every=5e-4, time_scaling=100, progress=False, threads=1)


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("files")
    s = cluster()
    s.save(str(d / "sample.h5"))
    r = sd.compression_test(s, snapshot_strains=(5e-4,), **KW)
    sd.save_result(r, str(d / "result.h5"))
    return d, s, r


# ---------------------------------------------------------------------------------------
# malformed files: each error names the file and the problem

def _copy(src, dst, keep=None):
    data = src.read_bytes()
    dst.write_bytes(data if keep is None else data[:keep])
    return str(dst)


@pytest.mark.parametrize("kind", ["sample", "result"])
@pytest.mark.parametrize("fraction", [0.0, 0.1, 0.5, 0.9, 0.99])
def test_truncated_files_are_refused(files, tmp_path, kind, fraction):
    d, _, _ = files
    src = d / f"{kind}.h5"
    path = _copy(src, tmp_path / f"cut-{kind}.h5", keep=int(fraction * src.stat().st_size))
    for load in (sd.load, sd.load_sample if kind == "sample" else sd.load_result):
        with pytest.raises(StoreError) as e:
            load(path)
        assert path in str(e.value)
        assert any(w in str(e.value) for w in ("truncated", "damaged", "incomplete", "not a readable"))


def test_foreign_hdf5_is_refused(tmp_path):
    path = str(tmp_path / "foreign.h5")
    with h5py.File(path, "w") as f:
        f["temperature"] = np.arange(10.0)
        f.attrs["format"] = "someone-else"
    for load, kind in ((sd.load, "snowdem file"), (sd.load_sample, "sample file"), (sd.load_result, "result file")):
        with pytest.raises(StoreError, match="not a snowdem") as e:
            load(path)
        assert path in str(e.value) and "someone-else" in str(e.value)
    text = tmp_path / "notes.h5"
    text.write_text("density = 408\n")
    with pytest.raises(StoreError, match="not a readable HDF5 file") as e:
        sd.load(str(text))
    assert str(text) in str(e.value)
    with pytest.raises(FileNotFoundError, match="no such file"):
        sd.load(str(tmp_path / "missing.h5"))


def test_sample_file_from_another_version(files, tmp_path):
    d, _, _ = files
    # a newer format version
    newer = _copy(d / "sample.h5", tmp_path / "newer.h5")
    with h5py.File(newer, "r+") as f:
        f.attrs["format_version"] = 2
        f.attrs["snowdem_version"] = "9.0.0"
    rewrite_checksum(newer)  # as if that version had written it
    with pytest.raises(StoreError, match="format version 2") as e:
        sd.load_sample(newer)
    assert newer in str(e.value) and "9.0.0" in str(e.value)
    # same format version, but a SampleSpec field this version does not know
    spec_file = _copy(d / "sample.h5", tmp_path / "newfield.h5")
    with h5py.File(spec_file, "r+") as f:
        f.attrs["spec"] = json.dumps({**sd.preset("tiny").to_dict(), "grain_shape": "faceted"})
        f.attrs["snowdem_version"] = "0.2.0"
    rewrite_checksum(spec_file)  # as if that version had written it
    with pytest.raises(StoreError, match="grain_shape") as e:
        sd.load_sample(spec_file)
    assert spec_file in str(e.value) and "0.2.0" in str(e.value)
    # an older layout without a dataset this version needs
    older = _copy(d / "sample.h5", tmp_path / "older.h5")
    with h5py.File(older, "r+") as f:
        del f["bond_radii"]
    rewrite_checksum(older)  # as if that version had written it
    with pytest.raises(StoreError, match="incomplete") as e:
        sd.load_sample(older)
    assert older in str(e.value) and "bond_radii" in str(e.value)
    # a damaged mould record
    mould = _copy(d / "sample.h5", tmp_path / "mould.h5")
    with h5py.File(mould, "r+") as f:
        f.attrs["mould"] = json.dumps({"geometry": "cylinder", "radius": -1.0, "z_min": 0, "z_max": 1})
    rewrite_checksum(mould)  # as if that version had written it
    with pytest.raises(StoreError, match="mould radius") as e:
        sd.load_sample(mould)
    assert mould in str(e.value)


def test_result_file_damage_is_refused(files, tmp_path):
    d, _, _ = files
    missing = _copy(d / "result.h5", tmp_path / "missing-series.h5")
    with h5py.File(missing, "r+") as f:
        del f["series"]["stress_top"]
    rewrite_checksum(missing)  # as if that version had written it
    with pytest.raises(StoreError, match="stress_top") as e:
        sd.load_result(missing)
    assert missing in str(e.value)
    # a flipped byte inside a checksummed array is detected (Fletcher-32), not read as data
    flipped = tmp_path / "flipped.h5"
    raw = bytearray((d / "result.h5").read_bytes())
    with h5py.File(d / "result.h5", "r") as f:
        info = f["snapshots"]["0000"]["positions"].id.get_chunk_info(0)
    raw[info.byte_offset + info.size // 2] ^= 0xFF
    flipped.write_bytes(bytes(raw))
    with pytest.raises(StoreError, match="damaged") as e:
        sd.load_result(str(flipped))
    assert str(flipped) in str(e.value)


def test_damaged_blocks_are_refused_before_hdf5_reads_them(files, tmp_path):
    """Zeroing some 512-byte blocks of a sample or result file made the HDF5 library loop for
    ever on open (found by fuzzing); the SHA-256 header refuses every damaged block first."""
    d, _, _ = files
    for kind in ("sample", "result"):
        raw = (d / f"{kind}.h5").read_bytes()
        bad = tmp_path / f"{kind}-bad.h5"
        tried = 0
        for k in range(0, len(raw), 512):
            if not any(raw[k:k + 512]):
                continue  # already zeros: nothing damaged
            damaged = bytearray(raw)
            damaged[k:k + 512] = bytes(len(damaged[k:k + 512]))
            bad.write_bytes(bytes(damaged))
            with pytest.raises(StoreError) as e:
                sd.load(str(bad))
            assert str(bad) in str(e.value) and ("damaged" in str(e.value) or "truncated" in str(e.value))
            tried += 1
        assert tried > 10


def test_files_without_checksum_header_still_load(files, tmp_path):
    # files written before the header existed: HDF5 signature at offset 0, read unchecked
    d, s, _ = files
    path = str(tmp_path / "legacy.h5")
    with h5py.File(path, "w") as f:
        f.attrs["format"], f.attrs["format_version"], f.attrs["snowdem_version"] = "snowdem-sample", 1, "0.1.0"
        for k in ("positions", "radii", "bond_radii"):
            f[k] = np.asarray(getattr(s, k))
        f["bonds"] = np.asarray(s.bonds)
        f.attrs["mould"], f.attrs["spec"], f.attrs["info"] = json.dumps(s.mould), "null", "{}"
    back = sd.load_sample(path)
    assert np.array_equal(back.positions, s.positions) and back.n_bonds == s.n_bonds


def test_damaged_checkpoint_is_refused(tmp_path):
    s = cluster()
    ck = tmp_path / "ck.pkl"
    with pytest.raises(KeyboardInterrupt):
        run_until_first_checkpoint(s, ck, checkpoint_every=5e-4, **{**KW, "final_strain": 2e-3})
    good = ck.read_bytes()
    # truncated
    ck.write_bytes(good[: len(good) // 2])
    with pytest.raises(ValueError, match="not a readable snowdem checkpoint") as e:
        sd.compression_test(s, checkpoint=str(ck), **{**KW, "final_strain": 2e-3})
    assert str(ck) in str(e.value)
    # a flipped bit in the state: caught by the checksum before the engine sees it
    payload = pickle.loads(good)
    state = bytearray(payload["state"])
    state[len(state) // 2] ^= 0x10
    payload["state"] = bytes(state)
    ck.write_bytes(pickle.dumps(payload))
    with pytest.raises(ValueError, match="checksum") as e:
        sd.compression_test(s, checkpoint=str(ck), **{**KW, "final_strain": 2e-3})
    assert str(ck) in str(e.value)


def test_system_load_state_refuses_damage_and_keeps_the_state():
    s = sd.System(cluster(), threads=1)
    s.run(50)
    before = s.positions.copy(), s.velocities.copy(), s.time
    state = s.save_state()
    for bad in (state[:100], state + b"x", b"", b"\0" * len(state)):
        with pytest.raises(ValueError, match="checkpoint"):
            s.load_state(bad)
    # a single flipped bit anywhere is refused by the state's checksum (the thorough fuzz run
    # found a flip in the energy ledger read back as dissipated_creep = inf)
    for at in range(12, len(state), max(1, len(state) // 97)):
        flipped = bytearray(state)
        flipped[at] ^= 1 << (at % 8)
        with pytest.raises(ValueError, match="checkpoint"):
            s.load_state(bytes(flipped))
    # indices out of range in an otherwise well-formed state: refused, not a crash
    with pytest.raises(ValueError, match="checkpoint"):
        other = sd.System(sd.Sample(np.array([[0, 0, 0.0]]), np.array([R])), threads=1)
        other.load_state(state)
    assert np.array_equal(s.positions, before[0]) and np.array_equal(s.velocities, before[1]) and s.time == before[2]
    s.run(10)


def test_version_5_checkpoint_restores():
    # A checkpoint of the state version 5 (bond records with three viscoplastic strains no law
    # read, before session 12), written by the build of 676fc17 (tests/checkpoint_v5.py), restores
    # into today's bond records and runs on as that build ran on: after 300 more steps of a
    # squeezed, creeping, bonded cube the same bits until session 15, to round-off since (its
    # creep update rounds otherwise, checkpoint_v5.assert_runs_on_as_recorded).
    import checkpoint_v5

    ref = np.load(checkpoint_v5.FIXTURE)
    s = checkpoint_v5.build()
    s.load_state(ref["state"].tobytes())
    s.run(checkpoint_v5.STEPS)
    now = checkpoint_v5.record(s)
    assert (now["viscoplastic_normal_strain"] != 0).all()  # every bond crept before and after the restore
    checkpoint_v5.assert_runs_on_as_recorded(now, ref)


_SAVE_A_SQUEEZED_CUBE = """
import sys
import bonded
pos, radii, bonds = bonded.cube_packing(5)
system, top = bonded.squeezed(pos, radii, bonds, 0.5, temperature_c=-10.0)
system.run(300)
sys.stdout.buffer.write(system.save_state())
"""


def test_two_saves_of_one_state_are_the_same_bytes():
    # Checkpoints copy records byte for byte; padding bytes left unset (the contact history's last
    # four) made two processes computing the same run write different files. Each save comes from
    # its own process, so that no heap is shared between them.
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([os.path.dirname(__file__), os.environ.get("PYTHONPATH", "")]))
    saves = [subprocess.run([sys.executable, "-c", _SAVE_A_SQUEEZED_CUBE], env=env, capture_output=True, check=True).stdout
             for _ in range(2)]
    assert len(saves[0]) > 10_000
    differ = np.flatnonzero(np.frombuffer(saves[0], np.uint8) != np.frombuffer(saves[1], np.uint8))
    assert differ.size == 0, f"{differ.size} bytes differ, the first at offset {differ[:8]}"


def test_sweep_store_damage(tmp_path):
    with pytest.raises(FileNotFoundError, match="not a snowdem sweep store") as e:
        sd.load(str(tmp_path))
    assert str(tmp_path) in str(e.value)
    (tmp_path / "sweep.json").write_text("{not json")
    with pytest.raises(ValueError, match="sweep.json") as e:
        sd.load_sweep(str(tmp_path))
    assert "not a readable sweep manifest" in str(e.value)
    (tmp_path / "sweep.json").write_text(json.dumps({"format": "other"}))
    with pytest.raises(ValueError, match="not a snowdem sweep manifest"):
        sd.load_sweep(str(tmp_path))


def _write(tmp_path, text, name="bad.toml"):
    p = tmp_path / name
    p.write_text(text)
    return str(p)


@pytest.mark.parametrize("text,msg", [
    ("bogus = 1\n", "unknown key(s) bogus"),
    ('presets = ["tiny"]\n[test]\nwhat = 2\n', "unknown key(s) in [test]: what"),
    ("presets = [\n", "not valid TOML"),
    ('presets = ["huge"]\n', "preset 'huge' is not known"),
    ('[[specs]]\ndensity = 408\ngrain_shape = "x"\n', "specs[0]: unknown SampleSpec field(s): grain_shape"),
    ('[[specs]]\ndensity = 40\n', "density = 40"),
    ('presets = "tiny"\n', "presets must be a list"),
    ('presets = ["tiny"]\nstrain_rates = ["fast"]\n', "strain_rates: every strain rate must be a number"),
    ('presets = ["tiny"]\nmodes = ["triaxial"]\n', "'triaxial' is not known"),
    ('presets = ["tiny"]\nprocesses = 0\n', "processes must be an integer >= 1"),
    ('presets = ["tiny"]\n[test]\nfinal_strain = "a lot"\n', "final_strain"),
    ("store = 'x'\n", "give 'presets'"),
])
def test_sweep_config_errors_name_the_file(tmp_path, text, msg):
    path = _write(tmp_path, text)
    with pytest.raises(ValueError) as e:
        read_config(path)
    assert path in str(e.value) and msg in str(e.value), str(e.value)


def test_sweep_config_read(tmp_path):
    path = _write(tmp_path, 'store = "st"\npresets = ["tiny"]\nstrain_rates = [4e-2, 4e-3]\nprocesses = 1\n'
                            '[test]\nfinal_strain = 0.002\ntime_scaling = 50\n', "ok.toml")
    cfg = read_config(path)
    assert cfg["store"] == "st" and cfg["processes"] == 1 and len(cfg["points"]) == 2
    assert cfg["points"][0]["final_strain"] == 0.002
    with pytest.raises(FileNotFoundError, match="no such sweep config"):
        read_config(str(tmp_path / "nope.toml"))


def test_sweep_refuses_unknown_settings_before_running(tmp_path):
    with pytest.raises(ValueError, match="unknown setting.*final_stain"):
        sd.sweep([sd.preset("tiny")], store=str(tmp_path / "s"), final_stain=0.1, progress=False)
    assert not (tmp_path / "s").exists()
    with pytest.raises(ValueError, match=r"points\[0\] spec: density"):
        sd.sweep(points=[{"spec": {"density": 10.0}, "strain_rate": 1e-3}], store=str(tmp_path / "s"), progress=False)


# ---------------------------------------------------------------------------------------
# a sweep killed by SIGKILL at random moments, then resumed

KILL_RUNNER = textwrap.dedent("""
    import sys, snowdem as sd
    if __name__ == "__main__":  # the sweep's process pool imports this file
        spec = sd.SampleSpec(density=408, radius=0.0100, height=0.0199, seed=3)
        # 30 short runs, so that four kill cycles leave the sweep unfinished with a wide margin
        # (5-13 done at the fourth kill in 3 trials); with 10 the faster bond kernel once let it
        # finish after the third kill
        points = sd.sweep_points([spec], [4e-2, 3e-2, 2e-2, 1.5e-2, 1e-2, 8e-3, 6e-3, 5e-3, 4e-3, 3e-3],
                                 [-10.0, -6.0, -14.0],
                                 final_strain=0.003, record_every=0.0005, time_scaling=30, snapshot_strains=(0.001,))
        sd.sweep(points=points, store=sys.argv[1], processes=2, progress=False)
""")


def _store_is_consistent(store):
    """Every run file present loads completely (no half-written file is ever visible)."""
    if not os.path.exists(store):
        return  # killed before the sweep made its store (slow start, e.g. a sanitizer build): nothing to read
    for name in os.listdir(store):
        if name.startswith("run-") and name.endswith(".h5"):
            r = sd.load_result(os.path.join(store, name))
            assert len(r.series["strain"]) == 6
        if name.startswith("sample-") and name.endswith(".h5"):
            sd.load_sample(os.path.join(store, name))


def _files(store):
    if not store.exists():
        return {}
    return {f: (store / f).stat().st_mtime_ns for f in os.listdir(store)
            if f.endswith(".h5") and ".tmp-" not in f}


def test_sweep_survives_random_sigkills(tmp_path):
    """Thirty runs in a 2-process sweep, killed (SIGKILL, with its workers) four times -- first at a
    random moment of the start (imports, sample generation), then each time at a random moment
    after one more run finished (mid-run or mid-write) -- then resumed: every run present exactly
    once, none re-run once finished, the store readable after every kill."""
    store = tmp_path / "store"
    script = tmp_path / "run.py"
    script.write_text(KILL_RUNNER)
    rng = random.Random(20240607)
    kills, at_kill, finished = 0, [], {}
    t0 = time.time()

    def runs():
        return sum(f.startswith("run-") for f in _files(store))

    while kills < 4:
        # its own session, so the kill takes the sweep's worker processes with it (a node failure)
        proc = subprocess.Popen([sys.executable, str(script), str(store)], start_new_session=True)
        if kills == 0:
            time.sleep(rng.uniform(0.5, 2.5))
        else:
            before = runs()
            while proc.poll() is None and runs() <= before and time.time() - t0 < 600:
                time.sleep(0.02)
            time.sleep(rng.uniform(0.0, 0.2))  # a random moment after the progress
        if proc.poll() is not None:
            break  # finished before the kill
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
        kills += 1
        at_kill.append(runs())
        for f, m in _files(store).items():  # a finished run is never written again
            assert finished.setdefault(f, m) == m, f"{f} was re-run"
        _store_is_consistent(store)
    # resume to the end, uninterrupted
    r = subprocess.run([sys.executable, str(script), str(store)], timeout=600)
    assert r.returncode == 0
    df = sd.load(str(store))
    print(f"survived {kills} SIGKILLs (finished runs at each kill: {at_kill}); {time.time() - t0:.0f} s")
    assert kills == 4, f"the sweep finished after {kills} kills"
    assert len(df) == 30 and set(df.status) == {"done"} and df.key.is_unique
    runs_now = sorted(f for f in os.listdir(store) if f.startswith("run-") and f.endswith(".h5"))
    assert runs_now == sorted(f"run-{k}.h5" for k in df.key)  # every run exactly once
    for f, m in finished.items():
        assert _files(store)[f] == m, f"{f} was re-run after the kills"
    assert not [f for f in os.listdir(store) if ".tmp-" in f or f.endswith(".error.json")]
    _store_is_consistent(store)


# ---------------------------------------------------------------------------------------
# checkpoints restore every piece of state

def _scene(sample):
    """A bonded cluster crushed between plates, time-scaled, with creep, neck growth, bond
    formation and fracture, a sliding (tangential history) contact and a fixed grain."""
    s = sd.System(sample, threads=1, time_scale=20.0, physics={"bond_formation": True, "bond_aging": True},
                  bond_formation_time=1e-4, max_initial_overlap=0.25, initial_overlap_plastic=True)
    loader = sd.Loader(s, "confined", 2.0, (R, R, 0.0), 0.0062, sd.wall_material(0.3),
                       sd.wall_material(0.1))
    loader.ramp_strain = 1e-4
    s.velocities[3] = (0.05, -0.02, 0.0)
    s.invalidate_forces()
    return s, loader


def _everything(s, loader):
    out = {"positions": s.positions, "velocities": s.velocities, "angular_velocities": s.angular_velocities,
           "orientations": s.orientations, "forces": s.forces, "torques": s.torques, "fixed": s.fixed,
           "time": s.time, "physical_time": s.physical_time, "steps": s.step_count, "dt": s.dt,
           "critical": s.critical_timestep(), "reductions": s.timestep_reductions, "contacts": s.n_contacts,
           "time_scale": s.time_scale, "damping": s.local_damping, "gravity": s.gravity,
           "physics": sd.physics_dict(s.physics), "bond_counts": s.bond_counts(), "energy": s.energy(),
           "loader": loader.save_state(), "loader_state": loader.state(), "strain": loader.strain}
    for k, v in s.bond_arrays().items():
        out[f"bond_{k}"] = v
    for w in range(s.n_walls):
        out[f"wall{w}"] = (s.wall_force(w), s.wall_point(w), s.wall_velocity(w), s.wall_work(w), s.wall_contacts(w))
    return {k: (np.array(v, copy=True) if isinstance(v, np.ndarray) else v) for k, v in out.items()}


def _same(a, b):
    assert a.keys() == b.keys()
    for k in a:
        va, vb = a[k], b[k]
        if isinstance(va, dict):
            assert va == vb, k
        elif isinstance(va, tuple):
            for x, y in zip(va, vb):
                assert np.array_equal(np.asarray(x), np.asarray(y)), k
        else:
            assert np.array_equal(np.asarray(va), np.asarray(vb)), k


def test_checkpoint_restores_every_piece_of_state():
    full = cluster(2, 2, 4)
    z = full.positions[:, 2]
    # no bonds between the 2nd and 3rd layers: those grains touch as unbonded contacts
    keep = [k for k, (i, j) in enumerate(full.bonds) if {round(z[i] / R), round(z[j] / R)} != {3, 5}]
    sample = sd.Sample(full.positions, full.radii, full.bonds[keep], full.bond_radii[keep])
    s, loader = _scene(sample)
    loader.advance_to_strain(0.004)
    # change the switches mid-run: the checkpoint must carry them
    s.physics = {"creep": True, "sintering_growth": True}
    s.time_scale = 25.0
    s.local_damping = 0.05
    s.fix(0)
    loader.advance_to_strain(0.006)
    state, lstate = s.save_state(), loader.save_state()
    snap = _everything(s, loader)
    assert snap["contacts"] > 0 and snap["bond_counts"]["intact"] > 0
    # a broken bond whose surfaces touch: its contact history (BondHistory) is part of the state
    assert snap["bond_counts"]["broken"] > 0 and snap["bond_counts"]["healed"] > 0
    assert np.any(snap["bond_viscoplastic_normal_strain"] != 0), "creep strains are part of the state"
    loader.advance_to_strain(0.012)
    reference = _everything(s, loader)
    assert reference["bond_counts"] != snap["bond_counts"] or reference["contacts"] != snap["contacts"] \
        or not np.array_equal(reference["bond_radius"], snap["bond_radius"])
    # a fresh System built the same way, restored, continues bit for bit
    s2, loader2 = _scene(sample)
    s2.load_state(state)
    loader2.load_state(lstate)
    _same(_everything(s2, loader2), snap)
    loader2.advance_to_strain(0.012)
    _same(_everything(s2, loader2), reference)


# ---------------------------------------------------------------------------------------
# out of memory: refused from the estimate, before allocation

def test_memory_estimate_covers_the_engine():
    sample = sd.generate_sample(sd.SampleSpec(density=500, radius=0.0100, height=0.0199, seed=2), threads=1)
    s = sd.System(sample, threads=1)
    assert s.memory_bytes() < resources.system_bytes(sample.n_grains, sample.n_bonds)


def test_sample_too_large_for_memory_is_refused(monkeypatch):
    monkeypatch.setattr(resources, "available_memory", lambda: (1000, "MemAvailable in /proc/meminfo (test)"))
    with pytest.raises(MemoryError) as e:
        sd.System(cluster(), threads=1)
    msg = str(e.value)
    assert "12 grains and 20 bonds" in msg and "estimate" in msg and "1e-06 GB available" in msg
    # refused before any work: the first step of the generation must never be reached
    import snowdem.generate as gen

    def no_work(*args, **kwargs):
        raise AssertionError("generation started before the memory check")

    monkeypatch.setattr(gen, "_initial_cloud", no_work)
    with pytest.raises(MemoryError, match="generating a sample of .* grains needs about .* GB"):
        sd.generate_sample(sd.preset("tiny"))


def test_available_memory_is_known():
    avail, source = resources.available_memory()
    assert avail is not None and avail > 0 and source


# ---------------------------------------------------------------------------------------
# full disks: a clear error naming the file, the old file kept, no temporary left

FSIZE_RUNNER = textwrap.dedent("""
    import os, resource, signal, sys
    import numpy as np
    import snowdem as sd
    from snowdem.store import StoreWriteError
    res = sd.load_result(sys.argv[1])
    res.snapshots = res.snapshots * 40           # a file larger than the limit below
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # writes past the limit fail with EFBIG
    resource.setrlimit(resource.RLIMIT_FSIZE, (200_000, 200_000))
    try:
        sd.save_result(res, sys.argv[2])
    except StoreWriteError as e:
        print("REFUSED", e.errno, e)
        sys.exit(0)
    sys.exit(1)
""")


def test_disk_full_while_writing_a_result(files, tmp_path):
    d, _, _ = files
    target = tmp_path / "run.h5"
    target.write_bytes(b"old contents")
    script = tmp_path / "fill.py"
    script.write_text(FSIZE_RUNNER)
    r = subprocess.run([sys.executable, str(script), str(d / "result.h5"), str(target)], capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "REFUSED" in r.stdout and str(target) in r.stdout and "could not write the result file" in r.stdout
    assert target.read_bytes() == b"old contents"
    assert not [f for f in os.listdir(tmp_path) if ".tmp-" in f]


def _no_space(*a, **k):
    raise OSError(errno.ENOSPC, "No space left on device")


def test_disk_full_mocked(files, tmp_path, monkeypatch):
    d, s, r = files
    monkeypatch.setattr(os, "fsync", _no_space)
    for write, path, what in ((lambda p: s.save(p), tmp_path / "s.h5", "sample file"),
                              (lambda p: sd.save_result(r, p), tmp_path / "r.h5", "result file")):
        with pytest.raises(StoreWriteError) as e:
            write(str(path))
        assert str(path) in str(e.value) and what in str(e.value) and e.value.errno == errno.ENOSPC
        assert not path.exists()
    # a checkpoint that cannot be written stops the run with the file named
    ck = tmp_path / "ck.pkl"
    with pytest.raises(StoreWriteError, match="could not write the checkpoint") as e:
        sd.compression_test(s, checkpoint=str(ck), checkpoint_every=5e-4, **{**KW, "final_strain": 2e-3})
    assert str(ck) in str(e.value)
    # a sweep: the manifest cannot be written
    with pytest.raises(StoreWriteError, match="sweep manifest"):
        sd.sweep([sd.preset("tiny")], store=str(tmp_path / "sw"), progress=False, final_strain=0.002)
    assert not [f for f in os.listdir(tmp_path) if ".tmp-" in f]


def test_stale_temporaries_are_cleaned(tmp_path):
    import socket

    from snowdem.store import remove_stale_temporaries

    host = socket.gethostname()
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True,
                          text=True).stdout.strip()
    (tmp_path / f"run-a.h5.tmp-{host}-{dead}").write_bytes(b"half")
    (tmp_path / f"run-b.h5.tmp-{host}-{os.getpid()}").write_bytes(b"mine, still writing")
    (tmp_path / f"run-c.h5.tmp-otherhost-{dead}").write_bytes(b"another machine's")
    assert remove_stale_temporaries(str(tmp_path)) == [f"run-a.h5.tmp-{host}-{dead}"]
    assert len(os.listdir(tmp_path)) == 2


def test_a_killed_unreaped_writers_temporary_is_stale(tmp_path):
    # a sweep worker killed with its process group stays a zombie until its parent (init) reaps
    # it; it writes nothing more, so its temporary is stale (this left an .xmf temporary behind
    # in test_sweep_survives_random_sigkills)
    import socket
    import time

    from snowdem.store import remove_stale_temporaries

    child = subprocess.Popen([sys.executable, "-c", "pass"])
    deadline = time.time() + 30
    while time.time() < deadline:  # exited, not yet waited for: a zombie
        with open(f"/proc/{child.pid}/stat") as f:
            if f.read().rpartition(")")[2].split()[0] == "Z":
                break
        time.sleep(0.01)
    name = f"run-a.xmf.tmp-{socket.gethostname()}-{child.pid}"
    (tmp_path / name).write_bytes(b"half")
    try:
        assert remove_stale_temporaries(str(tmp_path)) == [name]
    finally:
        child.wait()


# ---------------------------------------------------------------------------------------
# reproducibility: what made a number is recorded with it

def test_results_record_their_provenance(files, tmp_path):
    d, s, r = files
    p = r.settings["provenance"]
    for k in ("snowdem_version", "git_revision", "git_dirty", "build_info", "compiler_flags", "threads_requested",
              "threads_used", "omp_max_threads", "python", "numpy", "platform"):
        assert k in p, k
    assert p["snowdem_version"] == sd.__version__ and p["threads_requested"] == 1 and p["threads_used"] == 1
    assert r.settings["threads_used"] == 1
    assert "-O" in p["compiler_flags"] and "std=c++17" in p["compiler_flags"]
    # an editable install reads the revision of its own checkout; an installed wheel (even one in a
    # venv inside some checkout, as in CI) records the revision its C++ core was configured from
    from snowdem._provenance import source_revision

    rev, _ = source_revision()
    if rev is not None:
        head = subprocess.run(["git", "-C", os.path.dirname(sd.__file__), "rev-parse", "HEAD"], capture_output=True,
                              text=True)
        assert p["git_revision"] == head.stdout.strip() and p["git_revision_source"] == "source tree at run time"
    else:
        assert p["git_revision"] == sd._core.build_git_revision
        assert p["git_revision_source"] == "C++ build configuration"
    # threads=0 records the count actually used (by the grains: test_auto_threads.py)
    r0 = sd.compression_test(s, **{**KW, "threads": 0})
    assert r0.settings["provenance"]["threads_used"] == sd._core.auto_threads(s.n_grains) >= 1
    assert r0.settings["provenance"]["threads_requested"] == 0
    # kept in the result file
    back = sd.load_result(str(d / "result.h5"))
    assert back.settings["provenance"] == json.loads(json.dumps(p))
    # and in generated samples
    g = sd.generate_sample(sd.SampleSpec(density=500, radius=0.0100, height=0.0199, seed=2), threads=1)
    assert g.info["provenance"]["git_revision"] == p["git_revision"] and g.info["provenance"]["threads_used"] == 1


def test_provenance_does_not_block_a_resume():
    from snowdem.experiment import _settings_key

    a = {"mode": "unconfined", "threads": 1, "provenance": {"git_revision": "a"}}
    b = {"mode": "unconfined", "threads": 2, "provenance": {"git_revision": "b"}, "resumed_from_checkpoint": True}
    assert _settings_key(a) == _settings_key(b)
