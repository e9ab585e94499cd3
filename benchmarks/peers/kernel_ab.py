"""In-process A/B timing of bond kernels on the bonded peer scene (issue 8).

    python benchmarks/peers/kernel_ab.py [--kernels avx512 avx2 sse2 scalar] [--sizes 5000 20000]
        [--rounds 30] [--chunk 150] [--creep-interval 1] [--physics all|bond] [--out results/kernel_ab.json]

One System per kernel (SNOWDEM_BOND_KERNEL is read when a System is built), all in one process
and one thread, from the same packing; then `rounds` rounds of `chunk` steps, each round running
every System once, in an order reversed every other round. The ratios of one round come from the
same second of a noisy shared host, which separate processes (ab.py) minutes apart do not give:
on 2026-12-15 ab.py's repeats spread 0.69-1.36, these rounds' quartiles 5-15 % apart.
A kernel that is not built or not supported by the CPU falls back to the next one (the System
reports which it runs; the row says so).

For a variant kernel, build it beside the shipped one under another name (a scratch copy of the
tree: a bond_simd_avx512x.cpp that includes the variant .inc and defines SNOWDEM_SIMD_NAME
bond_kernel_avx512x, its declaration in bond_simd.hpp, a line in choose_bond_kernel, the file in
CMakeLists' AVX-512 list) and name it here; run the shipped kernel twice (e.g. `--kernels avx512
avx512`) to see the method's own bias and noise. Prints and writes per-kernel rates and
per-round ratios to the first kernel, and whether each final state is bit-identical to the
first kernel's. Measures only; asserts nothing.
"""
import argparse
import os
import statistics
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

import common  # noqa: E402
import in_process  # noqa: E402
import snowdem_run  # noqa: E402


def measure(n, kernels, rounds, chunk, creep_interval, physics, workdir):
    scene = common.make_packing(n, 1, workdir)
    systems = []
    for k in kernels:
        os.environ["SNOWDEM_BOND_KERNEL"] = k
        s = snowdem_run.build(scene, True, 1, creep_interval=creep_interval, physics=physics)
        s.run(200)  # warm-up, as in run.py
        systems.append(s)
    os.environ.pop("SNOWDEM_BOND_KERNEL", None)
    times = in_process.alternate(systems, rounds, chunk)
    ref = systems[0]
    rows = []
    for i, k in enumerate(kernels):
        ratio = [a / b for a, b in zip(times[0], times[i])]  # > 1: faster than the first kernel
        same = all(np.array_equal(np.asarray(getattr(ref, f)), np.asarray(getattr(systems[i], f)))
                   for f in ("positions", "velocities", "angular_velocities"))
        rows.append({"kernel": k, "ran": systems[i].bond_kernel, "grains": n,
                     "particle_steps_per_s": n * chunk / statistics.median(times[i]),
                     **in_process.ratio_summary(ratio, "speed_vs_first"),
                     "bit_identical_to_first": bool(same)})
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--kernels", nargs="+", default=["avx512", "avx2", "sse2", "scalar"])
    ap.add_argument("--sizes", nargs="+", type=int, default=[5000, 20000])
    ap.add_argument("--rounds", type=int, default=30)
    ap.add_argument("--chunk", type=int, default=150)
    ap.add_argument("--creep-interval", type=common.creep_interval_arg, default=1)
    ap.add_argument("--physics", choices=sorted(snowdem_run.PHYSICS_SETS), default="all",
                    help="the bond laws switched on (snowdem_run.PHYSICS_SETS)")
    ap.add_argument("--workdir", default=os.path.join(HERE, "work"))
    ap.add_argument("--out", default=os.path.join(HERE, "..", "results", "kernel_ab.json"))
    args = ap.parse_args()
    if len(args.kernels) < 2:
        ap.error(f"--kernels = {args.kernels}: give at least two kernels to compare")
    if args.rounds < 3 or args.chunk < 1:
        ap.error(f"--rounds = {args.rounds}, --chunk = {args.chunk}: rounds must be >= 3 and chunk >= 1")
    os.makedirs(args.workdir, exist_ok=True)
    rows = []
    for n in args.sizes:
        for row in measure(n, args.kernels, args.rounds, args.chunk, args.creep_interval, args.physics,
                           args.workdir):
            rows.append(row)
            print(f"n={n:6d} {row['kernel']:>8s} (ran {row['ran']:>8s}) {row['particle_steps_per_s']:.3e} "
                  f"particle-steps/s, x{row['speed_vs_first_median']:.3f} of {args.kernels[0]} "
                  f"(quartiles {row['speed_vs_first_q25']:.3f}-{row['speed_vs_first_q75']:.3f}), "
                  f"bit-identical {row['bit_identical_to_first']}", flush=True)
    in_process.write_results(args.out, rows, rounds=args.rounds, chunk=args.chunk, creep_interval=args.creep_interval,
                             physics=args.physics, threads=1)


if __name__ == "__main__":
    main()
