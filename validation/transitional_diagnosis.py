"""What keeps the transitional regime from softening (validation case transitional_softening).

    python validation/transitional_diagnosis.py [--temperatures -4 -10 -16] [--final-strain 0.15] [--processes 2]

At 4e-4 1/s the paper's samples peak and then soften without an abrupt collapse (its Fig. 8);
snowdem's harden instead (quick and full level, validation/report.md). At that rate the automatic
physics rules switch on everything that strengthens the skeleton as it is compressed: new bonds
between grains that stay in contact (and the healing of broken ones), and neck growth by pressure
sintering (eq. 16), which follows the neck creep -- and the neck creep carries the calibrated
factor F = 1000 (docs/physics.md, "Neck creep calibration"). This runs the quick validation sample
(147 grains, time-scaled as the quick level is) at 4e-4 1/s with the automatic physics, with bond
formation off, and with neck growth off, and writes peak, post-peak softening and regime of each
to validation/results/transitional_diagnosis.json. Measures; asserts nothing.
"""
import argparse
import json
import os
import tempfile
import time

import numpy as np

import snowdem as sd
from snowdem.store import load_result
from snowdem.timescale import physics_rules
from snowdem.validation.runs import QUICK_EFFECTIVE_RATE, spec_for

HERE = os.path.dirname(os.path.abspath(__file__))
RATE = 4e-4
VARIANTS = {"auto": {}, "no_bond_formation": {"bond_formation": False}, "no_neck_growth": {"sintering_growth": False}}
STRAINS = (0.01, 0.02, 0.03, 0.05, 0.08, 0.1, 0.12, 0.15, 0.2, 0.25)


def describe(result):
    e = np.asarray(result.series["strain"])
    s = np.asarray(result.series["stress_top"])
    k = int(np.argmax(s))
    return {"regime": result.regime, "peak_pa": float(s[k]), "peak_strain": float(e[k]),
            "end_over_peak": float(s[-1] / s[k]) if s[k] > 0 else float("nan"),
            "stress_pa_at": {f"{x:g}": float(np.interp(x, e, s)) for x in STRAINS if x <= e[-1]}}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--temperatures", type=float, nargs="+", default=[-4.0, -10.0, -16.0])
    ap.add_argument("--final-strain", type=float, default=0.15)
    ap.add_argument("--processes", type=int, default=os.cpu_count())
    ap.add_argument("--out", default=os.path.join(HERE, "results", "transitional_diagnosis.json"))
    args = ap.parse_args()

    spec = spec_for("quick")
    points, names = [], []
    for t in args.temperatures:
        auto, _ = physics_rules(RATE, args.final_strain, t)  # what physics="auto" chooses
        for name, change in VARIANTS.items():
            points.append(dict(spec=spec.to_dict(), strain_rate=RATE, temperature_c=t,
                               physics="auto" if not change else {**auto, **change},
                               time_scaling=QUICK_EFFECTIVE_RATE / RATE, final_strain=args.final_strain))
            names.append((t, name))
    t0 = time.time()
    store = tempfile.mkdtemp(prefix="transitional-diagnosis-")
    df = sd.sweep(points=points, store=store, processes=args.processes, record_every=args.final_strain / 1000,
                  budget=0, threads=1, progress=False)
    out = {"what": "quick sample at 4e-4 1/s: automatic physics against bond formation off and neck growth off",
           "preset": "small", "strain_rate": RATE, "time_scale": QUICK_EFFECTIVE_RATE / RATE,
           "final_strain": args.final_strain, "snowdem": sd.__version__, "build": sd.build_info,
           "ice": sd.ice.params_to_dict(), "wall_s": time.time() - t0, "written": time.strftime("%Y-%m-%d %H:%M"), "runs": []}
    for (t, name), (_, row) in zip(names, df.iterrows()):
        if row.status != "done":
            out["runs"].append({"temperature_c": t, "variant": name, "status": row.status, "error": row.get("error")})
            continue
        res = load_result(os.path.join(store, f"run-{row.key}.h5"))
        out["runs"].append({"temperature_c": t, "variant": name, **describe(res)})
    os.makedirs(os.path.dirname(args.out), exist_ok=True)
    with open(args.out, "w") as f:
        json.dump(out, f, indent=1)
    for r in out["runs"]:
        if "peak_pa" not in r:
            print(r)
            continue
        at = r["stress_pa_at"]
        print(f"{r['temperature_c']:>5g} C  {r['variant']:<18} {r['regime']:<12} peak {r['peak_pa'] / 1e3:6.1f} kPa at "
              f"{100 * r['peak_strain']:5.2f} %, end/peak {r['end_over_peak']:.2f}; "
              + " ".join(f"{float(k) * 100:g}%:{v / 1e3:.0f}" for k, v in at.items()))


if __name__ == "__main__":
    main()
