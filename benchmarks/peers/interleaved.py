"""snowdem against LAMMPS in alternating time slices on one core, so that both see the same host
(issue 8).

    python benchmarks/peers/interleaved.py [--sizes 5000 20000] [--scene bonded] [--slices 20]
        [--slice-seconds 1.0] [--physics all|bond] [--cpu 0] [--out results/interleaved.json]
        [--md results/interleaved.md]

On this project's shared 2-vCPU host the speed of one and the same binary moves by up to 1.8x
within minutes, so two codes timed one after the other (run.py) can land in different phases of
the host: run.py's per-repeat ratios of snowdem to LAMMPS spread over 0.7-1.9. Here both codes
live as two processes pinned to the same core; each builds the scene and warms up, then they take
turns: a slice of snowdem's steps, a slice of LAMMPS' steps, and so on (the order swapped every
pair), each slice about `--slice-seconds` long. The waiting process sleeps (it polls a file every
millisecond). A slice pair is two measurements less than a few seconds apart, so the host's
slow phases hit both; the ratio is taken slice pair by slice pair.

Timed: snowdem's `System.run(steps)` (perf_counter around it); LAMMPS' "Loop time" of each
`run N pre no post no` (its setup skipped after the first run, so that nothing but the steps is
timed, as for snowdem). The scene, time step, laws and warm-up are run.py's (common.py,
lammps_scene.py); LAMMPS runs with 1 MPI rank. Asserts nothing; writes JSON and a markdown table.
"""
import argparse
import datetime
import json
import os
import shutil
import statistics
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import common  # noqa: E402
import lammps_scene  # noqa: E402
import snowdem_run  # noqa: E402

RESULTS = os.path.join(os.path.dirname(HERE), "results")

# The turn protocol, shared by both codes: before slice i a code writes <code>.ready.<i> and waits
# for <code>.go.<i>; after its last slice it writes <code>.ready.end.
TURN = r"""
import os, sys, time
d, code, i = sys.argv[1], sys.argv[2], sys.argv[3]
open(os.path.join(d, f"{code}.ready.{i}"), "w").close()
if i != "end":
    go = os.path.join(d, f"{code}.go.{i}")
    while not os.path.exists(go):
        time.sleep(0.001)
"""

SNOWDEM_CHILD = r"""
import json, os, subprocess, sys, time
sys.path.insert(0, {here!r})
import snowdem_run
cfg = json.loads(sys.argv[1])
with open(cfg["scene_file"]) as f:
    sc = json.load(f)
system = snowdem_run.build(sc, cfg["bonded"], 1, physics=cfg["physics"])
system.run(cfg["warmup"])
times = []
for i in range(cfg["slices"]):
    subprocess.run([sys.executable, cfg["turn"], cfg["dir"], "snowdem", str(i)], check=True)
    t0 = time.perf_counter()
    system.run(cfg["steps"])
    times.append(time.perf_counter() - t0)
subprocess.run([sys.executable, cfg["turn"], cfg["dir"], "snowdem", "end"], check=True)
with open(cfg["out"], "w") as f:
    json.dump({{"slice_seconds": times, "steps": cfg["steps"]}}, f)
"""


def lammps_input(sc, bonded, workdir, warmup, steps, slices, turn, turn_dir):
    """run.py's LAMMPS input with its timed run replaced by `slices` runs of `steps`, each after a turn."""
    inp, _ = lammps_scene.write_lammps(sc, bonded, workdir, warmup, steps)
    with open(inp) as f:
        lines = f.read().splitlines()
    k = lines.index(f"run {steps}")
    py = sys.executable
    loop = [f"variable slice loop {slices}",
            "label next_slice",
            "variable turn equal v_slice-1",
            f"shell {py} {turn} {turn_dir} lammps ${{turn}}",
            f"run {steps} pre no post no",
            "next slice",
            "jump SELF next_slice",
            f"shell {py} {turn} {turn_dir} lammps end"]
    lines = lines[:k] + loop + [l for l in lines[k + 1:] if not l.startswith("write_dump")]
    out = inp.replace(".in", "_slices.in")
    with open(out, "w") as f:
        f.write("\n".join(lines) + "\n")
    return out


def wait_for(path, proc, timeout):
    t0 = time.time()
    while not os.path.exists(path):
        if proc.poll() is not None:
            raise RuntimeError(f"{proc.args[0]} exited ({proc.returncode}) before {os.path.basename(path)}")
        if time.time() - t0 > timeout:
            raise RuntimeError(f"timed out waiting for {path}")
        time.sleep(0.001)


def measure(sc, bonded, args, workdir):
    """Per-slice particle-steps/s of snowdem and LAMMPS, slices alternating on one core."""
    n = sc["grains"]
    steps = max(50, int(round(args.slice_seconds * args.rate_guess / n / 50)) * 50)
    turn_dir = os.path.join(workdir, f"turns_{n}")
    shutil.rmtree(turn_dir, ignore_errors=True)
    os.makedirs(turn_dir)
    turn = os.path.join(turn_dir, "turn.py")
    with open(turn, "w") as f:
        f.write(TURN)
    pin = ["taskset", "-c", str(args.cpu)] if shutil.which("taskset") else []
    env = dict(os.environ, OMP_NUM_THREADS="1")
    scene_file = os.path.join(workdir, f"scene_{n}.json")
    with open(scene_file, "w") as f:
        json.dump(sc, f)
    cfg = {"scene_file": scene_file, "bonded": bonded, "warmup": args.warmup, "steps": steps,
           "physics": args.physics, "slices": args.slices, "turn": turn, "dir": turn_dir, "out": os.path.join(turn_dir, "snowdem.json")}
    inp = lammps_input(sc, bonded, workdir, args.warmup, steps, args.slices, turn, turn_dir)
    lammps_log = os.path.join(turn_dir, "lammps.log")
    with open(os.path.join(turn_dir, "snowdem.log"), "w") as slog, open(lammps_log, "w") as llog:
        procs = {"snowdem": subprocess.Popen(pin + [sys.executable, "-c", SNOWDEM_CHILD.format(here=HERE),
                                                    json.dumps(cfg)], env=env, stdout=slog, stderr=subprocess.STDOUT),
                 "lammps": subprocess.Popen(pin + ["lmp", "-in", inp, "-log", "none"], env=env, cwd=workdir,
                                            stdout=llog, stderr=subprocess.STDOUT)}
        try:
            for i in range(args.slices):
                order = ("snowdem", "lammps") if i % 2 == 0 else ("lammps", "snowdem")
                for code in order:  # the code waits at slice i; let it run, wait until it waits again
                    wait_for(os.path.join(turn_dir, f"{code}.ready.{i}"), procs[code], args.timeout)
                    open(os.path.join(turn_dir, f"{code}.go.{i}"), "w").close()
                    nxt = f"{code}.ready.{i + 1}" if i + 1 < args.slices else f"{code}.ready.end"
                    wait_for(os.path.join(turn_dir, nxt), procs[code], args.timeout)
            for code, p in procs.items():
                if p.wait(timeout=args.timeout) != 0:
                    raise RuntimeError(f"{code} exited with {p.returncode}")
        finally:
            for p in procs.values():
                if p.poll() is None:
                    p.kill()
    with open(cfg["out"]) as f:
        s = json.load(f)
    with open(lammps_log) as f:
        loops = lammps_scene._LOOP.findall(f.read())
    lam = [float(t) for t, _, st, _ in loops if int(st) == steps][-args.slices:]
    if len(lam) != args.slices:
        raise RuntimeError(f"LAMMPS log has {len(lam)} timed slices of {steps} steps, expected {args.slices}")
    snow = s["slice_seconds"]
    rate_s = [n * steps / t for t in snow]
    rate_l = [n * steps / t for t in lam]
    ratios = [a / b for a, b in zip(rate_s, rate_l)]
    return {"grains": n, "bonded": bonded, "steps_per_slice": steps, "slices": args.slices,
            "snowdem_rates": rate_s, "lammps_rates": rate_l, "ratios": ratios}


def quartiles(x):
    q = statistics.quantiles(x, n=4) if len(x) >= 2 else [x[0]] * 3
    return q[0], statistics.median(x), q[2]


def markdown(results, meta):
    L = ["# snowdem and LAMMPS in alternating slices on one core", "",
         f"Written by `python benchmarks/peers/interleaved.py` on {meta['time']} ({meta['cpu']}, "
         + (f"both processes pinned to cpu {meta['cpu_index']}" if meta["cpu_index"] is not None
            else "not pinned (no taskset)")
         + f"; 1-min load average {meta['load_average_at_start']:.1f} "
         f"at start). Scene of run.py (common.py); snowdem with "
         + ("the full ice bond (every bond law of the package)" if meta.get("physics", "all") == "all" else
            "the bond of issue 8 (normal, shear, torsion, bending, fracture; no neck growth or pressure melting)")
         + " and creep every step, "
         "LAMMPS with harmonic bonds (lammps_scene.py), 1 MPI rank; slices of about "
         f"{meta['slice_seconds']:g} s, alternating, the order swapped every pair.", "",
         "Particle-steps/s: median (quartiles) over the slices; ratio: snowdem / LAMMPS slice pair by slice pair.", "",
         "| scene | grains | steps/slice | slices | snowdem | LAMMPS | snowdem / LAMMPS | pairs >= 1 |",
         "|---|---|---|---|---|---|---|---|"]
    for r in results:
        a, b, c = (quartiles(r[k]) for k in ("snowdem_rates", "lammps_rates", "ratios"))
        above = sum(x >= 1.0 for x in r["ratios"])
        L.append(f"| {'bonded' if r['bonded'] else 'unbonded'} | {r['grains']} | {r['steps_per_slice']} | "
                 f"{r['slices']} | {a[1]:.2e} ({a[0]:.2e}-{a[2]:.2e}) | {b[1]:.2e} ({b[0]:.2e}-{b[2]:.2e}) | "
                 f"**{c[1]:.3f}** ({c[0]:.3f}-{c[2]:.3f}; min {min(r['ratios']):.3f}, max {max(r['ratios']):.3f}) | "
                 f"{above} of {len(r['ratios'])} |")
    return "\n".join(L) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", type=int, nargs="+", default=[5000, 20000])
    ap.add_argument("--scene", choices=["bonded", "unbonded"], default="bonded")
    ap.add_argument("--slices", type=int, default=20, help="slices of each code")
    ap.add_argument("--slice-seconds", type=float, default=1.0)
    ap.add_argument("--rate-guess", type=float, default=4e6, help="particle-steps/s, to size the slices")
    ap.add_argument("--warmup", type=int, default=200)
    ap.add_argument("--physics", choices=sorted(snowdem_run.PHYSICS_SETS), default="all",
                    help="snowdem's bond laws (snowdem_run.PHYSICS_SETS): all of them, or the bond issue 8 names")
    ap.add_argument("--cpu", type=int, default=0, help="the core both processes are pinned to")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--timeout", type=float, default=600)
    ap.add_argument("--workdir", default=os.path.join(HERE, "work"))
    ap.add_argument("--out", default=os.path.join(RESULTS, "interleaved.json"))
    ap.add_argument("--md", default=os.path.join(RESULTS, "interleaved.md"))
    args = ap.parse_args()
    if shutil.which("lmp") is None:
        sys.exit("lmp not found: apt-get install lammps (or run benchmarks/peers/run.py once, which installs it)")
    os.makedirs(args.workdir, exist_ok=True)
    meta = {"benchmark": "interleaved", "time": datetime.datetime.now().isoformat(timespec="seconds"),
            "cpu": common.cpu_model(), "cpu_index": args.cpu if shutil.which("taskset") else None,
            "load_average_at_start": os.getloadavg()[0],
            "slice_seconds": args.slice_seconds, "warmup": args.warmup, "seed": args.seed, "physics": args.physics}
    results = []
    for n in args.sizes:
        sc = common.make_packing(n, args.seed, args.workdir)
        r = measure(sc, args.scene == "bonded", args, args.workdir)
        results.append(r)
        q = quartiles(r["ratios"])
        print(f"{args.scene} {n}: snowdem {statistics.median(r['snowdem_rates']):.3e}, LAMMPS "
              f"{statistics.median(r['lammps_rates']):.3e} particle-steps/s; snowdem / LAMMPS {q[1]:.3f} "
              f"({q[0]:.3f}-{q[2]:.3f}) over {len(r['ratios'])} slice pairs", flush=True)
        with open(args.out, "w") as f:
            json.dump({**meta, "results": results}, f, indent=1)
        with open(args.md, "w") as f:
            f.write(markdown(results, meta))
    print(f"written {args.out} and {args.md}")


if __name__ == "__main__":
    main()
