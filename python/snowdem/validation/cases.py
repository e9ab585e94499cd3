"""Validation cases: each reproduces one finding of the reference paper (Part II, sect. 3) with
our model and judges it against the measurement or the paper's statement.

A case lists the runs it needs (`points(level)`) and judges their results (`judge(...)`),
returning an Outcome: status 'pass', 'fail' or 'known deviation' (a fail the case documents, with
the measured gap and likely cause), with what was measured, what we got and the gap.
Tolerances are qualitative where the data are (a regime, an ordering, a range); the reason is
given with each. Rows of validation/data are cited through snowdem.literature.
"""
from dataclasses import dataclass, field

import numpy as np

from .. import literature
from .runs import point

PAPER = "reference paper (Part II, Granular Matter 2020)"


@dataclass
class Outcome:
    case: str
    finding: str
    measured: str
    ours: str
    gap: str
    passed: bool
    tolerance: str
    source: str
    details: dict = field(default_factory=dict)
    known_deviation: str = ""

    @property
    def status(self):
        if self.passed:
            return "pass"
        return "known deviation" if self.known_deviation else "fail"


class Case:
    name = ""
    figure = ""
    finding = ""
    tolerance = ""
    in_default_tests = False  # cheap enough for the default test run
    #: non-empty when the model is known not to reproduce the finding: the measured gap and the
    #: likely cause (quick level). The test of the case is then a strict xfail.
    known_deviation = ""

    def points(self, level):
        raise NotImplementedError

    def judge(self, results, level, samples=None):
        raise NotImplementedError

    def plot(self, results):
        """The case's own figure, or None for the default (stress-strain curves of its runs)."""
        return None

    def outcome(self, measured, ours, gap, passed, source, **details):
        return Outcome(self.name, self.finding, measured, ours, gap, bool(passed), self.tolerance, source, details,
                       "" if passed else self.known_deviation)


def _kpa(x):
    return f"{x / 1e3:.1f} kPa"


def _stress_at(result, strain):
    e = np.asarray(result.series["strain"])
    s = np.asarray(result.series["stress_top"])
    return float(np.interp(strain, e, s))


class BrittleSawtooth(Case):
    name = "brittle_sawtooth"
    figure = "Fig. 4"
    finding = "brittle regime at 4e-2 and 4e-3 1/s (-2 C, 408 kg/m3): abrupt stress drops (sawtooth)"
    tolerance = "qualitative: the regime rule of snowdem.analysis must find >= 1 abrupt drop at both rates"
    rates = (4e-2, 4e-3)
    in_default_tests = True

    def points(self, level):
        fs = 0.03 if level == "quick" else 0.1
        return {f"rate_{r:g}": point(level, strain_rate=r, temperature_c=-2.0, final_strain=fs,
                                     snapshot_strains=(fs,)) for r in self.rates}

    def judge(self, results, level, samples=None):
        ours, ok = [], True
        for r in self.rates:
            res = results[f"rate_{r:g}"]
            ours.append(f"{r:g} 1/s: {res.regime}, {len(res.stress_drops)} drops, yield {_kpa(res.yield_strength)}")
            ok &= res.regime == "brittle" and len(res.stress_drops) >= 1
        return self.outcome("brittle (sawtooth) at both rates [paper sect. 3.2.1, its ref. 18]", "; ".join(ours),
                            "-" if ok else "regime differs", ok, PAPER)


class BrittleOnsetAtLowDensity(Case):
    name = "brittle_onset_low_density"
    figure = "Figs. 3, 5-7"
    finding = "brittle failure starts where the sample is least dense"
    tolerance = ("the first quarter of the bonds to break sit in grains of lower mean Voronoi density than the "
                 "bonds as a whole (difference > 0)")
    known_deviation = ("quick level: the first quarter of the broken bonds sit in denser cells (432 vs 418 kg/m3 "
                       "Voronoi density since the bond kernels' arithmetic of commit a6f1d91; 436 vs 420 before it, "
                       "439 vs 426 and 462 vs 440 with the samples of earlier builds). The 147-grain sample "
                       "has no height gradient of density like the paper's deposited samples (Fig. 3). Full level "
                       "(the paper's 408 sample, 4e-2 1/s, -2 C) the same: the first 204 broken bonds sit at 474 "
                       "vs 444 kg/m3 over all bonds (+30), so failure starts in the denser cells there too. Read by "
                       "height layers as the paper does (Fig. 3) it is the same: the least dense fifth of the "
                       "paper sample is its bottom (399 kg/m3 against 408-452 above) and holds 7 % of the first "
                       "broken bonds but 21 % of all bonds (quick sample: its top, 395 kg/m3, 6 % vs 17 %; 385 kg/m3, 12 % vs 16 % before commit a6f1d91; with the sample of the builds before 1e58cbe its bottom, 387 kg/m3, 0 % vs 28 %); the "
                       "first breaks sit in the middle three fifths. The paper finds onset in the least dense "
                       "(bottom) region of this sample. Not the platens' friction: with frictionless plates "
                       "(plate_friction = 0, quick level, the earlier sample) the bottom fifth still holds 5 % of the first 22 "
                       "broken bonds against 28 % of all bonds")

    def points(self, level):
        return BrittleSawtooth().points(level)

    def judge(self, results, level, samples=None):
        from ..density import density_field

        key = f"rate_{4e-2:g}"
        res = results[key]
        sample = samples[key]
        snap = res.snapshots[-1]
        broken_at = np.asarray(snap["bond_broken_at"])
        pairs = np.asarray(snap["bond_pairs"])
        n0 = sample.n_bonds  # bonds present at the start (formed ones come after)
        rho = density_field(sample)
        bond_rho = np.nanmean(rho[pairs[:n0]], axis=1)
        broken = np.flatnonzero(broken_at[:n0] >= 0)
        if broken.size < 4:
            return self.outcome("onset in the low-density region [paper sect. 3.2.1]",
                                f"only {broken.size} bonds broke", "not assessable", False, PAPER)
        first = broken[np.argsort(broken_at[broken])][: max(1, broken.size // 4)]
        d_first, d_all = float(np.nanmean(bond_rho[first])), float(np.nanmean(bond_rho))
        z = np.asarray(sample.positions)[:, 2]
        zb = z[pairs[first]].mean(axis=1)
        # the paper's own reading is by layers (its Fig. 3: the least dense region at one end is
        # where failure starts): where the least dense of five height layers stands
        layers = _height_layers(z, 5)
        layer_rho = np.array([np.nanmean(rho[layers == k]) for k in range(5)])
        bond_layer = layers[pairs[:n0]].min(axis=1)
        low = int(np.nanargmin(layer_rho))
        share_first = float(np.mean(bond_layer[first] == low))
        share_all = float(np.mean(bond_layer == low))
        where = ("bottom", "second", "middle", "fourth", "top")[low]
        return self.outcome("onset in the low-density region [paper sect. 3.2.1, Figs. 3, 5-7]",
                            f"first {first.size} broken bonds: mean local density {d_first:.0f} kg/m3 vs "
                            f"{d_all:.0f} over all bonds; the least dense fifth of the height ({where}, "
                            f"{layer_rho[low]:.0f} kg/m3) holds {100 * share_first:.0f} % of them and "
                            f"{100 * share_all:.0f} % of all bonds",
                            f"{d_first - d_all:+.0f} kg/m3", d_first < d_all, PAPER,
                            first_bond_height_fraction=float(np.mean((zb - z.min()) / (np.ptp(z) or 1.0))),
                            layer_density=layer_rho.tolist(), least_dense_layer_share_first=share_first,
                            least_dense_layer_share_all=share_all)


def _height_layers(z, count):
    """Index (0 = bottom) of the height layer of equal thickness each grain centre lies in."""
    edges = np.linspace(z.min(), z.max(), count + 1)
    return np.clip(np.searchsorted(edges, z, side="right") - 1, 0, count - 1)


class TransitionalSoftening(Case):
    name = "transitional_softening"
    figure = "Fig. 8"
    finding = "transitional regime at 4e-4 1/s: no abrupt collapse, strain softening after the peak (-4, -10, -16 C)"
    tolerance = "qualitative: regime 'transitional' (no abrupt drop, end stress < 80 % of the peak) at all three"
    temperatures = (-4.0, -10.0, -16.0)
    known_deviation = ("quick level, calibrated neck creep (F = 1000, docs/physics.md): no collapse at 4e-4 1/s; "
                       "-4 and -10 C without softening (at 99-100 % of their 115 and 144 kPa peaks at 8 % "
                       "strain; -4 C ductile, -10 C brittle by its small drops), -16 C brittle (a 125 kPa peak, 69 % of "
                       "it at 8 %) since the bond kernels' arithmetic of commit a6f1d91 -- before it -4 and -10 C "
                       "ductile at 97 and 140 kPa, -16 C a 115 kPa peak, 65 % of it at 8 % (78 % with session 15's "
                       "build, 66 % before the bonds were listed by grain); with the sample of the builds before 1e58cbe all three "
                       "stayed at 96-99 % (-16 C with small drops), and to 15 % that sample kept "
                       "hardening (145, 161 kPa at -4, -10 C). Full level (paper sample, 15 %): -4 C ductile and "
                       "hardening (40 kPa at 2 %, 120 kPa at 15 %), -10 and -16 C brittle (peaks 83 and 71 kPa "
                       "at 9.5 and 14.8 %). Likely cause, measured "
                       "(validation/transitional_diagnosis.py): neck growth by pressure sintering (eq. 16), which "
                       "follows the F-enhanced creep -- with growth off the earlier quick sample peaks at 0.3-1.6 % and "
                       "softens without collapse to 81-86 % of the peak at 15 % at all three temperatures. With "
                       "bulk-ice creep (F = 1) all three collapsed to 0-8 kPa after an 80-86 kPa peak")

    def points(self, level):
        fs = 0.08 if level == "quick" else 0.15
        return {f"T_{t:g}": point(level, strain_rate=4e-4, temperature_c=t, final_strain=fs) for t in self.temperatures}

    def judge(self, results, level, samples=None):
        ours, ok = [], True
        for t in self.temperatures:
            res = results[f"T_{t:g}"]
            end = float(np.mean(np.asarray(res.series["stress_top"])[-20:]))
            ours.append(f"{t:g} C: {res.regime}, peak {_kpa(res.yield_strength)}, end {_kpa(end)}")
            ok &= res.regime == "transitional"
        return self.outcome("transitional: softening, no collapse [paper sect. 3.2.2]", "; ".join(ours),
                            "-" if ok else "regime differs", ok, PAPER)


class DuctilePlateau(Case):
    """Fig. 11. The paper's model reaches a plateau after the yield point; the measurements it
    shows (its refs [6], [20], [25]) harden instead, and the paper ascribes its plateau to
    over-predicted creep (sect. 3.2.3). We judge against the measurements: a yield knee, then
    hardening."""
    name = "ductile_plateau"
    figure = "Fig. 11"
    finding = ("ductile regime at 4e-6 1/s (-4 C): the steep initial rise flattens at the yield point, stiffer "
               "with more and larger bonds; after the yield the measured curves harden (the paper's model "
               "stays on a plateau)")
    tolerance = ("qualitative: regime 'ductile' for both bondings; the secant modulus at 1 % strain larger for "
                 "N_b = 4.0, r_b/r_g = 0.9 than for 3.0, 0.5; the rise flattening at a yield point (secant "
                 "modulus at 1 % below half that at 0.1 %); and work hardening after the yield as measured: the "
                 "stress at the final strain at least 1.1 x the stress at 1 % for both (a plateau, 'a more or "
                 "less constant level' as the paper's model gives, stays within 10 %)")
    bondings = ((3.0, 0.5), (4.0, 0.9))
    hardening_min = 1.1
    # passes at the quick level since the neck creep calibration (docs/physics.md); with bulk-ice
    # creep (F = 1) N_b 3.0 / 0.5 hardened with drops and N_b 4.0 / 0.9 failed at 0.3 % strain

    def points(self, level):
        fs = 0.1 if level == "quick" else 0.25
        return {f"nb_{nb:g}_rb_{rb:g}": point(level, strain_rate=4e-6, temperature_c=-4.0, final_strain=fs,
                                              coordination=nb, bond_ratio=rb) for nb, rb in self.bondings}

    def judge(self, results, level, samples=None):
        ours, ok, moduli, hardening = [], True, [], []
        for nb, rb in self.bondings:
            res = results[f"nb_{nb:g}_rb_{rb:g}"]
            s01, s1 = _stress_at(res, 0.001), _stress_at(res, 0.01)
            end_strain = float(np.asarray(res.series["strain"])[-1])
            s_end = _stress_at(res, end_strain)
            moduli.append(s1 / 0.01)
            hardening.append(s_end / s1)
            knee = (s1 / 0.01) < 0.5 * (s01 / 0.001)
            ours.append(f"N_b {nb:g}, r_b/r_g {rb:g}: {res.regime}, {_kpa(s01)} at 0.1 %, {_kpa(s1)} at 1 % "
                        f"(E_1% {s1 / 0.01 / 1e6:.1f} MPa), {_kpa(s_end)} at {100 * end_strain:.0f} % "
                        f"(x{s_end / s1:.2f})")
            ok &= res.regime == "ductile" and knee and s_end >= self.hardening_min * s1
        ok &= moduli[1] > moduli[0]
        return self.outcome("ductile; stiffness rising with bonding; the measured curves harden after the yield "
                            "[paper sect. 3.2.3, Fig. 11]", "; ".join(ours),
                            f"modulus ratio {moduli[1] / moduli[0]:.2f}; hardening "
                            + ", ".join(f"x{h:.2f}" for h in hardening), ok, PAPER,
                            hardening=hardening, moduli=moduli)


class YieldVersusRate(Case):
    name = "yield_vs_rate"
    figure = "Fig. 14"
    finding = ("yield strength vs strain rate (4 to 4e-6 1/s, -10 C): rising through the ductile range, a maximum "
               "in the transition, falling in the brittle range")
    tolerance = ("shape: the largest yield strength at an interior rate, above both the 4 1/s and the 4e-6 1/s "
                 "values. Magnitudes are not judged: no traceable measured strengths at these conditions "
                 "(validation/data/README.md). The position of the transition is the calibration target of the "
                 "neck creep factor (docs/physics.md): only the shape is an independent check")
    rates = (4.0, 4e-2, 4e-3, 4e-4, 4e-6)
    # passes at the quick level since the neck creep calibration; with bulk-ice creep (F = 1) the
    # strength was flat at 84-95 kPa from 4 to 4e-4 1/s with its largest value at 4e-6 1/s

    def points(self, level):
        fs = {4.0: 0.03, 4e-2: 0.03, 4e-3: 0.03, 4e-4: 0.08, 4e-6: 0.1}
        if level == "full":
            fs = {r: max(v, 0.1) for r, v in fs.items()}
        return {f"rate_{r:g}": point(level, strain_rate=r, temperature_c=-10.0, final_strain=fs[r])
                for r in self.rates}

    def plot(self, results):
        from ..plot import plot_yield_vs_rate

        return plot_yield_vs_rate(list(results.values()), literature="auto")

    def judge(self, results, level, samples=None):
        y = [results[f"rate_{r:g}"].yield_strength for r in self.rates]
        k = int(np.argmax(y))
        ok = 0 < k < len(y) - 1
        row = literature.find("ductile_brittle_transition_rate", mode="unconfined").iloc[0]
        ours = ", ".join(f"{r:g}: {v / 1e3:.0f}" for r, v in zip(self.rates, y)) + " kPa"
        return self.outcome(f"maximum in the transition; transition near {row.value:g} 1/s "
                            f"[{literature.short_citation(row)}]",
                            ours + f"; maximum at {self.rates[k]:g} 1/s",
                            "-" if ok else f"maximum at an end of the range ({self.rates[k]:g} 1/s)", ok, PAPER,
                            yields=dict(zip(map(str, self.rates), y)))


class BondingStrength(Case):
    name = "bonding_strength"
    figure = "Fig. 15, Table 4"
    finding = "strength rising with the number of bonds per grain N_b and the bond radius ratio r_b/r_g"
    tolerance = "ordering: yield(4.0, 0.5) > yield(3.0, 0.5) and yield(3.0, 0.9) > yield(3.0, 0.5), at 4e-2 1/s"
    bondings = ((3.0, 0.5), (4.0, 0.5), (3.0, 0.9))
    in_default_tests = True

    def points(self, level):
        return {f"nb_{nb:g}_rb_{rb:g}": point(level, strain_rate=4e-2, temperature_c=-10.0, final_strain=0.03,
                                              coordination=nb, bond_ratio=rb) for nb, rb in self.bondings}

    def plot(self, results):
        from ..plot import plot_strength_vs_bonding

        return plot_strength_vs_bonding(list(results.values()))

    def judge(self, results, level, samples=None):
        y = {b: results[f"nb_{b[0]:g}_rb_{b[1]:g}"].yield_strength for b in self.bondings}
        base = y[(3.0, 0.5)]
        ok = y[(4.0, 0.5)] > base and y[(3.0, 0.9)] > base
        ours = "; ".join(f"N_b {nb:g}, r_b/r_g {rb:g}: {_kpa(v)}" for (nb, rb), v in y.items())
        return self.outcome("strength rises with N_b and r_b/r_g [paper sect. 3.2.5]", ours,
                            f"x{y[(4.0, 0.5)] / base:.2f} (N_b), x{y[(3.0, 0.9)] / base:.2f} (r_b/r_g)", ok, PAPER)


class ConfinedDensity(Case):
    name = "confined_density"
    figure = "Figs. 16-17"
    finding = ("confined compression at 4 1/s (-10 C): stress at a fixed strain rising with the initial density "
               "(408, 511, 580 kg/m3); the lowest density saw-toothed at first")
    tolerance = "ordering: stress at 20 % strain increasing with density, and >= 1 abrupt drop in the 408 curve"
    densities = (408.0, 511.0, 580.0)
    in_default_tests = True

    def points(self, level):
        fs = 0.3 if level == "quick" else 0.4
        return {f"rho_{d:g}": point(level, strain_rate=4.0, temperature_c=-10.0, final_strain=fs, mode="confined",
                                    density=d, coordination=3.5) for d in self.densities}

    def plot(self, results):
        from ..plot import plot_confined_stress_density

        return plot_confined_stress_density(list(results.values()))

    def judge(self, results, level, samples=None):
        s20 = [_stress_at(results[f"rho_{d:g}"], 0.2) for d in self.densities]
        low = results[f"rho_{self.densities[0]:g}"]
        rising = all(b > a for a, b in zip(s20, s20[1:]))
        ok = rising and len(low.stress_drops) >= 1
        ours = (", ".join(f"{d:g}: {v / 1e3:.0f}" for d, v in zip(self.densities, s20)) + " kPa at 20 %; "
                f"408: {len(low.stress_drops)} drops")
        gap = "-" if rising else "stress not increasing with density"
        return self.outcome("stress rising with initial density; sawtooth then continuous at 408 kg/m3 [paper "
                            "sect. 3.3, its ref. 1]", ours, gap, ok, PAPER, stress_at_20=s20)


class ConfinedThresholdDensity(Case):
    name = "confined_threshold_density"
    figure = "Fig. 16"
    finding = "the threshold density of a confined test at 4 1/s lies in 420-460 kg/m3 (initial density 408)"
    tolerance = ("inside the measured range: the paper's back-projection of the continuous part of the curve "
                 "(snowdem.analysis.threshold_density)")
    known_deviation = ("quick level: 543 kg/m3, 83 above the range since the bond kernels' arithmetic of commit a6f1d91 "
                       "(536 before it, 535 with session 15's build, 553 before the bonds were listed by grain and the creep "
                       "update's rounding of session 15; 545 and 563 with the samples of earlier builds); full "
                       "level (the paper's 408 sample, 2,139 grains): 536 kg/m3, 76 above -- so not an artefact "
                       "of the small mould. On the paper sample the bonded skeleton collapses from 98 kPa at 0.1 % "
                       "strain, the stress stays near zero up to 13 % strain, then rises with a last drop at 23 % "
                       "(density 530); the continuous part starts later than in the experiments")

    def points(self, level):
        return {"rho_408": ConfinedDensity().points(level)["rho_408"]}

    def plot(self, results):
        from ..plot import plot_confined_stress_density

        return plot_confined_stress_density(list(results.values()))

    def judge(self, results, level, samples=None):
        thr = results["rho_408"].threshold_density
        row = literature.find("threshold_density", mode="confined").iloc[0]
        lo, hi = literature.interval(row)
        ok = bool(np.isfinite(thr) and lo <= thr <= hi)
        if ok:
            gap = "-"
        elif np.isfinite(thr):
            gap = f"{thr - (lo if thr < lo else hi):+.0f} kg/m3 outside the range"
        else:
            gap = "no threshold (no drops)"
        return self.outcome(f"{lo:g}-{hi:g} kg/m3 [{literature.short_citation(row)}]", f"{thr:.0f} kg/m3", gap, ok,
                            PAPER, threshold_density=thr)


class SecondBrittleness(Case):
    name = "second_brittleness"
    figure = "Figs. 14-15"
    finding = ("above about 5e-2 1/s (the second kind of brittleness) the strength hardly changes with the strain "
               "rate, the temperature and the bonding")
    tolerance = ("each ratio within 1/1.2-1.2 (a choice: 'hardly changes' read as within 20 %, about five times "
                 "the sd of one small sample's brittle peak, docs/numerics.md): yield at 4 against 0.4 1/s "
                 "(-10 C); at 4 1/s, -4 C against -16 C; at 4 1/s, N_b 4.0 / r_b/r_g 0.9 against 3.0 / 0.5")
    limit = 1.2
    in_default_tests = True
    known_deviation = ("quick level: flat in rate (x1.01 from 0.4 to 4 1/s) and in temperature (x0.96 "
                       "from -16 to -4 C) as found, but not in bonding: N_b 4.0, r_b/r_g 0.9 is x4.40 stronger than "
                       "3.0, 0.5 at 4 1/s, since the bond kernels' arithmetic of commit a6f1d91 (x1.16, x0.99 and "
                       "x5.44 before it; x1.06, x0.96 and x3.75 with the sample of the builds before 1e58cbe). A bond's fracture force scales with its neck area (r_b^2) at every rate in the "
                       "model, and at 4 1/s nothing (creep, sintering) relaxes it; the paper's statement covers "
                       "bonding too. Full level (paper samples): temperature flat (x0.98), but rate x1.41 (59 vs "
                       "42 kPa at 4 and 0.4 1/s) and bonding x6.2")

    def points(self, level):
        # the 4 1/s, -10 C run is the one of yield_vs_rate (same point, shared in the store)
        fs = 0.03 if level == "quick" else 0.1

        def at(strain_rate=4.0, temperature_c=-10.0, **spec_kw):
            return point(level, strain_rate=strain_rate, temperature_c=temperature_c, final_strain=fs, **spec_kw)

        return {"rate_4": at(), "rate_0.4": at(strain_rate=0.4), "T_-4": at(temperature_c=-4.0),
                "T_-16": at(temperature_c=-16.0), "nb_4_rb_0.9": at(coordination=4.0, bond_ratio=0.9)}

    def judge(self, results, level, samples=None):
        y = {k: r.yield_strength for k, r in results.items()}
        ratios = {"rate (4 / 0.4 1/s)": y["rate_4"] / y["rate_0.4"],
                  "temperature (-4 / -16 C)": y["T_-4"] / y["T_-16"],
                  "bonding (N_b 4.0, 0.9 / 3.0, 0.5)": y["nb_4_rb_0.9"] / y["rate_4"]}
        off = {k: v for k, v in ratios.items() if not (1 / self.limit <= v <= self.limit)}
        row = literature.find("second_kind_brittleness_rate", mode="unconfined").iloc[0]
        ours = ("; ".join(f"{k}: {_kpa(v)}" for k, v in y.items()) + "; ratios " +
                ", ".join(f"{k} {v:.2f}" for k, v in ratios.items()))
        gap = "-" if not off else "; ".join(f"{k} x{v:.2f}" for k, v in off.items())
        return self.outcome(f"strength hardly changes above {row.value:g} 1/s [{literature.short_citation(row)}, "
                            f"its ref. 18]", ours, gap, not off, PAPER, yields=y, ratios=ratios)


class SecondBrittlenessTransition(Case):
    name = "second_brittleness_transition"
    figure = "Figs. 14-15"
    finding = ("at -7 to -8 C the second kind of brittleness sets in at about 5e-2 1/s: above that rate the "
               "strength hardly changes, below it the strength rises as the rate falls (Fig. 14)")
    tolerance = ("ordering at -7.5 C (the middle of the stated -7 to -8 C), mean yields at 4, 0.4, 4e-2 and "
                 "4e-3 1/s: the decade below the transition (4e-2 -> 4e-3) raises the yield, and by more than "
                 "either decade above it (4 -> 0.4, 0.4 -> 4e-2) changes it; a choice that places the transition "
                 "within a decade of 5e-2 1/s without asking for a magnitude. Quick level: the mean of the same 4 "
                 "samples at every rate (their peaks differ by up to a factor 2 between samples, so only a "
                 "paired comparison is meaningful); full level: one sample")
    rates = (4.0, 0.4, 4e-2, 4e-3)
    temperature_c = -7.5
    in_default_tests = True
    known_deviation = ("quick level, mean of 4 samples: 89.1, 87.3, 84.2, 84.8 kPa at 4, 0.4, 4e-2, 4e-3 1/s since "
                       "the bond kernels' arithmetic of commit a6f1d91 -- flat above 5e-2 1/s as found (x0.98, x0.96 "
                       "per decade), and from 4e-2 to 4e-3 1/s the yield rises, but by x1.01 only, less than either "
                       "decade above changes it: no clear transition at 5e-2 1/s. Before that commit: 103.9, 94.9, "
                       "93.2, 89.8 kPa (x0.91, x0.98, then falling on, x0.96; sample by sample x0.97, 0.96, 0.98, "
                       "0.95); with the sample of the builds before 1e58cbe x0.93 below (samples x0.85-1.02). A change of "
                       "rounding alone moves these means by up to 14 %. The model's brittle strength rises with falling rate only in "
                       "the transition (yield_vs_rate: maximum at 4e-4 1/s at -10 C), a decade or more below the "
                       "paper's 5e-2 1/s. Full level (the paper's 408 sample, one seed): 58.6, 43.2, 39.2, 46.0 "
                       "kPa -- now the yield rises below 5e-2 1/s (x1.17 from 4e-2 to 4e-3) as found, but it is "
                       "not flat above: it falls by x0.74 and x0.91 over the decades from 4 to 4e-2 1/s (as in "
                       "yield_vs_rate at -10 C: 59, 38, 41 kPa at 4, 4e-2, 4e-3 1/s)")

    @staticmethod
    def seeds(level):
        return (1, 2, 3, 4) if level == "quick" else (1,)

    def points(self, level):
        fs = 0.03 if level == "quick" else 0.1
        return {f"rate_{r:g}_seed_{seed}": point(level, strain_rate=r, temperature_c=self.temperature_c,
                                                  final_strain=fs, seed=seed)
                for r in self.rates for seed in self.seeds(level)}

    def plot(self, results):
        from .. import literature as lit
        from ..plot import plot_yield_vs_rate

        fig = plot_yield_vs_rate(list(results.values()))
        ax = fig.axes[0]
        y = self.mean_yields(results)
        ax.semilogx(list(y), [v / 1e3 for v in y.values()], "k-", lw=1, label="mean over the samples")
        row = lit.find("second_kind_brittleness_rate", mode="unconfined").iloc[0]
        ax.axvline(row.value, color="0.5", ls="--", lw=1, label=f"second brittleness from {row.value:g} 1/s (paper)")
        ax.set_title(f"{self.name}: {self.temperature_c:g} C", fontsize=9)
        ax.legend(fontsize=8)
        return fig

    def mean_yields(self, results):
        """Mean yield per rate over the samples (Pa), keyed by rate."""
        out = {}
        for r in self.rates:
            ys = [res.yield_strength for k, res in results.items() if k.startswith(f"rate_{r:g}_seed_")]
            out[r] = float(np.mean(ys))
        return out

    def decade_changes(self, yields):
        """log10 of the yield ratio over each decade of falling rate: (4 -> 0.4, 0.4 -> 4e-2, 4e-2 -> 4e-3)."""
        y = [yields[r] for r in self.rates]
        return [float(np.log10(b / a)) for a, b in zip(y[:-1], y[1:])]

    def judge(self, results, level, samples=None):
        y = self.mean_yields(results)
        above1, above2, below = self.decade_changes(y)
        ok = below > 0.0 and below > abs(above1) and below > abs(above2)
        row = literature.find("second_kind_brittleness_rate", mode="unconfined").iloc[0]
        n = len(self.seeds(level))
        ours = (", ".join(f"{r:g} 1/s: {_kpa(v)}" for r, v in y.items()) + (f" (mean of {n})" if n > 1 else "") +
                f"; x{10 ** above1:.2f}, x{10 ** above2:.2f} over the decades above, x{10 ** below:.2f} below")
        gaps = []
        if below <= 0.0:
            gaps.append(f"the yield falls from 4e-2 to 4e-3 1/s (x{10 ** below:.2f})")
        elif below <= max(abs(above1), abs(above2)):
            gaps.append(f"the decade below changes the yield less (x{10 ** below:.2f}) than one above "
                        f"(x{10 ** above1:.2f}, x{10 ** above2:.2f})")
        return self.outcome(f"transition at ~{row.value:g} 1/s, -7 to -8 C [{literature.short_citation(row)}, "
                            f"its ref. 18]", ours, "; ".join(gaps) or "-", ok, PAPER,
                            yields={f"{r:g}": v for r, v in y.items()},
                            decade_log10_changes=[above1, above2, below],
                            ratio_below_by_sample=[results[f"rate_{4e-3:g}_seed_{k}"].yield_strength /
                                                   results[f"rate_{4e-2:g}_seed_{k}"].yield_strength
                                                   for k in self.seeds(level)])


class ConfinedTemperature(Case):
    name = "confined_temperature"
    figure = "Figs. 16-17"
    finding = ("confined compression at 4 1/s splits at about -10 C: above it the gradient of the stress-strain "
               "curve falls continuously with strain, below it the gradient stays about constant at large strains")
    tolerance = ("ordering (511 kg/m3, 4 1/s): the gradient ratio (least-squares slope over 20-30 % strain / over "
                 "10-20 %) below 1 at -4 C, and larger at -16 C than at -4 C")
    temperatures = (-4.0, -16.0)
    in_default_tests = True
    known_deviation = ("quick level, mean of 4 samples: the gradient rises with strain at both temperatures (20-30 % "
                       "over 10-20 %: x1.14 at -4 C, x1.37 at -16 C since the bond kernels' arithmetic of commit "
                       "a6f1d91), so the -4 C curve does not fall as found, though -16 C now rises more; sample by "
                       "sample the scatter is larger than the effect sought (-4 C: 1.08, 1.24, 0.97, 1.26; -16 C: "
                       "1.10, 1.01, 1.62, 1.77), and changes of rounding alone move it: x1.21 / x1.25 (-4 C: 1.68, "
                       "1.21, 1.17, 0.77; -16 C: 1.19, 1.10, 1.56, 1.16) just before that commit, x1.23 / x1.24 with "
                       "session 15's build, x1.09 / x1.05 (samples 0.88-1.71 / 0.88-1.32) before the bonds were "
                       "listed by grain (session 14), x1.25 / x1.18 after it; one sample, seed 1, gave "
                       "1.15 / 1.09 before commit 1e58cbe and 0.88 / 1.00 after it. "
                       "Likely cause: past the yield point the stress is carried by grain contacts, whose laws "
                       "depend on temperature only through hardness and friction and do not creep; the paper "
                       "ascribes the split to creep at the micro-scale. Full level (paper's 511 sample): x1.82 at "
                       "-4 C, x1.70 at -16 C, the same picture")

    @staticmethod
    def seeds(level):
        # one 147-grain sample's gradient ratio moves with its realisation (a change of rounding in
        # the bond kernel took seed 1 from 1.15 / 1.09 to 0.88 / 1.00 at -4 / -16 C): the mean of 4
        return (1, 2, 3, 4) if level == "quick" else (1,)

    def points(self, level):
        fs = 0.3 if level == "quick" else 0.4
        return {f"T_{t:g}_seed_{seed}": point(level, strain_rate=4.0, temperature_c=t, final_strain=fs,
                                              mode="confined", density=511.0, coordination=3.5, seed=seed)
                for t in self.temperatures for seed in self.seeds(level)}

    def plot(self, results):
        from ..plot import plot_confined_stress_density

        return plot_confined_stress_density(list(results.values()))

    @staticmethod
    def gradient_ratio(result):
        e = np.asarray(result.series["strain"])
        s = np.asarray(result.series["stress_top"])

        def slope(lo, hi):
            m = (e >= lo) & (e <= hi)
            return float(np.polyfit(e[m], s[m], 1)[0])

        return slope(0.2, 0.3) / slope(0.1, 0.2)

    def judge(self, results, level, samples=None):
        by_sample = {t: [self.gradient_ratio(results[f"T_{t:g}_seed_{k}"]) for k in self.seeds(level)]
                     for t in self.temperatures}
        g = {t: float(np.mean(v)) for t, v in by_sample.items()}
        warm, cold = g[-4.0], g[-16.0]
        ok = warm < 1.0 and cold > warm
        row = literature.find("brittle_confined_regime_separation_temperature", mode="confined").iloc[0]
        n = len(self.seeds(level))
        ours = (", ".join(f"{t:g} C: {v:.2f}" for t, v in g.items()) + " (gradient 20-30 % / 10-20 %" +
                (f", mean of {n} samples: " + "; ".join(f"{t:g} C " + ", ".join(f"{x:.2f}" for x in v)
                                                         for t, v in by_sample.items()) if n > 1 else "") + ")")
        gaps = []
        if warm >= 1.0:
            gaps.append(f"gradient rising at -4 C (x{warm:.2f})")
        if cold <= warm:
            gaps.append(f"-16 C not above -4 C ({cold:.2f} vs {warm:.2f})")
        gap = "; ".join(gaps) or "-"
        return self.outcome(f"two regions split at {row.value:g} C [{literature.short_citation(row)}]", ours, gap,
                            ok, PAPER, gradient_ratio=g, gradient_ratio_by_sample=by_sample)


CASES = {c.name: c for c in (BrittleSawtooth(), BrittleOnsetAtLowDensity(), TransitionalSoftening(),
                             DuctilePlateau(), YieldVersusRate(), BondingStrength(), ConfinedDensity(),
                             ConfinedThresholdDensity(), SecondBrittleness(), SecondBrittlenessTransition(),
                             ConfinedTemperature())}

#: findings of the paper that no case checks yet (listed in the report, so nobody mistakes silence for a pass)
NOT_CHECKED = [
    ("Fig. 14 magnitudes", "yield strengths within the measured spread: no traceable measured strengths at the "
                           "paper's densities, temperatures and rates (validation/data/README.md)"),
]
