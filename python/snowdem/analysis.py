"""Derived numbers of a stress-strain curve: yield strength, regime, confined threshold density.

Regime rule (docs/experiments.md), applied to the top-plate stress sigma(eps):
* brittle: at least one abrupt drop -- from a local maximum above 20 % of the largest stress
  so far (and NOISE_FLOOR = 0.5 % of the peak), the stress falls by more than DROP_FRACTION of that maximum
  within DROP_STRAIN of strain (the sawtooth of the paper's Fig. 4, or a single collapse);
* transitional: no abrupt drop, and the stress at the end (mean over the last 10 % of the
  strain range) is below (1 - SOFTENING) of the peak: strain softening (Fig. 8);
* ductile: neither -- a plateau or hardening after yield (Fig. 11).
"""
import numpy as np

DROP_FRACTION = 0.15
DROP_STRAIN = 0.005
# of the peak stress: maxima below it are not looked at. 0.5 %, not the 2 % of the first version:
# on the paper's 408 kg/m3 sample a confined test at 4 1/s collapses from 98 kPa to ~0 at 0.1 %
# strain (half the bonds break) and then compacts to 8 MPa at 40 %, so its one sawtooth tooth sat
# at 1.2 % of the peak and was not seen (validation, full level, 2026-12-14)
NOISE_FLOOR = 0.005
SOFTENING = 0.2


def yield_strength(stress):
    """The maximum stress reached while straining (the paper's definition), Pa."""
    s = np.asarray(stress, float)
    return float(np.max(s)) if s.size else float("nan")


def stress_drops(strain, stress, drop_fraction=DROP_FRACTION, drop_strain=DROP_STRAIN):
    """Abrupt drops: list of (strain at the maximum, stress at the maximum, relative drop)."""
    e = np.asarray(strain, float)
    s = np.asarray(stress, float)
    if s.size < 3:
        return []
    peak = s.max()
    running = np.maximum.accumulate(s)
    drops = []
    k = 0
    n = len(s)
    while k < n - 1:
        # a local maximum above 20 % of the largest stress so far (and above the noise floor):
        # confined curves rise far above their early sawtooth
        if (s[k] >= 0.2 * running[k] and s[k] >= NOISE_FLOOR * peak and (k == 0 or s[k] >= s[k - 1])
                and s[k] >= s[k + 1]):
            j = k + 1
            lowest = s[k]
            while j < n and e[j] - e[k] <= drop_strain:
                lowest = min(lowest, s[j])
                j += 1
            rel = (s[k] - lowest) / s[k] if s[k] > 0 else 0.0
            if rel > drop_fraction:
                drops.append((float(e[k]), float(s[k]), float(rel)))
                # skip past the drop
                while k < n - 1 and s[k + 1] <= s[k]:
                    k += 1
        k += 1
    return drops


def classify_regime(strain, stress):
    """'brittle', 'transitional' or 'ductile' by the rule in the module doc."""
    e = np.asarray(strain, float)
    s = np.asarray(stress, float)
    if s.size < 5 or not np.any(s > 0):
        return "undetermined"
    if stress_drops(e, s):
        return "brittle"
    peak = s.max()
    tail = s[e >= e[0] + 0.9 * (e[-1] - e[0])]
    if tail.size and tail.mean() < (1 - SOFTENING) * peak:
        return "transitional"
    return "ductile"


def threshold_density(strain, stress, initial_density, fit_strain=0.05):
    """Confined tests: the density at which the stress starts to rise continuously, found as
    the paper (after its ref. [6]) does: the continuous part of the curve after the last
    abrupt drop is projected back (linear fit over its first `fit_strain`) to zero stress;
    the strain there gives rho_0 / (1 - eps_0) (eq. 19). NaN when the curve has no drops."""
    e = np.asarray(strain, float)
    s = np.asarray(stress, float)
    drops = stress_drops(e, s)
    if not drops:
        return float("nan")
    last = drops[-1][0]
    # start of the continuous part: the minimum after the last drop
    after = np.flatnonzero(e > last)
    if after.size < 3:
        return float("nan")
    j0 = after[np.argmin(s[after[: max(3, after.size // 4)]])]
    m = (e >= e[j0]) & (e <= e[j0] + fit_strain)
    if m.sum() < 3:
        return float("nan")
    slope, intercept = np.polyfit(e[m], s[m], 1)
    if slope <= 0:
        return float("nan")
    eps0 = -intercept / slope
    eps0 = min(max(eps0, 0.0), 0.95)
    return float(initial_density / (1.0 - eps0))
