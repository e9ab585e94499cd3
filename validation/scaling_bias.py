"""Bias of time scaling on the brittle yield strength, over an ensemble of samples (issue 5).

    python validation/scaling_bias.py [--seeds 1 2 ... 8] [--effective-rates 0.05 0.55] [--processes 2]

One small sample's brittle peak is one realisation: which tooth of the sawtooth is highest moves
with any small change of the dynamics, so a single pair (scaled run, real-time run) mixes the
bias of the scaling with the sample's own scatter. Here every seed's sample runs in real time
and at each effective rate (S = effective rate / physical rate), and the paired differences are
summarised by their mean (the bias), sd and range. The default effective rates are the accurate
automatic target (0.05 1/s, I = 7.5e-5) and the rate the default budget caps slow tests at on
the 2,139-grain paper sample (0.55 1/s, benchmarks/README.md). Writes
validation/results/scaling_bias.json after every rate. Measures; asserts nothing.
"""
import argparse
import json
import os
import tempfile
import time

import numpy as np

import snowdem as sd

HERE = os.path.dirname(os.path.abspath(__file__))
FINAL_STRAIN = {4e-2: 0.003, 4e-3: 0.002}  # past the peak of seeds 1-8 (the test runs 12 seeds to 0.003)


def summary(diffs):
    d = np.asarray(diffs, float)
    return {"mean": float(d.mean()), "sd": float(d.std(ddof=1)) if d.size > 1 else float("nan"),
            "stderr": float(d.std(ddof=1) / np.sqrt(d.size)) if d.size > 1 else float("nan"),
            "min": float(d.min()), "max": float(d.max()), "n": int(d.size)}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, nargs="+", default=list(range(1, 9)))
    ap.add_argument("--rates", type=float, nargs="+", default=[4e-2, 4e-3])
    ap.add_argument("--effective-rates", type=float, nargs="+", default=[0.05, 0.55])
    ap.add_argument("--temperature-c", type=float, default=-10.0)
    ap.add_argument("--processes", type=int, default=os.cpu_count())
    ap.add_argument("--out", default=os.path.join(HERE, "results", "scaling_bias.json"))
    args = ap.parse_args()

    out = {"what": "paired difference of the yield strength, time-scaled vs real time, per sample seed",
           "preset": "small", "temperature_c": args.temperature_c, "seeds": args.seeds,
           "snowdem": sd.__version__, "build": sd.build_info,
           "written": None, "rates": {}}
    store = tempfile.mkdtemp(prefix="scaling-bias-")
    for rate in args.rates:
        fs = FINAL_STRAIN.get(rate, 0.003)
        scalings = ["real-time"] + [max(1.0, e / rate) for e in args.effective_rates]
        points = [dict(spec=sd.preset("small", seed=s), strain_rate=rate, temperature_c=args.temperature_c,
                       time_scaling=ts, final_strain=fs) for s in args.seeds for ts in scalings]
        t0 = time.time()
        df = sd.sweep(points=points, store=os.path.join(store, f"rate_{rate:g}"), processes=args.processes,
                      record_every=2.5e-5, budget=0, threads=1, progress=False)
        real = df[df["time_scale"] == 1.0].set_index("spec_seed")["yield_strength"]
        entry = {"final_strain": fs, "real_time_yield_pa": {int(k): float(v) for k, v in real.items()},
                 "wall_s": time.time() - t0, "scaled": []}
        for eff, S in zip(args.effective_rates, scalings[1:]):
            if S == 1.0:
                continue
            fast = df[np.isclose(df["time_scale"], S)].set_index("spec_seed")["yield_strength"]
            diffs = (fast / real - 1.0).dropna()
            st = summary(diffs)
            entry["scaled"].append({"effective_rate": eff, "time_scale": S,
                                    "paired_difference": {int(k): float(v) for k, v in diffs.items()}, **st})
            print(f"{rate:g} 1/s, S = {S:.3g} (effective {eff:g} 1/s): paired difference mean "
                  f"{100 * st['mean']:+.2f} %, sd {100 * st['sd']:.2f} %, range {100 * st['min']:+.2f} to "
                  f"{100 * st['max']:+.2f} % over {st['n']} samples", flush=True)
        out["rates"][f"{rate:g}"] = entry
        out["written"] = time.strftime("%Y-%m-%dT%H:%M:%S")
        os.makedirs(os.path.dirname(args.out), exist_ok=True)
        with open(args.out, "w") as f:
            json.dump(out, f, indent=1)
    print("wrote", args.out)


if __name__ == "__main__":
    main()
