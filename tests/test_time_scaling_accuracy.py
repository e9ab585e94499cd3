"""The automatic time scaling against real time: yield strength within 3 % at 4e-2 and 4e-3 1/s
on the reduced 'small' sample (the issue's target). budget=0 forces the automatic rule to scale.

The brittle peak of one 147-grain sample is the highest tooth of a sawtooth, and which tooth
wins moves with any small change of the dynamics: paired with its real-time run, a time-scaled
run of the same sample differs by a scatter of sd 0.8 % (4e-2 1/s, S = 1.25) and 3.7 % (4e-3 1/s,
S = 12.5; single runs -8.5 to +3.8 %), and S = 3 scatters as much (sd 3.1 %), so the scatter is the
sample's, not the scaling's (8 seeds, docs/numerics.md; validation/scaling_bias.py). What time
scaling must not do is shift the yield strength: the test asserts the mean of the paired
differences over 12 samples (standard error about 1.1-1.6 % at 4e-3 1/s) within 3 %, and that
every sample peaks inside the run.
"""
import numpy as np
import pytest

import snowdem as sd

SEEDS = range(1, 13)
FINAL_STRAIN = {4e-2: 0.003, 4e-3: 0.003}  # past every sample's peak (some peak at 0.19-0.2 %)


@pytest.fixture(scope="module")
def paired(tmp_path_factory):
    points = [dict(spec=sd.preset("small", seed=s), strain_rate=rate, temperature_c=-10.0, time_scaling=ts,
                   final_strain=FINAL_STRAIN[rate])
              for rate in (4e-2, 4e-3) for s in SEEDS for ts in ("real-time", "auto")]
    df = sd.sweep(points=points, store=str(tmp_path_factory.mktemp("paired") / "store"), processes=2,
                  record_every=2.5e-5, budget=0, threads=1, progress=False)
    assert (df["status"] == "done").all(), df["status"].tolist()
    return df


@pytest.mark.parametrize("rate", [4e-2, 4e-3])
def test_accelerated_yield_matches_real_time(paired, rate):
    runs = paired[np.isclose(paired["strain_rate"], rate)]
    real = runs[runs["time_scaling"] == "real-time"].set_index("spec_seed")
    fast = runs[runs["time_scaling"] == "auto"].set_index("spec_seed")
    assert sorted(real.index) == sorted(fast.index) == list(SEEDS)
    assert (real["time_scale"] == 1.0).all()
    assert (fast["time_scale"] > 1.2).all()  # the automatic rule did scale
    assert (real["yield_strain"] < 0.95 * FINAL_STRAIN[rate]).all()  # every peak lies inside the run
    diff = fast["yield_strength"] / real["yield_strength"] - 1.0
    assert abs(diff.mean()) <= 0.03, diff.round(4).to_dict()
