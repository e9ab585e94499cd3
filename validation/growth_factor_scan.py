"""The validation cases at the quick level for several neck-growth factors (System option
sintering_growth_factor, the fraction of a neck's creep shortening that grows it by eq. 16).

    python validation/growth_factor_scan.py [--factors 1 0.1 0.01 0.001] [--cases ...] [--processes 2]

With the calibrated neck creep factor F = 1000, neck growth runs 1000 times faster than with
bulk-ice creep, and it is what keeps the transitional regime from softening
(validation/transitional_diagnosis.py). The growth also gives the strength maximum in the
transition, so a smaller growth factor is judged against every case it may move: each case's
own runs and judge (snowdem.validation.cases), with the factor added to every run.
Writes validation/results/growth_factor_scan.json. Measures; the default model is unchanged.
"""
import argparse
import json
import os
import tempfile
import time

import snowdem as sd
from snowdem import validation

HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT_CASES = ["transitional_softening", "yield_vs_rate", "ductile_plateau", "brittle_sawtooth", "bonding_strength"]


def summary(outcome):
    if not outcome.results:
        return {"status": "runs failed", "gap": outcome.gap}
    return {"status": outcome.status, "ours": outcome.ours, "gap": outcome.gap,
            "yields_kpa": {n: r.yield_strength / 1e3 for n, r in outcome.results.items()},
            "regimes": {n: r.regime for n, r in outcome.results.items()}}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--factors", type=float, nargs="+", default=[1.0, 0.1, 0.01, 0.001])
    ap.add_argument("--cases", nargs="+", default=DEFAULT_CASES)
    ap.add_argument("--processes", type=int, default=os.cpu_count())
    ap.add_argument("--store", default=None, help="directory of the runs (default: a new temporary one)")
    ap.add_argument("--out", default=os.path.join(HERE, "results", "growth_factor_scan.json"))
    args = ap.parse_args()
    store = args.store or tempfile.mkdtemp(prefix="growth-factor-scan-")
    out = {"what": "quick-level validation cases with sintering_growth_factor added to every run",
           "snowdem": sd.__version__, "build": sd.build_info, "ice": sd.ice.params_to_dict(),
           "factors": args.factors, "cases": args.cases, "store": store, "results": {}}
    t0 = time.time()
    for factor in args.factors:
        outcomes = validation.run(args.cases, level="quick", store=store, processes=args.processes, progress=False,
                                  extra={"sintering_growth_factor": float(factor)})
        row = {o.case: summary(o) for o in outcomes}
        for name, r in row.items():
            print(f"factor {factor:g}  {name:<24} {r['status']:<6} {r.get('ours', '')}", flush=True)
        out["results"][f"{factor:g}"] = row
        out["wall_s"] = time.time() - t0
        out["written"] = time.strftime("%Y-%m-%d %H:%M")
        os.makedirs(os.path.dirname(args.out), exist_ok=True)
        with open(args.out, "w") as f:
            json.dump(out, f, indent=1)


if __name__ == "__main__":
    main()
