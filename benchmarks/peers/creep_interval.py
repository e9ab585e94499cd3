"""Speed and accuracy of multi-rate creep (System option creep_interval) on the bonded peer scene.

    python benchmarks/peers/creep_interval.py [--sizes 5000 20000] [--threads 1 2]
                                              [--intervals 1 2 4 8 16 auto] [--chunks 15] [--chunk-steps 200]
                                              [--seeds 1 2 3] [--no-fracture]

One process per (grains, threads), OMP_NUM_THREADS set: a System per interval, all built from the same scene, are
stepped in turn chunk by chunk (chunk-steps steps each, after a warm-up), so that every interval
sees the same minutes of a noisy shared machine; the speed ratio to creep_interval = 1 is taken
chunk by chunk and its median reported. At the end each System's bond stresses, spins and
positions are compared with the per-step one's (largest difference over the largest value), next
to the same figures for a run whose time step differs by 1e-13 (the scene's sensitivity to
round-off) and for one whose bonds are 1e-4 stronger (a change of about the multi-rate error's
size), both with creep every step; and the number of bonds that broke at another step than in
the per-step run (a moved break changes the stresses around it far beyond the method's error:
docs/numerics.md, "Multi-rate creep"), with the largest (N - 1) x per step the engine measured
(System.max_creep_split) and, for 'auto' (the run chooses N), the interval it ended on. Writes
benchmarks/results/creep_interval.json. Measures only; asserts nothing.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import common  # noqa: E402
import snowdem_run  # noqa: E402

import snowdem as sd  # noqa: E402


def _state(system):
    b = system.bond_arrays()
    broken_at = np.asarray(b["broken_at"])
    # the step of each break (-1: intact), not its time: a run whose time step differs by 1e-13 breaks
    # every bond at another time, but a break moved only if it came at another step
    broken_step = np.where(broken_at >= 0, np.rint(broken_at / system.dt), -1).astype(np.int64)
    return {"positions": np.asarray(system.positions), "angular_velocities": np.asarray(system.angular_velocities),
            "normal_stress": np.asarray(b["normal_stress"]), "shear_stress": np.asarray(b["shear_stress"]),
            "radius": np.asarray(b["radius"]), "broken_step": broken_step}


def _difference(a, b):
    # broken bonds keep the stresses they broke at: a break one step earlier or later (fracture is
    # a threshold, and any change of the trajectory can move one) shows here as a large difference,
    # and in the intact bonds around it; so the breaks that moved are counted beside it
    d = {k: float(np.max(np.abs(a[k] - b[k])) / max(np.max(np.abs(b[k])), 1e-300)) for k in b if k != "broken_step"}
    moved = a["broken_step"] != b["broken_step"]
    both = moved & (a["broken_step"] >= 0) & (b["broken_step"] >= 0)
    d["breaks_moved"] = int(np.sum(moved))  # broke at another step, or in one run only
    d["breaks_in_one_run_only"] = int(np.sum(moved & ~both))
    d["largest_shift_steps"] = int(np.max(np.abs(a["broken_step"][both] - b["broken_step"][both]), initial=0))
    d["breaks"] = int(np.sum(b["broken_step"] >= 0))
    return d


#: the bond tensile strength the scene runs with: the engine's default (Pa)
TENSILE_STRENGTH = sd._core.SystemConfig().tensile_strength


def scene(n, seed):
    """The peer scene of n grains: run.py's packing (seed 1, in work/), or another seed's in
    work/seed_<seed>/; make_packing reuses one already written."""
    workdir = os.path.join(HERE, "work") if seed == 1 else os.path.join(HERE, "work", f"seed_{seed}")
    return common.make_packing(n, seed, workdir)


def measure(n, threads, intervals, chunks, chunk_steps, warmup, fracture=True, seed=1):
    sc = scene(n, seed)
    systems = {N: snowdem_run.build(sc, True, threads, creep_interval=N) for N in intervals}
    # creep every step, changed by far less than any method's error (round-off) and by about the
    # multi-rate error (a bond strength 1e-4 higher): how far such changes alone move the breaks
    perturbed = snowdem_run.build(sc, True, threads)
    perturbed.set_dt(common.DT * (1 + 1e-13))
    stronger = snowdem_run.build(sc, True, threads, tensile_strength=TENSILE_STRENGTH * (1 + 1e-4))
    references = [perturbed, stronger]
    if not fracture:  # the method's own error, without the breaks a tiny change can move by a step
        for s in list(systems.values()) + references:
            s.physics = {"fracture": False}
    for s in list(systems.values()) + references:
        s.run(warmup)
    times = {N: [] for N in intervals}
    for c in range(chunks):
        order = intervals if c % 2 == 0 else intervals[::-1]  # no interval always first
        for N in order:
            t0 = time.perf_counter()
            systems[N].run(chunk_steps)
            times[N].append(time.perf_counter() - t0)
    for s in references:
        s.run(chunks * chunk_steps)
    ref = _state(systems[intervals[0]])
    out = {"grains": n, "seed": seed, "threads": threads, "bonds": sc["bonds"], "fracture": fracture, "steps": warmup + chunks * chunk_steps,
           "load_average": os.getloadavg()[0], "round_off_sensitivity": _difference(_state(perturbed), ref),
           "strength_sensitivity": _difference(_state(stronger), ref),
           "intervals": {}}
    for N in intervals:
        ratios = [a / b for a, b in zip(times[intervals[0]], times[N])]
        rate = n * chunk_steps / statistics.median(times[N])
        out["intervals"][N] = {"particle_steps_per_s": rate, "speedup_median": statistics.median(ratios),
                               "speedup_min": min(ratios), "speedup_max": max(ratios),
                               "kernel": systems[N].bond_kernel,
                               "max_creep_split": systems[N].max_creep_split,
                               "final_creep_interval": systems[N].creep_interval,
                               "difference_to_interval_1": _difference(_state(systems[N]), ref)}
        print(f"n={n} seed={seed} thr={threads} creep_interval={N!s:>4}: {rate:.3e} particle-steps/s, x{statistics.median(ratios):.3f} "
              f"({min(ratios):.2f}-{max(ratios):.2f}) vs 1; normal stress differs by "
              f"{out['intervals'][N]['difference_to_interval_1']['normal_stress']:.1e} of the largest "
              f"({out['intervals'][N]['difference_to_interval_1']['breaks_moved']} of "
              f"{out['intervals'][N]['difference_to_interval_1']['breaks']} breaks moved); (N - 1) x "
              f"{systems[N].max_creep_split:.2e}, ended at N = {systems[N].creep_interval}", flush=True)
    print(f"  round-off sensitivity (dt x (1 + 1e-13)): normal stress {out['round_off_sensitivity']['normal_stress']:.1e} "
          f"({out['round_off_sensitivity']['breaks_moved']} of {out['round_off_sensitivity']['breaks']} breaks moved)")
    print(f"  strength sensitivity (tensile strength x (1 + 1e-4)): normal stress "
          f"{out['strength_sensitivity']['normal_stress']:.1e} ({out['strength_sensitivity']['breaks_moved']} of "
          f"{out['strength_sensitivity']['breaks']} breaks moved)")
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", type=int, nargs="+", default=[5000, 20000])
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--intervals", type=common.creep_interval_arg, nargs="+", default=[1, 2, 4, 8, 16, "auto"])
    ap.add_argument("--chunks", type=int, default=15)
    ap.add_argument("--chunk-steps", type=int, default=200)
    ap.add_argument("--warmup", type=int, default=200)
    ap.add_argument("--seeds", type=int, nargs="+", default=[1],
                    help="packing seeds (1: run.py's packing; others are written to work/seed_<seed>/)")
    ap.add_argument("--no-fracture", action="store_true",
                    help="bonds do not break: the stresses then differ by the method's error alone")
    ap.add_argument("--cell", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--out", default=os.path.join(HERE, "..", "results", "creep_interval.json"))
    args = ap.parse_args()
    if args.intervals[0] != 1:
        args.intervals = [1] + [N for N in args.intervals if N != 1]
    if args.cell:  # one (grains, threads) cell, in a process of its own (see below)
        print(json.dumps(measure(args.sizes[0], args.threads[0], args.intervals, args.chunks, args.chunk_steps,
                                 args.warmup, fracture=not args.no_fracture, seed=args.seeds[0])))
        return
    # each cell in its own process, with OMP_NUM_THREADS set: two OpenMP teams of different sizes
    # in one process disturb each other's timing
    results = []
    for n in args.sizes:
        for seed in args.seeds:
            for t in args.threads:
                env = dict(os.environ, OMP_NUM_THREADS=str(t))
                cmd = [sys.executable, os.path.abspath(__file__), "--cell", "--sizes", str(n), "--threads", str(t),
                       "--intervals", *map(str, args.intervals), "--chunks", str(args.chunks),
                       "--chunk-steps", str(args.chunk_steps), "--warmup", str(args.warmup), "--seeds", str(seed)]
                cmd += ["--no-fracture"] if args.no_fracture else []
                out = subprocess.run(cmd, env=env, capture_output=True, text=True, check=True).stdout.strip().splitlines()
                print("\n".join(out[:-1]), flush=True)
                results.append(json.loads(out[-1]))
    doc = {"benchmark": "creep_interval", "written": time.strftime("%Y-%m-%dT%H:%M:%S"),
           "cpu": common.cpu_model(), "cpus": os.cpu_count(), "scene": "bonded peer scene (benchmarks/peers/README.md), Hertz contacts, -10 C, dt 4e-7 s",
           "results": results}
    with open(args.out, "w") as f:
        json.dump(doc, f, indent=1)
    print(f"wrote {os.path.relpath(args.out)}")


if __name__ == "__main__":
    main()
