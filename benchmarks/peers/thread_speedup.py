"""Two threads against one on the peer scene, in one process (issue 8's target: >= 1.8x).

    python benchmarks/peers/thread_speedup.py [--scenes unbonded bonded] [--sizes 5000 20000]
        [--rounds 30] [--chunk 300] [--out results/thread_speedup.json]

One System with one thread and one with two, built from the same packing, run in alternating
chunks (the order reversed every other round), so that each round's ratio comes from the same
seconds of the host; the two Systems follow the same states (bit-identical for any thread count,
checked at the end), so the ratio is not biased by a scene that grows costlier as it settles, as
separate runs over a wall time were (benchmarks/README.md, session 23). Beside it,
`host_capacity.py` says what two processes get from the host at the same time. Prints and writes
per-size rates, the median speed-up with its quartiles, min and max. Measures only; asserts nothing.
"""
import argparse
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

import common  # noqa: E402
import in_process  # noqa: E402
import snowdem._core  # noqa: E402
import snowdem_run  # noqa: E402

STATE = ("positions", "velocities", "angular_velocities")


def measure(scene_kind, n, rounds, chunk, workdir):
    scene = common.make_packing(n, 1, workdir)
    bonded = scene_kind == "bonded"
    systems = []
    for threads in (1, 2):
        s = snowdem_run.build(scene, bonded, threads)
        s.run(200)  # warm-up, as in run.py
        systems.append(s)
    times = in_process.alternate(systems, rounds, chunk)
    speedup = [a / b for a, b in zip(times[0], times[1])]
    same = all(np.array_equal(np.asarray(getattr(systems[0], f)), np.asarray(getattr(systems[1], f))) for f in STATE)
    return {"scene": scene_kind, "grains": n, "threads_run": [s.threads for s in systems],
            "particle_steps_per_s": [n * chunk * rounds / sum(t) for t in times],
            **in_process.ratio_summary(speedup, "speedup"), "speedups": speedup,
            "same_states": bool(same)}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scenes", nargs="+", choices=["unbonded", "bonded"], default=["unbonded", "bonded"])
    ap.add_argument("--sizes", nargs="+", type=int, default=[5000, 20000])
    ap.add_argument("--rounds", type=int, default=30)
    ap.add_argument("--chunk", type=int, default=300)
    ap.add_argument("--workdir", default=os.path.join(HERE, "work"))
    ap.add_argument("--out", default=os.path.join(HERE, "..", "results", "thread_speedup.json"))
    args = ap.parse_args()
    if args.rounds < 3 or args.chunk < 1:
        ap.error(f"--rounds = {args.rounds}, --chunk = {args.chunk}: rounds must be >= 3 and chunk >= 1")
    if snowdem._core.max_threads() < 2:
        ap.error(f"max_threads() = {snowdem._core.max_threads()}: two threads are needed (OMP_NUM_THREADS >= 2)")
    os.makedirs(args.workdir, exist_ok=True)
    rows = []
    for kind in args.scenes:
        for n in args.sizes:
            row = measure(kind, n, args.rounds, args.chunk, args.workdir)
            rows.append(row)
            print(f"{kind:8s} {n:6d}: 1 thread {row['particle_steps_per_s'][0]:.3e}, 2 threads "
                  f"{row['particle_steps_per_s'][1]:.3e} particle-steps/s; speed-up x{row['speedup_median']:.3f} "
                  f"(quartiles {row['speedup_q25']:.3f}-{row['speedup_q75']:.3f}, min {row['speedup_min']:.3f}, "
                  f"max {row['speedup_max']:.3f}); same states {row['same_states']}", flush=True)
    in_process.write_results(args.out, rows, rounds=args.rounds, chunk=args.chunk)


if __name__ == "__main__":
    main()
