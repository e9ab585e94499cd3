"""Two OpenMP threads of the bonded peer scene under libgomp's wait settings, on a quiet host or
beside CPU-bound processes (issue 8; why snowdem sets GOMP_SPINCOUNT on import).

    python benchmarks/peers/spin_contention.py [--steps 1000] [--repeats 5] [--hogs 0]
        [--grains 20000] [--out results/spin_contention.json]

Each repeat runs every setting once, in its own process (libgomp reads its settings when it is
loaded): 'snowdem' (the package's own default, GOMP_SPINCOUNT=30000), 'gcc' (libgomp's default,
300,000 spins; snowdem's default switched off by setting OMP_WAIT_POLICY to nothing), GOMP_SPINCOUNT
10,000 and 100,000, OMP_WAIT_POLICY=PASSIVE, and one thread (snowdem's default) for comparison.
With --hogs N, N busy-looping processes run beside all of them. Writes the loop times; measures only, asserts nothing.
"""
import argparse
import os
import statistics
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

import common  # noqa: E402

CHILD = r"""
import sys, time
sys.path.insert(0, {here!r})
import common, snowdem_run
sc = common.make_packing({grains}, 1, {work!r})
s = snowdem_run.build(sc, True, {threads})
s.run(50)
t = time.perf_counter()
s.run({steps})
print(time.perf_counter() - t)
"""

# libgomp takes an empty OMP_WAIT_POLICY as unset (with a warning on stderr), and snowdem then leaves
# GOMP_SPINCOUNT alone
SETTINGS = {
    "snowdem": {},
    "gcc": {"OMP_WAIT_POLICY": ""},
    "spin10k": {"GOMP_SPINCOUNT": "10000"},
    "spin100k": {"GOMP_SPINCOUNT": "100000"},
    "passive": {"OMP_WAIT_POLICY": "PASSIVE"},
    "one_thread": {},  # one thread, snowdem's default (THREADS below): what two threads are measured against
}
THREADS = {"one_thread": 1}  # every other setting runs two threads


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--hogs", type=int, default=0)
    ap.add_argument("--grains", type=int, default=20000)
    ap.add_argument("--out", default=os.path.join(HERE, "..", "results", "spin_contention.json"))
    args = ap.parse_args()
    if args.steps < 1 or args.repeats < 1 or args.hogs < 0 or args.grains < 100:
        ap.error(f"--steps {args.steps}, --repeats {args.repeats}, --hogs {args.hogs}, --grains {args.grains}: "
                 "steps and repeats must be >= 1, hogs >= 0, grains >= 100")
    work = os.path.join(HERE, "work")
    os.makedirs(work, exist_ok=True)
    children = {name: CHILD.format(here=HERE, grains=args.grains, work=work, steps=args.steps,
                                   threads=THREADS.get(name, 2)) for name in SETTINGS}
    hogs = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(args.hogs)]
    times = {k: [] for k in SETTINGS}
    try:
        for r in range(args.repeats):
            for name, extra in SETTINGS.items():
                env = {k: v for k, v in os.environ.items() if k not in ("OMP_WAIT_POLICY", "GOMP_SPINCOUNT")}
                env.update(extra, OMP_NUM_THREADS=str(THREADS.get(name, 2)))
                out = subprocess.run([sys.executable, "-c", children[name]], env=env, capture_output=True, text=True,
                                     timeout=1800, check=True)
                times[name].append(float(out.stdout.split()[-1]))
                print(f"repeat {r} {name:9s} {times[name][-1]:.3f} s", flush=True)
    finally:
        for h in hogs:
            h.kill()
    rows = {k: {"seconds": v, "median_s": statistics.median(v),
                "particle_steps_per_s": args.grains * args.steps / statistics.median(v)} for k, v in times.items()}
    for k, row in rows.items():
        print(f"{k:9s} median {row['median_s']:.3f} s ({row['particle_steps_per_s']:.3e} particle-steps/s), "
              f"min {min(row['seconds']):.3f} max {max(row['seconds']):.3f}")
    out = {"written": time.strftime("%Y-%m-%dT%H:%M:%S"), "grains": args.grains, "steps": args.steps,
           "threads": {name: THREADS.get(name, 2) for name in SETTINGS}, "hogs": args.hogs, "load_average": os.getloadavg(), "settings": SETTINGS, "rows": rows}
    common.write_json(args.out, out)


if __name__ == "__main__":
    main()
