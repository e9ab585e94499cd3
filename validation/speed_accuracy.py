"""Speed against accuracy of the time-scale bridging: yield strength and the whole stress-strain
curve against wall time for a ladder of settings (time scale S, time-step fraction), with the
real-time run as the reference, at a brittle (4e-2 1/s) and a transitional (4e-4 1/s) rate; with
--creep-intervals also multi-rate creep (creep_interval N or 'auto', docs/numerics.md) at the
time scales of --creep-time-scales.

    python validation/speed_accuracy.py [--preset small] [--final-strain 0.002] [--out validation/results]
        [--creep-intervals auto 8] [--creep-time-scales 1 10] [--no-ladder] [--sensitivity] [--tag NAME]

Writes speed_accuracy[_NAME].json and speed_accuracy[_NAME].png. The reference is real time (S = 1) at the
default time-step fraction; each point reports the error of the yield strength, the RMS
difference of the curve (on the reference's strains, relative to its peak) and the wall time.
"""
import argparse
import json
import os
import time

import numpy as np

import snowdem as sd

LADDER_S = (1, 2, 5, 10, 20, 50, 100, 200, 500, 1000, 5000)
FRACTIONS = (0.1, 0.2, 0.35)
# changes far below any method's error (the reference run otherwise): how far they move this one
# sample's result tells what a single curve can resolve (a brittle one: little, docs/numerics.md)
SENSITIVITY = (("tensile strength x (1 + 1e-4)", 0.2, {"tensile_strength": 1.1e6 * (1 + 1e-4)}),
               ("time step x (1 + 1e-9)", 0.2 * (1 + 1e-9), {}))


def run(sample, rate, S, fraction, final_strain, record_every, threads=1, creep_interval=1, **options):
    t0 = time.perf_counter()
    r = sd.compression_test(sample, strain_rate=rate, temperature_c=-10.0, final_strain=final_strain,
                            record_every=record_every, time_scaling=S, timestep_fraction=fraction, progress=False,
                            threads=threads, creep_interval=creep_interval, **options)
    return r, time.perf_counter() - t0


def creep_interval_arg(text):
    """A command-line creep_interval: a number of steps or 'auto'."""
    return text if text == "auto" else int(text)


def curve_error(ref, r):
    e, s = np.asarray(ref.series["strain"]), np.asarray(ref.series["stress_top"])
    s2 = np.interp(e, np.asarray(r.series["strain"]), np.asarray(r.series["stress_top"]))
    return float(np.sqrt(np.mean((s2 - s) ** 2)) / max(s.max(), 1e-12))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--preset", default="small")
    ap.add_argument("--rates", type=float, nargs="+", default=[4e-2, 4e-4])
    ap.add_argument("--final-strain", type=float, default=0.002)
    ap.add_argument("--record-every", type=float, default=2.5e-5)
    ap.add_argument("--max-wall", type=float, default=1800.0, help="skip settings expected to exceed this (s)")
    ap.add_argument("--threads", type=int, default=1, help="per run (1: wall times comparable on a shared machine)")
    ap.add_argument("--creep-intervals", type=creep_interval_arg, nargs="*", default=[],
                    help="multi-rate creep settings to add (N or auto), at fraction 0.2")
    ap.add_argument("--creep-time-scales", type=float, nargs="+", default=[1, 10])
    ap.add_argument("--no-ladder", action="store_true", help="only the reference and the multi-rate points")
    ap.add_argument("--sensitivity", action="store_true",
                    help="add the reference with the bonds' tensile strength changed by 1e-4 and the time step "
                         "by 1e-9 (relative): how far changes below any method's error move this one sample's curve")
    ap.add_argument("--tag", default="", help="suffix of the output files")
    ap.add_argument("--out", default=os.path.join(os.path.dirname(__file__), "results"))
    args = ap.parse_args()
    name = "speed_accuracy" + (f"_{args.tag}" if args.tag else "")
    import warnings

    warnings.simplefilter("ignore", sd.TimeScalingWarning)
    sample = sd.generate_sample(sd.preset(args.preset, seed=1))
    rows = []
    os.makedirs(args.out, exist_ok=True)
    meta = {"preset": args.preset, "n_grains": int(sample.n_grains), "final_strain": args.final_strain,
            "threads": args.threads, "creep_intervals": args.creep_intervals,
            "snowdem_version": sd.__version__, "build_info": sd.build_info, "ice": sd.ice.params_to_dict(),
            "time": time.strftime("%Y-%m-%dT%H:%M:%S")}

    def save():  # after every run: a stopped study keeps what it measured
        meta["load_average"] = os.getloadavg()
        with open(os.path.join(args.out, name + ".json"), "w") as f:
            json.dump({"meta": meta, "rows": rows}, f, indent=1)
    def record(study, rate, S, fraction, N, r, wall, ref, **extra):
        """One run's row against the reference, kept and saved at once."""
        row = {"rate": rate, "time_scale": S, "fraction": fraction, "creep_interval": N, "wall_time": wall,
               "study": study, "yield_strength": r.yield_strength,
               "yield_error": r.yield_strength / ref.yield_strength - 1.0, "curve_error": curve_error(ref, r),
               "inertial_number": r.settings["time_scaling"]["inertial_number"],
               "max_creep_split": r.settings["max_creep_split"],
               "final_creep_interval": r.settings["final_creep_interval"], "reference": study == "reference", **extra}
        rows.append(row)
        save()
        return row

    for rate in args.rates:
        ref, ref_wall = run(sample, rate, 1, 0.2, args.final_strain, args.record_every, args.threads)
        record("reference", rate, 1, 0.2, 1, ref, ref_wall, ref)
        print(f"rate {rate:g}: reference {ref.yield_strength / 1e3:.3f} kPa in {ref_wall:.1f} s", flush=True)
        for fraction in ([] if args.no_ladder else FRACTIONS):
            for S in LADDER_S:
                if S == 1 and fraction == 0.2:
                    continue
                if ref_wall / S * 0.2 / fraction > args.max_wall:
                    continue
                r, wall = run(sample, rate, S, fraction, args.final_strain, args.record_every, args.threads)
                row = record("ladder", rate, S, fraction, 1, r, wall, ref)
                print(f"  S={S:<6g} f={fraction:<4} yield {r.yield_strength / 1e3:8.3f} kPa "
                      f"err {100 * row['yield_error']:+6.2f} %  curve {100 * row['curve_error']:5.2f} %  "
                      f"I={row['inertial_number']:.2e}  {wall:7.1f} s", flush=True)
        for label, fraction, options in (SENSITIVITY if args.sensitivity else ()):
            r, wall = run(sample, rate, 1, fraction, args.final_strain, args.record_every, args.threads, **options)
            row = record("sensitivity", rate, 1, fraction, 1, r, wall, ref, perturbation=label)
            print(f"  {label}: yield {r.yield_strength / 1e3:8.3f} kPa "
                  f"err {100 * row['yield_error']:+6.2f} %  curve {100 * row['curve_error']:5.2f} %", flush=True)
        for N in args.creep_intervals:
            for S in args.creep_time_scales:
                if ref_wall / S > args.max_wall or (N == 1 and S == 1):
                    continue
                r, wall = run(sample, rate, S, 0.2, args.final_strain, args.record_every, args.threads, N)
                row = record("multi-rate", rate, S, 0.2, N, r, wall, ref, creep=bool(r.settings["physics"]["creep"]))
                print(f"  creep_interval={N!s:<4} S={S:<6g} yield {r.yield_strength / 1e3:8.3f} kPa "
                      f"err {100 * row['yield_error']:+6.2f} %  curve {100 * row['curve_error']:5.2f} %  "
                      f"(N - 1) x {row['max_creep_split']:.1e}, ended at N = {row['final_creep_interval']}  {wall:7.1f} s",
                      flush=True)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ladder = [r for r in rows if r.get("study") == "ladder"]
    multi_rate = [r for r in rows if r.get("study") == "multi-rate"]
    fig, axes = plt.subplots(1, len(args.rates), figsize=(5.5 * len(args.rates), 4), squeeze=False)
    for ax, rate in zip(axes[0], args.rates):
        for fraction, marker in zip(FRACTIONS, "os^"):
            pts = [r for r in ladder if r["rate"] == rate and r["fraction"] == fraction]
            if pts:
                ax.loglog([p["wall_time"] for p in pts], [max(abs(p["yield_error"]), 1e-4) for p in pts], marker + "-",
                          label=f"dt = {fraction} x critical")
                for p in pts:
                    ax.annotate(f"S={p['time_scale']:g}", (p["wall_time"], max(abs(p["yield_error"]), 1e-4)), fontsize=6)
        for N, marker in zip(args.creep_intervals, "*Dvp"):
            pts = [r for r in multi_rate if r["rate"] == rate and r["creep_interval"] == N]
            if pts:
                ax.loglog([p["wall_time"] for p in pts], [max(abs(p["yield_error"]), 1e-4) for p in pts], marker,
                          ms=9, label=f"creep_interval={N}, dt = 0.2 x critical")
                for p in pts:
                    ax.annotate(f"S={p['time_scale']:g}", (p["wall_time"], max(abs(p["yield_error"]), 1e-4)), fontsize=6)
        for p in [r for r in rows if r["rate"] == rate and r["study"] == "sensitivity"]:
            ax.axhline(max(abs(p["yield_error"]), 1e-4), color="purple", ls=":", lw=0.8,
                       label=f"reference, {p['perturbation']}")
        ref = [r for r in rows if r["rate"] == rate and r["reference"]][0]
        ax.axvline(ref["wall_time"], color="gray", ls=":", label="real-time reference")
        ax.axhline(0.03, color="red", ls="--", lw=0.8, label="3 %")
        ax.set_xlabel("wall time (s)")
        ax.set_ylabel("|yield strength error|")
        ax.set_title(f"{rate:g} 1/s, {sample.n_grains} grains")
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(args.out, name + ".png"), dpi=120)
    print("written", args.out)


if __name__ == "__main__":
    main()
