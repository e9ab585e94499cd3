"""Multi-rate creep over sample realisations: paired yield-strength differences against creep
every step, next to the same for a change far below any method's error.

    python validation/creep_interval_pairs.py [--seeds 24] [--rate 4e-2] [--final-strain 0.002]
                                              [--intervals auto 8] [--out validation/results]

At a brittle rate one sample's curve moves by percents under a time step changed by 1e-9
(validation/speed_accuracy.py --sensitivity), so a single curve cannot tell whether multi-rate
creep (creep_interval, docs/numerics.md) changes the result. Over seeds it can: per seed the
'small' preset is generated once and tested in real time with creep every step (the reference),
with each interval, and with the reference's time step times (1 + 1e-9) (the chaos baseline);
the yield differences are paired by seed. A method that changes nothing systematic gives a mean
difference within a few standard errors of zero and a spread like the baseline's. Writes
creep_interval_pairs.json. Measures only; asserts nothing.
"""
import argparse
import json
import os
import statistics
import time
import warnings

import snowdem as sd

from speed_accuracy import creep_interval_arg  # validation/ is on the path of a script run from it


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=24)
    ap.add_argument("--preset", default="small")
    ap.add_argument("--rate", type=float, default=4e-2)
    ap.add_argument("--final-strain", type=float, default=0.002)
    ap.add_argument("--record-every", type=float, default=2.5e-5)
    ap.add_argument("--intervals", type=creep_interval_arg, nargs="+", default=["auto", 8])
    ap.add_argument("--out", default=os.path.join(os.path.dirname(__file__), "results"))
    args = ap.parse_args()
    warnings.simplefilter("ignore", sd.CreepIntervalWarning)  # recorded per run instead
    kw = dict(strain_rate=args.rate, temperature_c=-10.0, final_strain=args.final_strain,
              record_every=args.record_every, time_scaling=1, progress=False, threads=1)
    variants = {"baseline: time step x (1 + 1e-9)": dict(timestep_fraction=0.2 * (1 + 1e-9))}
    variants.update({f"creep_interval={N}": dict(creep_interval=N) for N in args.intervals})
    rows = []
    meta = {"preset": args.preset, "rate": args.rate, "temperature_c": -10.0, "final_strain": args.final_strain,
            "time_scaling": "real time", "snowdem_version": sd.__version__, "build_info": sd.build_info,
            "started": time.strftime("%Y-%m-%dT%H:%M:%S")}
    path = os.path.join(args.out, "creep_interval_pairs.json")
    os.makedirs(args.out, exist_ok=True)
    for seed in range(1, args.seeds + 1):
        sample = sd.generate_sample(sd.preset(args.preset, seed=seed))
        t0 = time.perf_counter()
        ref = sd.compression_test(sample, timestep_fraction=0.2, **kw)
        row = {"seed": seed, "reference_yield": ref.yield_strength, "reference_wall": time.perf_counter() - t0}
        for name, opts in variants.items():
            t0 = time.perf_counter()
            r = sd.compression_test(sample, **dict(kw, **dict({"timestep_fraction": 0.2}, **opts)))
            row[name] = {"yield": r.yield_strength, "difference": r.yield_strength / ref.yield_strength - 1.0,
                         "wall": time.perf_counter() - t0, "max_creep_split": r.settings["max_creep_split"]}
        rows.append(row)
        print(f"seed {seed:3d}: reference {ref.yield_strength / 1e3:7.2f} kPa; "
              + "; ".join(f"{k} {100 * row[k]['difference']:+.2f} %" for k in variants), flush=True)
        summary = {}
        for name in variants:
            d = [r[name]["difference"] for r in rows]
            sd_ = statistics.stdev(d) if len(d) > 1 else float("nan")
            summary[name] = {"mean": statistics.fmean(d), "sd": sd_, "standard_error": sd_ / len(d) ** 0.5,
                             "wall_over_reference": statistics.fmean(r[name]["wall"] / r["reference_wall"] for r in rows),
                             "max_creep_split": max(r[name]["max_creep_split"] for r in rows)}
        with open(path, "w") as f:  # after every seed: a stopped study keeps what it measured
            json.dump({"meta": dict(meta, seeds_done=len(rows)), "summary": summary, "rows": rows}, f, indent=1)
    for name, s in summary.items():
        print(f"{name}: mean {100 * s['mean']:+.2f} % +- {100 * s['standard_error']:.2f} % (sd {100 * s['sd']:.2f} %), "
              f"wall x{s['wall_over_reference']:.2f} of the reference, (N - 1) x <= {s['max_creep_split']:.1e}")
    print("wrote", path)


if __name__ == "__main__":
    main()
