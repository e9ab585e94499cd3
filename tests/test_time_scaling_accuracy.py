"""The automatic time scaling against real time: yield strength within 3 % at 4e-2 and 4e-3 1/s
on the reduced 'small' sample (the issue's target). budget=0 forces the automatic rule to scale.

The brittle peak of one 147-grain sample is the highest tooth of a sawtooth, and which tooth
wins moves with any small change of the dynamics: paired with its real-time run, a time-scaled
run of the same sample differs by a scatter of sd 0.8 % at 4e-2 1/s (S = 1.25) and about 6 % at
4e-3 1/s (S = 12.5: most pairs within 1 %, a quarter of them 6-16 % apart when another tooth wins),
and S = 3 scatters as much, so the scatter is the sample's, not the scaling's (docs/numerics.md;
validation/scaling_bias.py). What time scaling must not do is shift the yield strength: the
tests assert the mean of the paired differences within 3 %, and that every sample peaks inside
the run. At 4e-2 1/s twelve samples pin the mean to about 0.3 % (default run). At 4e-3 1/s they
do not: with sd 6 % their mean has a standard error of 1.8 %, and the three blocks of twelve of
36 samples gave -3.3, +1.3 and -3.4 % (2026-12-14) -- so that case runs 36 samples (standard
error 1.0 %; mean -1.8 % then) and is marked slow (`python -m pytest -m slow`). Two of the 36
peaked at 0.31-0.32 % strain there; since the bond kernels' arithmetic of session 25 (commit
a6f1d91, a change of rounding) sample 36's real-time run peaks at 0.73 % (its time-scaled one at
0.29 %, another tooth), so that rate runs to 0.8 %.
"""
import numpy as np
import pytest

import snowdem as sd

SEEDS = {4e-2: range(1, 13), 4e-3: range(1, 37)}
FINAL_STRAIN = {4e-2: 0.003, 4e-3: 0.008}  # past every sample's peak (the latest at 0.73 %)


def _paired(tmp_path_factory, rate):
    points = [dict(spec=sd.preset("small", seed=s), strain_rate=rate, temperature_c=-10.0, time_scaling=ts,
                   final_strain=FINAL_STRAIN[rate])
              for s in SEEDS[rate] for ts in ("real-time", "auto")]
    df = sd.sweep(points=points, store=str(tmp_path_factory.mktemp("paired") / "store"), processes=2,
                  record_every=2.5e-5, budget=0, threads=1, progress=False)
    assert (df["status"] == "done").all(), df["status"].tolist()
    return df


@pytest.mark.parametrize("rate", [4e-2, pytest.param(4e-3, marks=pytest.mark.slow)])
def test_accelerated_yield_matches_real_time(tmp_path_factory, rate):
    runs = _paired(tmp_path_factory, rate)
    real = runs[runs["time_scaling"] == "real-time"].set_index("spec_seed")
    fast = runs[runs["time_scaling"] == "auto"].set_index("spec_seed")
    assert sorted(real.index) == sorted(fast.index) == list(SEEDS[rate])
    assert (real["time_scale"] == 1.0).all()
    assert (fast["time_scale"] > 1.2).all()  # the automatic rule did scale
    assert (real["yield_strain"] < 0.95 * FINAL_STRAIN[rate]).all()  # every peak lies inside the run
    diff = fast["yield_strength"] / real["yield_strength"] - 1.0
    assert abs(diff.mean()) <= 0.03, diff.round(4).to_dict()
