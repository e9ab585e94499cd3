"""A/B timing of the peer scene between snowdem builds, in one run (issue 8).

    python benchmarks/peers/ab.py --build base=/path/to/stage-a --build new=/path/to/stage-b \
        [--sizes 5000] [--threads 1] [--repeats 5] [--steps 1000] [--scene bonded]

Each --build NAME=DIR (NAME=DIR:N: run it with creep_interval N, N a number or auto) is a directory that holds an importable ``snowdem`` package (put first
on PYTHONPATH; "installed" means the snowdem the interpreter finds by itself). The builds run
one after another, interleaved repeat by repeat, each in its own process with
OMP_NUM_THREADS set, so that the ratios come from the same minutes of a noisy shared machine.
Prints particle-steps/s per run, the per-repeat ratio of every build to the first one, the
load average, and whether the final states (positions, velocities, bond strains) of the builds
are bit-identical or how far apart they are. Measures only; asserts nothing.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))

CHILD = r"""
import json, sys, time
sys.path.insert(0, {here!r})
import numpy as np
import snowdem_run
cfg = json.loads(sys.argv[1])
system = snowdem_run.warmed_up(cfg)
t0 = time.perf_counter()
system.run(cfg["steps"])
loop = time.perf_counter() - t0
b = system.bond_arrays() if cfg["bonded"] else {{}}
state = {{"pos": np.asarray(system.positions), "vel": np.asarray(system.velocities),
         "angvel": np.asarray(system.angular_velocities)}}
for k in ("normal_stress", "shear_stress", "torsion_stress", "bending_stress", "radius"):
    if k in b:
        state[k] = np.asarray(b[k])
np.savez(cfg["state_out"], **state)
print(json.dumps({{"loop": loop, "file": __import__("snowdem").__file__,
                  "intact": int(system.bond_counts()["intact"]) if cfg["bonded"] else 0}}))
"""


def run_one(build_dir, scene_file, bonded, threads, warmup, steps, state_out, creep_interval=1):
    env = dict(os.environ)
    env["OMP_NUM_THREADS"] = str(threads)
    env.setdefault("OMP_WAIT_POLICY", "PASSIVE")
    flags = []
    if build_dir != "installed":
        # -S: no .pth files, so an editable install's import hook cannot shadow the build under
        # test; the site-packages directories are then put on the path by hand, after it
        import site
        flags = ["-S"]
        env["PYTHONPATH"] = os.pathsep.join([build_dir] + site.getsitepackages() +
                                            [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p])
    cfg = dict(scene_file=scene_file, bonded=bonded, threads=threads, warmup=warmup, steps=steps,
               state_out=state_out, creep_interval=creep_interval)
    out = subprocess.run([sys.executable, *flags, "-c", CHILD.format(here=HERE), json.dumps(cfg)], env=env,
                         capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def compare_states(a, b):
    import numpy as np
    A, B = np.load(a), np.load(b)
    worst = 0.0
    identical = True
    for k in A.files:
        x, y = A[k], B[k]
        if x.tobytes() != y.tobytes():
            identical = False
        scale = max(np.max(np.abs(x)), 1e-300)
        worst = max(worst, float(np.max(np.abs(x - y)) / scale))
    return identical, worst


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", action="append", required=True,
                    help="NAME=DIR (or NAME=installed); NAME=DIR:N runs that build with creep_interval N (a number or auto)")
    ap.add_argument("--sizes", type=int, nargs="+", default=[5000])
    ap.add_argument("--threads", type=int, nargs="+", default=[1])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--warmup", type=int, default=200)
    ap.add_argument("--scene", choices=["bonded", "unbonded"], default="bonded")
    ap.add_argument("--out", help="JSON file for the raw results")
    args = ap.parse_args()
    builds, intervals = [], {}
    for spec in args.build:
        name, d = spec.split("=", 1)
        head, sep, tail = d.rpartition(":")
        if sep and (tail.isdigit() or tail == "auto"):  # NAME=DIR:N -- with multi-rate creep (creep_interval N)
            d, intervals[name] = head, int(tail) if tail.isdigit() else tail
        else:
            intervals[name] = 1
        builds.append((name, d))
    bonded = args.scene == "bonded"
    results = []
    tmp = tempfile.mkdtemp(prefix="snowdem-ab-")
    for n in args.sizes:
        scene_file = os.path.join(HERE, "work", f"scene_{n}.json")
        if not os.path.exists(scene_file):
            sys.exit(f"{scene_file} missing: run benchmarks/peers/run.py once (it writes the packings)")
        for t in args.threads:
            rates = {name: [] for name, _ in builds}
            for r in range(args.repeats):
                for name, d in builds:
                    load = os.getloadavg()[0]
                    st = os.path.join(tmp, f"{name}_{n}_{t}.npz")
                    res = run_one(d, scene_file, bonded, t, args.warmup, args.steps, st, intervals[name])
                    rate = n * args.steps / res["loop"]
                    rates[name].append(rate)
                    results.append(dict(build=name, creep_interval=intervals[name], grains=n, threads=t, repeat=r,
                                        rate=rate, load=load,
                                        file=res["file"], intact=res["intact"]))
                    print(f"n={n} thr={t} rep={r} {name:>10s}: {rate:.3e} particle-steps/s "
                          f"(load {load:.2f}, intact {res['intact']}, {res['file']})", flush=True)
            ref = builds[0][0]
            for name, _ in builds:
                ratios = [a / b for a, b in zip(rates[name], rates[ref])]
                print(f"  n={n} thr={t} {name}: median {statistics.median(rates[name]):.3e}, "
                      f"ratio to {ref} median {statistics.median(ratios):.3f} "
                      f"(min {min(ratios):.3f} max {max(ratios):.3f})")
            for name, _ in builds[1:]:
                same, worst = compare_states(os.path.join(tmp, f"{ref}_{n}_{t}.npz"),
                                             os.path.join(tmp, f"{name}_{n}_{t}.npz"))
                print(f"  final state {name} vs {ref}: " +
                      ("bit-identical" if same else f"differs, max |diff| / max |value| = {worst:.2e}"))
    if args.out:
        with open(args.out, "w") as f:
            json.dump(results, f, indent=1)


if __name__ == "__main__":
    main()
