"""Sweeps: local and Dask give identical numbers; resume re-runs nothing finished; a failing
point is recorded while the others finish; results round-trip through the store; XDMF is valid."""
import json
import os
import xml.etree.ElementTree as ET

import h5py
import numpy as np
import pytest

import snowdem as sd
from snowdem.sweep import _key

TINY = sd.preset("tiny", seed=1)
KW = dict(final_strain=0.002, record_every=0.0005, time_scaling=50, snapshot_strains=(0.001,), progress=False)


def _points():
    return sd.sweep_points([TINY], [4e-2, 4e-3], [-10.0], **KW)


@pytest.fixture(scope="module")
def local(tmp_path_factory):
    store = str(tmp_path_factory.mktemp("local"))
    df = sd.sweep(points=_points(), store=store, processes=2, progress=False)
    return store, df


def test_local_sweep_rows(local):
    store, df = local
    assert list(df.status) == ["done", "done"]
    assert df.yield_strength.gt(0).all() and set(df.strain_rate) == {4e-2, 4e-3}
    assert {"spec_density", "spec_coordination", "regime", "wall_time", "time_scale"} <= set(df.columns)


def test_resume_reruns_nothing(local):
    store, df = local
    files = sorted(f for f in os.listdir(store) if f.startswith("run-") and f.endswith(".h5"))
    mtimes = {f: os.stat(os.path.join(store, f)).st_mtime_ns for f in files}
    again = sd.sweep(points=_points(), store=store, processes=2, progress=False)
    assert {f: os.stat(os.path.join(store, f)).st_mtime_ns for f in files} == mtimes
    assert np.array_equal(again.yield_strength.values, df.yield_strength.values)


def test_failing_point_is_recorded(tmp_path):
    bad = {"spec": TINY.to_dict(), "strain_rate": 4e-2, "temperature_c": -10.0, "mode": "confined",
           "contact_law": "quantum", **KW}
    good = _points()[0]
    df = sd.sweep(points=[bad, good], store=str(tmp_path), processes=1, progress=False)
    assert list(df.status) == ["failed", "done"]
    assert "contact_law" in df.error.iloc[0]
    errs = [f for f in os.listdir(tmp_path) if f.endswith(".error.json")]
    assert len(errs) == 1 and "Traceback" in json.load(open(tmp_path / errs[0]))["traceback"]


def test_store_round_trip_and_xdmf(local):
    store, df = local
    path = os.path.join(store, f"run-{df.key.iloc[0]}.h5")
    r = sd.load(path)
    assert r.settings["strain_rate"] == df.strain_rate.iloc[0]
    point = [p for p in _points() if _key(p) == df.key.iloc[0]][0]
    sample = sd.load_sample(os.path.join(store, f"sample-{_key(point['spec'])}.h5"))
    # the sweep ran with one thread per worker; energy sums depend on the thread count at round-off
    direct = sd.compression_test(sample, strain_rate=point["strain_rate"], temperature_c=-10.0, threads=1, **KW)
    for k in direct.series:
        assert np.array_equal(direct.series[k], r.series[k]), k
    assert len(r.snapshots) == 1 and np.array_equal(r.snapshots[0]["positions"], direct.snapshots[0]["positions"])
    xmf = path[:-3] + ".xmf"
    root = ET.parse(xmf).getroot()
    items = [d.text for d in root.iter("DataItem")]
    assert items
    with h5py.File(path, "r") as f:
        for text in items:
            fname, dset = text.split(":")
            assert fname == os.path.basename(path) and dset in f
    full = sd.load(store)
    assert len(full) == 2 and set(full.status) == {"done"}


def test_dask_local_cluster_gives_identical_numbers(local, tmp_path, monkeypatch):
    distributed = pytest.importorskip("dask.distributed")
    import importlib

    sweep_module = importlib.import_module("snowdem.sweep")  # (sd.sweep is the function)
    monkeypatch.setattr(sweep_module, "POLL_SECONDS", 0.01)  # the progress polls time out, runs go on
    store, df = local
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cl, \
            distributed.Client(cl) as client:
        dd = sd.sweep(points=_points(), store=str(tmp_path), client=client, progress=False)
    assert np.array_equal(dd.yield_strength.values, df.yield_strength.values)
    assert list(dd.key) == list(df.key)


def _checkpointed_point():
    # checkpoints every 0.05 % strain, so that a run of 0.2 % writes several
    return {**_points()[0], "checkpoint_every": 0.0005}


def test_cut_off_point_resumes_from_its_checkpoint(tmp_path):
    from snowdem.sweep import run_fraction, run_point

    point = _checkpointed_point()
    key = _key(point)
    whole = sd.sweep(points=[point], store=str(tmp_path / "whole"), processes=1, progress=False)
    reference = sd.load(str(tmp_path / "whole" / f"run-{key}.h5"))
    assert not reference.settings.get("resumed_from_checkpoint")

    store = str(tmp_path / "cut")
    from snowdem.sweep import _init_store

    _init_store(store, [point])  # the store and its manifest, as sweep makes them before any run
    import snowdem.experiment as ex

    original = ex._write_checkpoint

    def write_then_stop(*a, **k):  # the worker is stopped right after its first checkpoint
        original(*a, **k)
        raise KeyboardInterrupt

    ex._write_checkpoint = write_then_stop
    try:
        with pytest.raises(KeyboardInterrupt):
            run_point(point, store)
    finally:
        ex._write_checkpoint = original
    assert os.path.exists(os.path.join(store, f"run-{key}.checkpoint"))
    assert 0.0 < run_fraction(store, key) < 1.0  # how far it got, from its progress file
    pending = sd.load(store)
    assert list(pending.status) == ["pending"] and 0.0 < pending.progress.iloc[0] < 1.0

    df = sd.sweep(points=[point], store=store, processes=1, progress=False)
    assert list(df.status) == ["done"]
    resumed = sd.load(os.path.join(store, f"run-{key}.h5"))
    assert resumed.settings["resumed_from_checkpoint"] is True
    for k in reference.series:  # the same numbers as the run that was never stopped
        assert np.array_equal(reference.series[k], resumed.series[k]), k
    assert sorted(f for f in os.listdir(store) if f.startswith(f"run-{key}")) == [f"run-{key}.h5", f"run-{key}.xmf"]
    assert run_fraction(store, key) == 1.0


def test_stale_checkpoint_is_replaced_not_fatal(tmp_path):
    point = _checkpointed_point()
    key = _key(point)
    store = str(tmp_path)
    with open(os.path.join(store, f"run-{key}.checkpoint"), "wb") as f:
        f.write(b"left by another snowdem")
    df = sd.sweep(points=[point], store=store, processes=1, progress=False)
    assert list(df.status) == ["done"], df.get("error")
    r = sd.load(os.path.join(store, f"run-{key}.h5"))
    assert not r.settings.get("resumed_from_checkpoint")
    assert not os.path.exists(os.path.join(store, f"run-{key}.checkpoint"))


def test_sweep_from_a_script_on_stdin_says_why_it_cannot_spawn(tmp_path):
    # spawned workers re-import the calling script by its path; one read from stdin has none
    import subprocess
    import sys

    script = (f"import snowdem as sd\n"
              f"pts = sd.sweep_points([sd.preset('tiny', seed=1)], [4e-2, 4e-3], [-10.0], final_strain=0.002, "
              f"record_every=0.0005, time_scaling=50, progress=False)\n"
              f"sd.sweep(points=pts, store={str(tmp_path / 'store')!r}, processes=2, progress=False)\n")
    out = subprocess.run([sys.executable, "-"], input=script, capture_output=True, text=True, timeout=300)
    assert out.returncode != 0
    assert "re-import the calling script" in out.stderr and "processes=1" in out.stderr
    assert "BrokenProcessPool" not in out.stderr
    assert not [f for f in os.listdir(tmp_path / "store") if f.endswith(".h5") and f.startswith("run-")]
