"""Cost versus N for snowdem alone: particle-steps/s from 1e3 to 1e5 grains on the peer scene
(common.py: relaxed jittered lattice, Hertz law, dt 4e-7 s, floor + moving top plate),
unbonded and bonded (pairs closer than 1.05 x the sum of radii, full snowdem ice bonds with
creep and fracture), at 1 and 2 threads. A cost linear in N is a flat line of
particle-steps/s.

    python benchmarks/peers/scaling.py [--sizes 1000 2000 5000 10000 20000 50000 100000]
                                       [--threads 1 2] [--repeats 3]

Writes benchmarks/results/scaling.json and benchmarks/results/scaling.png. Each System is
built once; the repeats are consecutive timed chunks of about 2e7 particle-steps (at most
4000 steps, at least 100). Each thread count runs in its own process with OMP_NUM_THREADS
set to it (an early build's System(threads=1) left two OpenMP regions on the default team, which
on a busy machine made a 1-thread run up to 100x slower; every region now takes the System's
count, and the separate processes keep the runs independent). Measures; asserts nothing.
"""
import argparse
import json
import os
import subprocess
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import common  # noqa: E402
import snowdem_run  # noqa: E402

import snowdem as sd  # noqa: E402

RESULTS = os.path.join(os.path.dirname(HERE), "results")


def measure(sc, bonded, threads, repeats, warmup=200):
    n = sc["grains"]
    system = snowdem_run.build(sc, bonded, threads)
    system.run(warmup)
    steps = int(np.clip(2e7 / n, 100, 4000))
    rates = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        system.run(steps)
        rates.append(n * steps / (time.perf_counter() - t0))
    e = system.energy()
    return {"grains": n, "bonded": bonded, "threads": threads, "steps_per_chunk": steps, "rates": rates,
            "particle_steps_per_s_median": float(np.median(rates)), "min": float(min(rates)),
            "max": float(max(rates)), "bonds_per_grain": 2.0 * system.n_bonds / n,
            "contacts_per_grain": 2.0 * system.n_contacts / n,
            "kinetic_energy": e["kinetic_translational"] + e["kinetic_rotational"],
            "memory_per_grain_bytes": system.memory_bytes() / n}


def plot(rows, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.5))
    styles = {(False, 1): ("C0", "o", "-"), (False, 2): ("C0", "s", "--"),
              (True, 1): ("C3", "o", "-"), (True, 2): ("C3", "s", "--")}
    for key in sorted({(r["bonded"], r["threads"]) for r in rows}):
        rs = sorted((r for r in rows if (r["bonded"], r["threads"]) == key), key=lambda r: r["grains"])
        n = np.array([r["grains"] for r in rs])
        med = np.array([r["particle_steps_per_s_median"] for r in rs])
        lo = med - np.array([r["min"] for r in rs])
        hi = np.array([r["max"] for r in rs]) - med
        c, m, ls = styles.get(key, ("k", "x", ":"))
        ax.errorbar(n, med, yerr=[lo, hi], color=c, marker=m, ls=ls, capsize=3,
                    label=f"{'bonded' if key[0] else 'unbonded'}, {key[1]} thread{'s' if key[1] > 1 else ''}")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("grains N")
    ax.set_ylabel("particle-steps / s")
    ax.set_title("snowdem cost vs N (flat = cost linear in N)\nHertz law, dt 4e-7 s, plate compression; "
                 "median of repeats, bars min-max", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", type=int, nargs="+", default=[1000, 2000, 5000, 10000, 20000, 50000, 100000])
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--workdir", default=os.path.join(HERE, "work"))
    ap.add_argument("--out", default=os.path.join(RESULTS, "scaling.json"))
    ap.add_argument("--png", default=os.path.join(RESULTS, "scaling.png"))
    ap.add_argument("--wait-policy", choices=["auto", "default", "passive"], default="auto",
                    help="OMP_WAIT_POLICY=passive when the machine is busy (auto, as run.py), never, always")
    ap.add_argument("--child", help=argparse.SUPPRESS)  # internal: one thread count, rows to this file
    args = ap.parse_args()
    if args.child:
        rows = []
        for n in args.sizes:
            sc = common.make_packing(n, args.seed, args.workdir)
            for bonded in (False, True):
                r = measure(sc, bonded, args.threads[0], args.repeats)
                rows.append(r)
                print(f"{n:>7} {str(bonded):>6} {args.threads[0]:>3} {r['particle_steps_per_s_median']:>10.3e} "
                      f"({r['min']:.2e}-{r['max']:.2e}) {r['bonds_per_grain']:>8.2f} {r['contacts_per_grain']:>7.2f} "
                      f"{r['memory_per_grain_bytes']:>7.0f}", flush=True)
        with open(args.child, "w") as f:
            json.dump(rows, f)
        return
    t_start = time.perf_counter()
    load0 = os.getloadavg()
    passive = args.wait_policy == "passive" or (args.wait_policy == "auto" and load0[0] > (os.cpu_count() or 1) - 0.5)
    print(f"load average {load0[0]:.2f}: OpenMP wait policy {'passive' if passive else 'runtime default'}", flush=True)
    os.makedirs(RESULTS, exist_ok=True)
    os.makedirs(args.workdir, exist_ok=True)
    for n in args.sizes:  # packings first (cached in workdir), outside the timed processes
        common.make_packing(n, args.seed, args.workdir)
    rows = []
    print(f"{'grains':>7} {'bonded':>6} {'thr':>3} {'p-steps/s':>10} {'(min-max)':>21} {'bonds/gr':>8} "
          f"{'cont/gr':>7} {'B/grain':>7}", flush=True)
    for th in args.threads:
        part = os.path.join(args.workdir, f"scaling_t{th}.json")
        cmd = [sys.executable, os.path.abspath(__file__), "--child", part, "--threads", str(th),
               "--repeats", str(args.repeats), "--seed", str(args.seed), "--workdir", args.workdir,
               "--sizes"] + [str(n) for n in args.sizes]
        env = dict(os.environ, OMP_NUM_THREADS=str(th))
        if passive:
            env["OMP_WAIT_POLICY"] = "passive"
        subprocess.run(cmd, check=True, env=env)
        with open(part) as f:
            rows += json.load(f)
    # linearity: rate at the largest N over the rate at the smallest, per curve
    lin = {}
    for key in sorted({(r["bonded"], r["threads"]) for r in rows}):
        rs = sorted((r for r in rows if (r["bonded"], r["threads"]) == key), key=lambda r: r["grains"])
        n = np.log([r["grains"] for r in rs])
        y = np.log([r["particle_steps_per_s_median"] for r in rs])
        slope = float(np.polyfit(n, y, 1)[0]) if len(rs) > 1 else None
        lin[f"{'bonded' if key[0] else 'unbonded'}_{key[1]}thr"] = {
            "rate_largest_over_smallest": rs[-1]["particle_steps_per_s_median"] / rs[0]["particle_steps_per_s_median"],
            "loglog_slope_of_rate_vs_N": slope,
            "note": "slope 0 = cost exactly linear in N; -0.1 = cost ~ N^1.1"}
    out = {"benchmark": "scaling", "snowdem_version": sd.__version__, "build_info": sd.build_info,
           "time": time.strftime("%Y-%m-%dT%H:%M:%S"), "cpu": common.cpu_model(), "cpus": os.cpu_count(),
           "load_average_at_start": load0, "load_average_at_end": os.getloadavg(),
           "omp_wait_policy": "passive" if passive else "runtime default",
           "scene": "benchmarks/peers/common.py (same as the peer comparison), contact_law hertz, dt 4e-7 s",
           "linearity": lin, "results": rows, "seconds": time.perf_counter() - t_start}
    with open(args.out, "w") as f:
        json.dump(out, f, indent=1)
    plot(rows, args.png)
    for k, v in lin.items():
        print(f"{k}: rate(N max)/rate(N min) = {v['rate_largest_over_smallest']:.2f}, "
              f"log-log slope {v['loglog_slope_of_rate_vs_N']:+.3f}")
    print(f"written {args.out} and {args.png} ({out['seconds']:.0f} s)")


if __name__ == "__main__":
    main()
