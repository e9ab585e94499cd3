"""What two threads can give on this host, measured beside what snowdem's two threads give (issue 8).

    python benchmarks/peers/host_capacity.py [--sizes 5000 20000] [--scenes bonded unbonded]
        [--repeats 3] [--seconds 4] [--creep-interval 8] [--out results/host_capacity.json]
        [--md results/host_capacity.md]

On a shared 2-vCPU machine the second core is not a second copy of the first: two programs
that share nothing may each run slower than one alone (a shared cache and memory path, or a
host that places both vCPUs where they compete). The speed-up of a 2-thread run can only be
read against that. For each (scene, grains), repeat by repeat and in this order, this runs the
peer scene (benchmarks/peers/common.py, the snowdem the interpreter imports):

- solo: one 1-thread process;
- pair: two 1-thread processes at once (each builds its System and warms up, then both step
  for the same wall time from the same signal), whose rates add up to what the host gives two
  independent programs;
- threads2: one 2-thread process, over the same steps as the solo run (not the same wall time:
  the unbonded scene grows costlier as it settles under gravity and the plate -- 160 to 340 us a
  step over its first 40,000 steps on one thread -- so a faster run timed as long reaches costlier
  states, and its speed-up read low by about a tenth).

It reports, per repeat and as medians: speed-up = threads2 / solo; host capacity = pair / solo
(what two cores give two programs that share nothing); and share = threads2 / pair (the part of
that capacity the OpenMP run reaches). Writes JSON and a markdown table; asserts nothing.
"""
import argparse
import datetime
import json
import os
import statistics
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import common  # noqa: E402

RESULTS = os.path.join(os.path.dirname(HERE), "results")

# one timed run of the peer scene; prints "ready" after setup and warm-up, starts when a line
# arrives on stdin and steps (in chunks) for a fixed wall time, so that the runs of a pair overlap
# over their whole timed part; prints the steps done and the time they took as JSON
CHILD = r"""
import json, sys, time
sys.path.insert(0, {here!r})
import snowdem_run
cfg = json.loads(sys.argv[1])
system = snowdem_run.warmed_up(cfg)
print("ready", flush=True)
sys.stdin.readline()
t0 = time.perf_counter()
steps = 0
if cfg.get("steps"):  # a given number of steps
    while steps < cfg["steps"]:
        k = min(cfg["chunk"], cfg["steps"] - steps)
        system.run(k)
        steps += k
else:  # a given wall time
    while time.perf_counter() - t0 < cfg["seconds"]:
        system.run(cfg["chunk"])
        steps += cfg["chunk"]
print(json.dumps({{"steps": steps, "loop": time.perf_counter() - t0}}), flush=True)
"""


def run_together(cfgs):
    """Start one child per config, wait until all are ready, start them together; their rates and
    steps."""
    procs = []
    for cfg in cfgs:
        env = dict(os.environ, OMP_NUM_THREADS=str(cfg["threads"]))
        procs.append(subprocess.Popen([sys.executable, "-c", CHILD.format(here=HERE), json.dumps(cfg)], env=env,
                                      stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True))
    for p in procs:
        line = p.stdout.readline()
        if line.strip() != "ready":
            raise RuntimeError(f"child did not get ready: {line!r}")
    for p in procs:
        p.stdin.write("go\n")
        p.stdin.flush()
    rates, steps = [], []
    for p, cfg in zip(procs, cfgs):
        out, _ = p.communicate()
        if p.returncode != 0:
            raise RuntimeError(f"child failed (exit {p.returncode})")
        res = json.loads(out.strip().splitlines()[-1])
        rates.append(cfg["grains"] * res["steps"] / res["loop"])
        steps.append(res["steps"])
    return rates, steps


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", type=int, nargs="+", default=[5000, 20000])
    ap.add_argument("--scenes", nargs="+", choices=["bonded", "unbonded"], default=["bonded", "unbonded"])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--seconds", type=float, default=4.0, help="wall time of each timed run")
    ap.add_argument("--chunk", type=int, default=100, help="steps between looks at the clock")
    ap.add_argument("--warmup", type=int, default=200)
    ap.add_argument("--creep-interval", type=common.creep_interval_arg, default=8,
                    help="creep_interval of the bonded scene (a number of steps or auto)")
    ap.add_argument("--out", default=os.path.join(RESULTS, "host_capacity.json"))
    ap.add_argument("--md", default=os.path.join(RESULTS, "host_capacity.md"))
    args = ap.parse_args()

    started = datetime.datetime.now().isoformat(timespec="seconds")
    rows = []
    for scene in args.scenes:
        for n in args.sizes:
            common.make_packing(n, 1, os.path.join(HERE, "work"))  # writes scene_<n>.json if missing
            base = dict(scene_file=os.path.join(HERE, "work", f"scene_{n}.json"), bonded=scene == "bonded",
                        warmup=args.warmup, seconds=args.seconds, chunk=args.chunk, grains=n,
                        creep_interval=args.creep_interval if scene == "bonded" else 1)
            for r in range(args.repeats):
                load = os.getloadavg()[0]
                (solo,), (solo_steps,) = run_together([dict(base, threads=1)])
                pair, _ = run_together([dict(base, threads=1), dict(base, threads=1)])
                (threads2,), _ = run_together([dict(base, threads=2, steps=solo_steps)])
                row = dict(scene=scene, grains=n, repeat=r, load=load, steps=solo_steps, solo=solo, pair=pair,
                           threads2=threads2,
                           speedup=threads2 / solo, capacity=sum(pair) / solo, share=threads2 / sum(pair))
                rows.append(row)
                print(f"{scene:>8s} {n:6d} rep {r}: solo {solo:.3e}, pair {pair[0]:.3e} + {pair[1]:.3e}, "
                      f"2 threads {threads2:.3e}: speed-up {row['speedup']:.2f}, host capacity "
                      f"{row['capacity']:.2f}, share {row['share']:.2f} (load {load:.2f})", flush=True)
    import snowdem
    meta = dict(started=started, cpu=common.cpu_model(), cpus=os.cpu_count(), seconds=args.seconds, warmup=args.warmup,
                creep_interval=args.creep_interval, snowdem=snowdem.__version__, build=snowdem.build_info)
    with open(args.out, "w") as f:
        json.dump(dict(meta=meta, rows=rows), f, indent=1)
    lines = [
        "# What two threads can give on this host, beside snowdem's two threads",
        "",
        f"Written by `python benchmarks/peers/host_capacity.py` on {started} ({meta['cpu']}, "
        f"{meta['cpus']} cpus; solo and pair runs timed over {args.seconds:g} s after {args.warmup} steps, the 2-thread "
        f"run over the solo run's steps; bonded scene with "
        f"creep_interval {args.creep_interval}). Particle-steps/s of the peer scene; medians of "
        f"{args.repeats} repeats (min-max). solo: one 1-thread process; pair: two 1-thread processes "
        "timed together (sum of both); 2 threads: one 2-thread process. Host capacity = pair / solo, "
        "speed-up = 2 threads / solo, share = 2 threads / pair.",
        "",
        "| scene | grains | solo | pair (sum) | 2 threads | speed-up | host capacity | share |",
        "|---|---|---|---|---|---|---|---|",
    ]

    def med(values, fmt):
        return f"{fmt.format(statistics.median(values))} ({fmt.format(min(values))}-{fmt.format(max(values))})"

    for scene in args.scenes:
        for n in args.sizes:
            rs = [r for r in rows if r["scene"] == scene and r["grains"] == n]
            lines.append(f"| {scene} | {n} | {med([r['solo'] for r in rs], '{:.2e}')} | "
                         f"{med([sum(r['pair']) for r in rs], '{:.2e}')} | {med([r['threads2'] for r in rs], '{:.2e}')} | "
                         f"{med([r['speedup'] for r in rs], '{:.2f}')} | {med([r['capacity'] for r in rs], '{:.2f}')} | "
                         f"{med([r['share'] for r in rs], '{:.2f}')} |")
    with open(args.md, "w") as f:
        f.write("\n".join(lines) + "\n")
    print(f"written {args.out} and {args.md}")


if __name__ == "__main__":
    main()
