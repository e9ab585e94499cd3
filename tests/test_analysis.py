"""The regime rule and the confined threshold density, on curves with known answers."""
import numpy as np
import pytest

from snowdem.analysis import classify_regime, stress_drops, threshold_density, yield_strength


def _sawtooth():
    e = np.linspace(0, 0.2, 401)
    s = 1e4 * ((e * 40) % 1.0) + 2e4 * e  # rising ramps that collapse every 2.5 % strain
    return e, s


def test_sawtooth_is_brittle():
    e, s = _sawtooth()
    assert classify_regime(e, s) == "brittle"
    assert len(stress_drops(e, s)) >= 6


def test_softening_is_transitional():
    e = np.linspace(0, 0.3, 301)
    s = np.where(e < 0.03, e / 0.03, 1.0 - 0.5 * (e - 0.03) / 0.27) * 2e4  # smooth decline after the peak
    assert classify_regime(e, s) == "transitional"
    assert stress_drops(e, s) == []


def test_plateau_is_ductile():
    e = np.linspace(0, 0.3, 301)
    s = 2e4 * (1 - np.exp(-e / 0.02))
    assert classify_regime(e, s) == "ductile"
    assert yield_strength(s) == pytest.approx(s.max())


def test_threshold_density_back_projection():
    # sawtooth up to 10 % strain, then a continuous line s = k (e - 0.08): projected back it
    # meets zero stress at e0 = 0.08, so rho = rho0 / (1 - 0.08)
    e = np.linspace(0, 0.3, 601)
    saw = 5e3 * ((e * 50) % 1.0)
    line = 2e5 * (e - 0.08)
    s = np.where(e < 0.1, saw, line)
    rho = threshold_density(e, s, 408.0)
    assert rho == pytest.approx(408.0 / (1 - 0.08), rel=0.01)
    assert np.isnan(threshold_density(e, line.clip(0), 408.0))


def test_early_collapse_far_below_the_compaction_peak_is_a_drop():
    # the paper-size confined test at 4 1/s: one collapse from 100 kPa to ~0 at 0.1 % strain,
    # then compaction to 8 MPa -- the tooth is 1.25 % of the peak and must still count
    e = np.linspace(0, 0.4, 1001)
    tooth = np.where(e < 0.001, 1e5 * e / 0.001, 0.0)
    compaction = np.where(e > 0.13, 8e6 * ((e - 0.13) / 0.27) ** 3, 0.0)
    s = tooth + compaction
    drops = stress_drops(e, s)
    assert len(drops) == 1 and drops[0][0] < 0.001 and drops[0][2] > 0.9  # the collapse, nearly to zero
    assert classify_regime(e, s) == "brittle"
    # a wiggle below the noise floor (0.1 % of the peak) is not a drop
    small = np.where(e < 0.001, 8e3 * e / 0.001, 0.0) + compaction
    assert stress_drops(e, small) == []
