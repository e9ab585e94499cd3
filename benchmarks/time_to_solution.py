"""Time to solution (issue 5): one unconfined compression test to 30 % strain at each strain rate
of the paper's Table 1 (4, 0.4, 0.04, 4e-3, 4e-4, 4e-6 1/s, -10 C) on the paper's 408 kg/m^3
sample (about 2,100 grains), with the default time_scaling="auto", on all cores. Target: each
under 10 minutes of wall time on 2 cores.

    python benchmarks/time_to_solution.py [--preset paper_408] [--rates 4 0.4 ...] [--final-strain 0.3]
                                          [--out benchmarks/results/time_to_solution.json]

Writes the JSON after every run (a killed benchmark keeps what it measured): per rate the time
scale chosen and why, effective rate, inertial number at the peak, time step, steps, particle-
steps, wall time, yield strength and regime, and the machine's load average before and after (the
machine is shared: a wall time measured under load is an upper bound). Asserts nothing.
"""
import argparse
import json
import os
import platform
import time
import warnings

import snowdem as sd
from host import cpu_model

TABLE1_RATES = (4.0, 0.4, 4e-2, 4e-3, 4e-4, 4e-6)
TARGET_WALL_S = 600.0


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--preset", default="paper_408")
    ap.add_argument("--rates", type=float, nargs="+", default=list(TABLE1_RATES))
    ap.add_argument("--final-strain", type=float, default=0.3)
    ap.add_argument("--temperature-c", type=float, default=-10.0)
    ap.add_argument("--threads", type=int, default=0,
                    help="0 = automatic (one thread per 1,000 grains, at most all cores: 2 for the paper's 408 sample)")
    ap.add_argument("--out", default=os.path.join(os.path.dirname(__file__), "results", "time_to_solution.json"))
    args = ap.parse_args()

    t0 = time.perf_counter()
    sample = sd.generate_sample(sd.preset(args.preset, seed=1))
    generation_wall = time.perf_counter() - t0
    out = {"meta": {"preset": args.preset, "n_grains": int(sample.n_grains), "n_bonds": int(sample.n_bonds),
                    "final_strain": args.final_strain, "temperature_c": args.temperature_c,
                    "threads": args.threads or sd._core.auto_threads(sample.n_grains), "target_wall_s": TARGET_WALL_S,
                    "generation_wall_s": generation_wall, "snowdem_version": sd.__version__,
                    "build_info": sd.build_info, "machine": platform.platform(), "cpu": cpu_model(), "cpu_count": os.cpu_count(),
                    "time": time.strftime("%Y-%m-%dT%H:%M:%S")},
           "runs": []}
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    print(f"{args.preset}: {sample.n_grains} grains, {sample.n_bonds} bonds (generated in {generation_wall:.1f} s)")
    for rate in args.rates:
        load_before = os.getloadavg()
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", sd.TimeScalingWarning)
            r = sd.compression_test(sample, strain_rate=rate, temperature_c=args.temperature_c,
                                    final_strain=args.final_strain, record_every=0.002, threads=args.threads,
                                    progress=True)
        ts = r.settings["time_scaling"]
        steps = float(r.settings["steps"])
        run = {"strain_rate": rate, "wall_time_s": r.wall_time, "under_target": r.wall_time <= TARGET_WALL_S,
               "time_scale": ts["time_scale"], "effective_strain_rate": rate * ts["time_scale"],
               "reasons": ts.get("reasons"), "inertial_number_at_peak": r.settings.get("inertial_number_at_peak"),
               "dt": r.settings.get("final_dt"), "steps": steps, "particle_steps": steps * sample.n_grains,
               "particle_steps_per_s": steps * sample.n_grains / r.wall_time,
               "yield_strength_pa": r.yield_strength, "regime": r.regime,
               "bonds_broken_fraction": float(r.series["bonds_broken"][-1]) / max(sample.n_bonds, 1),
               "warnings": [str(w.message) for w in caught],
               "load_average_before": load_before, "load_average_after": os.getloadavg()}
        out["runs"].append(run)
        with open(args.out, "w") as f:
            json.dump(out, f, indent=1, default=float)
        print(f"{rate:8.0e} 1/s: S = {run['time_scale']:<8.3g} {r.wall_time:7.1f} s "
              f"({'under' if run['under_target'] else 'OVER'} {TARGET_WALL_S:.0f} s)  yield "
              f"{r.yield_strength / 1e3:7.1f} kPa  {r.regime:<12}  load {load_before[0]:.1f}", flush=True)
    print("written", args.out)


if __name__ == "__main__":
    main()
