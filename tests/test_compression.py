"""compression_test: records, settings, the time-scale choice and its checks, physics rules,
checkpoint/resume, thread independence."""
import os
import pickle
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

import snowdem as sd

from interrupting import run_until_first_checkpoint
from snowdem.timescale import TimeScalingWarning, choose_time_scaling, physics_rules


@pytest.fixture(scope="module")
def sample():
    return sd.generate_sample(sd.preset("small", seed=1))


def test_result_records_series_and_settings(sample):
    r = sd.compression_test(sample, strain_rate=4e-3, final_strain=0.004, record_every=0.0005, time_scaling=50,
                            snapshot_strains=(0.002,), progress=False)
    n = len(r.series["strain"])
    assert n == 8
    for k in ("stress_top", "stress_bottom", "physical_time", "density", "bonds_intact", "bonds_broken",
              "kinetic_energy", "stored_energy", "dissipated_energy", "wall_work"):
        assert len(r.series[k]) == n
    assert np.all(np.diff(r.series["strain"]) > 0)
    # physical time = strain / rate (plus the start-up ramp, which takes as long again as its
    # strain at full speed), although the run was 50 times faster
    ramp = r.settings["ramp_strain"]
    assert r.series["physical_time"][-1] == pytest.approx((r.series["strain"][-1] + ramp) / 4e-3, rel=0.01)
    assert r.series["time"][-1] == pytest.approx(r.series["physical_time"][-1] / 50, rel=1e-6)
    st = r.settings
    assert st["time_scaling"]["time_scale"] == 50 and st["snowdem_version"] == sd.__version__
    assert set(st["physics"]) >= {"creep", "fracture", "rotation", "bond_formation"}
    assert st["ice"] == sd.ice.params_to_dict() and st["ice"]["neck_creep_enhancement"] == 1000.0
    assert st["steps"] == pytest.approx(r.series["time"][-1] / st["final_dt"], rel=0.05)
    assert st["dt"] > 0 and st["initial_density"] == pytest.approx(sample.density(), rel=0.02)
    assert r.yield_strength == pytest.approx(r.series["stress_top"].max())
    assert r.yield_strength > 0
    assert r.regime in ("brittle", "transitional", "ductile")
    assert len(r.snapshots) == 1 and r.snapshots[0]["positions"].shape == (sample.n_grains, 3)
    assert len(r.snapshots[0]["bond_normal_stress"]) == sample.n_bonds
    df = r.to_dataframe()
    assert len(df) == n
    fig = r.plot()
    assert len(fig.axes[0].lines[0].get_xdata()) == n


@pytest.mark.parametrize("kwargs,match", [
    ({"mode": "triaxial"}, "mode"), ({"strain_rate": -1.0}, "strain_rate"), ({"strain_rate": 0.0}, "strain_rate"),
    ({"final_strain": 1.5}, "final_strain"), ({"temperature_c": 1.0}, "temperature_c"),
    ({"record_every": 0.0}, "record_every"), ({"time_scaling": 0.5}, "time_scaling"),
    ({"time_scaling": "fast"}, "time_scaling"), ({"plate_friction": -1}, "plate_friction"),
])
def test_bad_arguments_refused(sample, kwargs, match):
    args = {"strain_rate": 4e-3, "final_strain": 0.01, **kwargs}
    with pytest.raises(ValueError, match=match):
        sd.compression_test(sample, progress=False, **args)


def test_time_scaling_choice():
    d = 4.96e-3
    fast = choose_time_scaling(2000, 6e-7, 4.0, 0.3, -10, d)
    assert fast.scheme == "real-time" and fast.time_scale == 1
    slow = choose_time_scaling(2000, 6e-7, 4e-6, 0.3, -10, d)
    assert slow.scheme == "time-scaled" and slow.time_scale > 1e4
    assert slow.inertial_number <= 1e-3 and slow.reasons
    assert slow.deborah_number < fast.deborah_number
    with pytest.warns(TimeScalingWarning):
        bad = choose_time_scaling(2000, 6e-7, 4e-3, 0.3, -10, d, time_scaling=5000)
    assert not bad.valid
    with pytest.raises(ValueError, match="inertial number"):
        choose_time_scaling(2000, 6e-7, 4e-3, 0.3, -10, d, time_scaling=5000, strict=True)


def test_physics_rules_follow_rate():
    # with the calibrated neck creep (x1000 the bulk rate) creep is negligible at 4 1/s over the
    # brittle failure (0.3 % strain) but not over a whole 30 % test; with bulk-ice creep it is
    fast, why_fast = physics_rules(4.0, 0.003, -10)
    whole, why_whole = physics_rules(4.0, 0.3, -10)
    bulk = sd.ice.IceParams()
    bulk.neck_creep_enhancement = 1.0
    fast_bulk, _ = physics_rules(4.0, 0.3, -10, params=bulk)
    slow, _ = physics_rules(4e-6, 0.3, -10)
    assert not fast["creep"] and "creep off" in why_fast[0]
    assert whole["creep"] and "creep on" in why_whole[0]
    assert not fast_bulk["creep"]
    assert slow["creep"] and slow["bond_formation"]


def test_creep_off_rule_at_4_per_second_does_not_change_the_result(sample):
    # the rule switches creep off at 4 1/s; with creep on the same test gives the same yield
    kw = dict(strain_rate=4.0, final_strain=0.003, record_every=0.0002, progress=False, time_scaling="real-time")
    off = sd.compression_test(sample, **kw)
    assert off.settings["physics"]["creep"] is False
    on = sd.compression_test(sample, physics={"creep": True, "sintering_growth": True}, **kw)
    assert on.yield_strength == pytest.approx(off.yield_strength, rel=0.01)


def test_threads_do_not_change_the_numbers(sample):
    kw = dict(strain_rate=4e-3, final_strain=0.002, record_every=0.0005, time_scaling=50, progress=False)
    a = sd.compression_test(sample, threads=1, **kw)
    b = sd.compression_test(sample, threads=2, **kw)
    for k in ("stress_top", "stress_bottom", "bonds_broken"):
        assert np.array_equal(a.series[k], b.series[k]), k


RUNNER = textwrap.dedent("""
    import sys, snowdem as sd
    sample = sd.Sample.load(sys.argv[1])
    r = sd.compression_test(sample, strain_rate=4e-3, final_strain=0.006, record_every=0.0005, time_scaling=50,
                            checkpoint=sys.argv[2], checkpoint_every=0.001, progress=False, snapshot_strains=(0.006,))
    import pickle
    pickle.dump({"series": r.series, "final": r.snapshots[-1], "peak": (r.peak_stress, r.peak_strain)},
                open(sys.argv[3], "wb"))
""")


def test_killed_run_resumes_to_the_same_result(sample, tmp_path):
    sp = tmp_path / "sample.h5"
    sample.save(str(sp))
    script = tmp_path / "run.py"
    script.write_text(RUNNER)
    ck, out_a, out_b = tmp_path / "ck.pkl", tmp_path / "a.pkl", tmp_path / "b.pkl"
    # reference: uninterrupted
    subprocess.run([sys.executable, str(script), str(sp), str(tmp_path / "ref_ck.pkl"), str(out_a)], check=True)
    # killed once the second checkpoint is on disk, then resumed
    proc = subprocess.Popen([sys.executable, str(script), str(sp), str(ck), str(out_b)])
    t0 = time.time()
    seen = 0
    last = None
    while proc.poll() is None and time.time() - t0 < 300:
        if ck.exists():
            m = ck.stat().st_mtime
            if m != last:
                seen += 1
                last = m
            if seen >= 2:
                proc.send_signal(signal.SIGKILL)
                break
        time.sleep(0.05)
    proc.wait()
    assert proc.returncode == -signal.SIGKILL, "the run ended before it could be killed"
    assert ck.exists() and not out_b.exists()
    subprocess.run([sys.executable, str(script), str(sp), str(ck), str(out_b)], check=True)
    a = pickle.load(open(out_a, "rb"))
    b = pickle.load(open(out_b, "rb"))
    for k in a["series"]:
        assert np.array_equal(np.asarray(a["series"][k]), np.asarray(b["series"][k])), k
    # and the final state: positions, velocities, bond stresses, states and necks
    for k in a["final"]:
        assert np.array_equal(np.asarray(a["final"][k]), np.asarray(b["final"][k])), k
    assert a["peak"] == b["peak"]
    assert not ck.exists()  # removed once the run completed


def test_checkpoint_from_other_settings_is_refused(sample, tmp_path):
    ck = tmp_path / "ck.pkl"
    with pytest.raises(KeyboardInterrupt):
        run_until_first_checkpoint(sample, ck, strain_rate=4e-3, final_strain=0.006, record_every=0.0005,
                                   time_scaling=50, checkpoint_every=0.001, progress=False)
    assert ck.exists()
    with pytest.raises(ValueError, match="other settings"):
        sd.compression_test(sample, strain_rate=4e-2, final_strain=0.006, record_every=0.0005, time_scaling=50,
                            checkpoint=str(ck), progress=False)


def test_resumed_run_counts_the_wall_time_of_its_earlier_segments(sample, tmp_path):
    import pickle

    kw = dict(strain_rate=4e-3, final_strain=0.006, record_every=0.0005, time_scaling=50, checkpoint_every=0.001,
              progress=False)
    ck = tmp_path / "ck.pkl"
    with pytest.raises(KeyboardInterrupt):
        run_until_first_checkpoint(sample, ck, **kw)
    payload = pickle.loads(ck.read_bytes())
    assert payload["wall_time_s"] > 0.0  # the first segment's time, up to its checkpoint
    # a recognisable earlier segment (not a timing: the bookkeeping must carry it over)
    payload["wall_time_s"] = 1e6
    ck.write_bytes(pickle.dumps(payload))
    resumed = sd.compression_test(sample, checkpoint=str(ck), **kw)
    assert resumed.settings.get("resumed_from_checkpoint")
    assert 1e6 < resumed.wall_time < 1e6 + 3600


def test_ctrl_c_writes_a_checkpoint_and_resume_matches(sample, tmp_path, monkeypatch):
    import snowdem.experiment as ex

    kw = dict(strain_rate=4e-3, final_strain=0.004, record_every=0.0005, time_scaling=50, progress=False)
    ref = sd.compression_test(sample, **kw)
    ck = tmp_path / "ck.pkl"
    calls = {"n": 0}
    original = ex._core.Loader.advance_to_strain

    def interrupt_third(self, target):
        calls["n"] += 1
        if calls["n"] == 3:
            raise KeyboardInterrupt
        return original(self, target)

    monkeypatch.setattr(ex._core.Loader, "advance_to_strain", interrupt_third)
    with pytest.raises(KeyboardInterrupt):
        sd.compression_test(sample, checkpoint=str(ck), **kw)
    monkeypatch.setattr(ex._core.Loader, "advance_to_strain", original)
    assert ck.exists()
    resumed = sd.compression_test(sample, checkpoint=str(ck), **kw)
    assert resumed.settings.get("resumed_from_checkpoint")
    for k in ref.series:
        assert np.array_equal(ref.series[k], resumed.series[k]), k


def test_creep_interval_beyond_its_accuracy_warns(sample):
    # time-scaled 50 times, the most loaded bonds of this sample creep by x ~ 7e-4 per step by
    # 0.1 % strain: with N = 8, (N - 1) x is several times the 1e-3 that multi-rate creep allows
    # (docs/numerics.md)
    import warnings

    kw = dict(strain_rate=4e-3, final_strain=0.001, record_every=0.0005, time_scaling=50, progress=False)
    with warnings.catch_warnings():
        warnings.simplefilter("error", sd.CreepIntervalWarning)
        one = sd.compression_test(sample, **kw)  # every step: nothing to warn about
    x = one.settings["max_creep_step"]
    assert 7 * x > 2e-3
    with pytest.warns(sd.CreepIntervalWarning, match=r"creep_interval = 8 .* use creep_interval <= ") as w:
        eight = sd.compression_test(sample, creep_interval=8, **kw)
    # an update spans 8 steps: its x is about 8 times a step's
    assert eight.settings["max_creep_step"] == pytest.approx(8 * x, rel=0.2)
    # the interval it suggests is the largest within the limit for that x
    import re

    suggested = int(re.search(r"use creep_interval <= (\d+) ", str(w[0].message)).group(1))
    x8 = eight.settings["max_creep_step"] / 8
    assert (suggested - 1) * x8 <= 1e-3 < suggested * x8
    with pytest.raises(ValueError, match="creep_interval = 8"):
        sd.compression_test(sample, creep_interval=8, strict=True, **kw)
    # the interval chosen by the run stays within the limit in the same test, and says what it chose
    with warnings.catch_warnings():
        warnings.simplefilter("error", sd.CreepIntervalWarning)
        auto = sd.compression_test(sample, creep_interval="auto", **kw)
    assert 0 < auto.settings["max_creep_split"] <= 1e-3 < eight.settings["max_creep_split"]
    # x per step near the end approaches the target 5e-4 (the per-step run's largest is above 2.5e-4):
    # at most two steps per update, against 16 at the cap
    assert one.settings["max_creep_step"] > 2.5e-4 and auto.settings["final_creep_interval"] <= 2
