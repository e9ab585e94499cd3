"""Throughput of the engine: particle-steps per second (and bonds per second) at 1 and 2 threads
for loose packings of 1e3, 1e4 and 1e5 ice grains compressed by a plate, unbonded and bonded
(about 3 bonds per grain), and the memory per grain. Prints a table and writes JSON.

    python benchmarks/throughput.py [--sizes 1000 10000 100000] [--out benchmarks/results/throughput.json]

A benchmark measures; it asserts nothing. Speeds on a shared machine move by up to 1.5x between
runs: compare ratios measured in the same run.
"""
import argparse
import json
import os
import platform
import time

import numpy as np

import snowdem as sd
from host import cpu_model
from scenes import scene


def measure(n, bonded, threads, min_seconds=3.0):
    system = scene(n, bonded, threads)
    system.run(20)  # warm up: neighbour lists, caches
    steps, t0 = 0, time.perf_counter()
    chunk = max(10, int(2e6 / n))
    while time.perf_counter() - t0 < min_seconds:
        system.run(chunk)
        steps += chunk
    dt = time.perf_counter() - t0
    return {"grains": n, "bonded": bonded, "threads": threads, "steps": steps, "seconds": dt,
            "particle_steps_per_s": n * steps / dt, "bonds": int(system.n_bonds),
            "bonds_per_grain": 2.0 * system.n_bonds / n,
            "bond_steps_per_s": system.n_bonds * steps / dt if bonded else 0.0,
            "dt": system.dt, "memory_per_grain_bytes": system.memory_bytes() / n,
            "memory_note": "state, contact and bond arrays (capacities); walls' per-grain histories included"}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", type=int, nargs="+", default=[1000, 10000, 100000])
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--seconds", type=float, default=3.0)
    ap.add_argument("--out", default=os.path.join(os.path.dirname(__file__), "results", "throughput.json"))
    args = ap.parse_args()
    rows = []
    print(f"{'grains':>8} {'bonded':>6} {'thr':>3} {'particle-steps/s':>17} {'bond-steps/s':>13} {'B/grain':>8}")
    for bonded in (False, True):
        for n in args.sizes:
            for th in args.threads:
                r = measure(n, bonded, th, args.seconds)
                rows.append(r)
                print(f"{n:>8} {str(bonded):>6} {th:>3} {r['particle_steps_per_s']:>17.3e} "
                      f"{r['bond_steps_per_s']:>13.3e} {r['memory_per_grain_bytes']:>8.0f}", flush=True)
    for bonded in (False, True):
        for n in args.sizes:
            one = [r for r in rows if r["grains"] == n and r["bonded"] == bonded and r["threads"] == 1]
            two = [r for r in rows if r["grains"] == n and r["bonded"] == bonded and r["threads"] == 2]
            if one and two:
                two[0]["speedup_vs_1_thread"] = two[0]["particle_steps_per_s"] / one[0]["particle_steps_per_s"]
    out = {"benchmark": "throughput", "snowdem_version": sd.__version__, "build_info": sd.build_info,
           "machine": platform.machine(), "cpu": cpu_model(), "cpus": os.cpu_count(), "time": time.strftime("%Y-%m-%dT%H:%M:%S"),
           "results": rows}
    os.makedirs(os.path.dirname(args.out), exist_ok=True)
    with open(args.out, "w") as f:
        json.dump(out, f, indent=1)
    print(f"written {args.out}")


if __name__ == "__main__":
    main()
