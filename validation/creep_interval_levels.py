"""Where creep_interval='auto' gains: the quick validation level's runs, per step and 'auto'.

    python validation/creep_interval_levels.py [--rates 4 0.4 4e-2 4e-4 4e-6] [--seed 1]
                                               [--out validation/results]

Each rate is run as `snowdem validate --quick` runs it (the 'small' preset, time-scaled to an
effective QUICK_EFFECTIVE_RATE; real time at 0.5 1/s and above), to 5 % strain at 0.4 1/s and
faster and to 10 % below, once with creep every step and once with 'auto', one thread. Recorded:
the interval 'auto' ended on, its largest (N - 1) x and whether it warned, the wall-time ratio
and the yield strengths. In a time-scaled run the creep step per step is S times larger, so
'auto' is expected to run at N = 1 there (docs/numerics.md, "Multi-rate creep"). One run per
rate: wall-time ratios carry the host's noise. Writes creep_interval_levels.json. Measures only;
asserts nothing.
"""
import argparse
import json
import os
import time
import warnings

import snowdem as sd
from snowdem.validation.runs import point


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rates", type=float, nargs="+", default=[4.0, 0.4, 4e-2, 4e-4, 4e-6])
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", default=os.path.join(os.path.dirname(__file__), "results"))
    args = ap.parse_args()
    sample = sd.generate_sample(sd.preset("small", seed=args.seed))
    rows = []
    for rate in args.rates:
        final = 0.05 if rate > 1e-3 else 0.1
        p = point("quick", strain_rate=rate, temperature_c=-10.0, final_strain=final)
        runs = {}
        for interval in (1, "auto"):
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always", sd.CreepIntervalWarning)
                r = sd.compression_test(sample, strain_rate=rate, temperature_c=-10.0, final_strain=final,
                                        time_scaling=p["time_scaling"], record_every=p["record_every"],
                                        creep_interval=interval, threads=1, progress=False)
            runs[str(interval)] = {"yield_strength": r.peak_stress, "wall_time": r.wall_time,
                                   "final_creep_interval": r.settings["final_creep_interval"],
                                   "max_creep_split": r.settings["max_creep_split"],
                                   "warned": any(issubclass(w.category, sd.CreepIntervalWarning) for w in caught)}
        per_step, auto = runs["1"], runs["auto"]
        row = {"strain_rate": rate, "time_scale": p["time_scaling"], "final_strain": final, "runs": runs,
               "speedup": per_step["wall_time"] / auto["wall_time"],
               "yield_difference": auto["yield_strength"] / per_step["yield_strength"] - 1}
        rows.append(row)
        print(f"{rate:g} 1/s (S = {p['time_scaling']:g}): auto ended at N = {auto['final_creep_interval']}, (N - 1) x "
              f"{auto['max_creep_split']:.2g}{' (warned)' if auto['warned'] else ''}, x{row['speedup']:.2f}, yield "
              f"{row['yield_difference']:+.1e}", flush=True)
    os.makedirs(args.out, exist_ok=True)
    path = os.path.join(args.out, "creep_interval_levels.json")
    with open(path, "w") as f:
        json.dump({"script": "validation/creep_interval_levels.py", "written": time.strftime("%Y-%m-%dT%H:%M:%S"),
                   "preset": "small", "seed": args.seed, "temperature_c": -10.0, "threads": 1, "rows": rows}, f, indent=1)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
