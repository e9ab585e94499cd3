"""What broken bonds cost, and what compacting them gives (issue 8, session 21).

    python benchmarks/peers/broken_bonds.py [--sizes 5000 20000] [--break-steps 24000]
        [--rounds 12] [--chunk 0] [--threads 1] [--compression-repeats 0] [--out results/broken_bonds.json]

The bonded peer scene is first compressed for `break-steps` steps without compaction
(environment SNOWDEM_BOND_COMPACTION=off), which breaks about a third of its bonds, and its state
saved. From that state, in one process: a System that never compacts ("off"), one that compacts
at its next neighbour rebuild ("on", the default; cpp/src/bond_order.cpp), the first again
("off, again": the method's own bias and noise), and the scene with all bonds intact ("intact").
Then `rounds` rounds of `chunk` steps, each round running every System once, in an order reversed
every other round; ratios round by round against "off" (> 1: faster), so that the shared host's
slow phases hit all alike. Writes per-System rates, ratios (median, quartiles), bonds broken and
compactions to JSON and a markdown table beside it. With --compression-repeats R, also the time
to solution: the paper's 408 kg/m^3 sample in unconfined compression at 4 1/s to 30 % strain
(-10 C, `threads`), R times with compaction on and R times off, alternated, with wall times and
yield strengths. Measures only; asserts nothing.
"""
import argparse
import os
import statistics
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

import common  # noqa: E402
import snowdem  # noqa: E402
import snowdem_run  # noqa: E402

SYSTEMS = ("off", "on", "off, again", "intact")


def build(scene, threads, compaction, state=None):
    os.environ["SNOWDEM_BOND_COMPACTION"] = compaction  # read when a System is built
    try:
        s = snowdem_run.build(scene, True, threads)
    finally:
        os.environ.pop("SNOWDEM_BOND_COMPACTION", None)
    if state is not None:
        s.load_state(state)
    return s


def measure(n, break_steps, rounds, chunk, threads, workdir):
    scene = common.make_packing(n, 1, workdir)
    t0 = time.perf_counter()
    cracked = build(scene, threads, "off")
    cracked.run(break_steps)
    state = cracked.save_state()
    print(f"n={n}: {break_steps} steps to break bonds in {time.perf_counter() - t0:.0f} s: {cracked.bond_counts()}",
          flush=True)
    systems = [build(scene, threads, "off", state), build(scene, threads, "on", state),
               build(scene, threads, "off", state), build(scene, threads, "on")]
    chunk = chunk or max(50, 1_500_000 // n)  # about 0.3-0.5 s a turn
    for s in systems:
        s.run(200)  # warm-up; "on" compacts at its first rebuild
    times = [[] for _ in systems]
    for r in range(rounds):
        for i in (range(len(systems)) if r % 2 == 0 else reversed(range(len(systems)))):
            t = time.perf_counter()
            systems[i].run(chunk)
            times[i].append(time.perf_counter() - t)
    rows = []
    for label, s, t in zip(SYSTEMS, systems, times):
        ratio = [a / b for a, b in zip(times[0], t)]
        counts = s.bond_counts()
        rows.append({"system": label, "grains": n, "threads": threads, "chunk": chunk,
                     "particle_steps_per_s": n * chunk / statistics.median(t),
                     "speed_vs_off_median": statistics.median(ratio),
                     "speed_vs_off_q25": float(np.percentile(ratio, 25)),
                     "speed_vs_off_q75": float(np.percentile(ratio, 75)),
                     "bonds_intact": counts["intact"], "bonds_broken": counts["broken"],
                     "broken_share": counts["broken"] / max(1, counts["intact"] + counts["broken"]),
                     "compactions": s.bond_compactions, "broken_tail": list(s.broken_tail)})
    return rows


def compression_pairs(repeats, threads):
    """Wall time of one brittle unconfined test with compaction on and off, alternated."""
    sample = snowdem.generate_sample(snowdem.preset("paper_408", seed=1))
    runs = []
    for r in range(repeats):
        for mode in (("on", "off") if r % 2 == 0 else ("off", "on")):
            os.environ["SNOWDEM_BOND_COMPACTION"] = mode
            try:
                res = snowdem.compression_test(sample, strain_rate=4.0, temperature_c=-10.0, final_strain=0.3,
                                               record_every=0.002, threads=threads, progress=False)
            finally:
                os.environ.pop("SNOWDEM_BOND_COMPACTION", None)
            runs.append({"compaction": mode, "wall_time_s": res.wall_time, "steps": int(res.settings["steps"]),
                         "yield_strength_pa": float(res.yield_strength), "load_average": os.getloadavg()[0]})
            print(f"compression test, compaction {mode}: {res.wall_time:.1f} s, {runs[-1]['steps']} steps, "
                  f"yield {res.yield_strength:.6e} Pa", flush=True)
    return {"grains": int(sample.n_grains), "bonds": int(sample.n_bonds), "threads": threads, "runs": runs}


def markdown(out):
    lines = [f"# Broken bonds and their compaction ({out['written']}, {out['threads']} thread(s))", "",
             "| grains | system | bonds broken | compactions | particle-steps/s | x of off (quartiles) |",
             "|---|---|---|---|---|---|"]
    for r in out["rows"]:
        lines.append(f"| {r['grains']} | {r['system']} | {r['broken_share']:.0%} | {r['compactions']} | "
                     f"{r['particle_steps_per_s']:.2e} | {r['speed_vs_off_median']:.3f} "
                     f"({r['speed_vs_off_q25']:.3f}-{r['speed_vs_off_q75']:.3f}) |")
    if out.get("compression"):
        c = out["compression"]
        lines += ["", f"Unconfined test, paper_408 ({c['grains']} grains), 4 1/s to 30 %, -10 C, {c['threads']} thread(s):", "",
                  "| compaction | wall time (s) | steps | yield (Pa) |", "|---|---|---|---|"]
        lines += [f"| {r['compaction']} | {r['wall_time_s']:.1f} | {r['steps']} | {r['yield_strength_pa']:.6e} |"
                  for r in c["runs"]]
    return "\n".join(lines) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sizes", nargs="+", type=int, default=[5000, 20000])
    ap.add_argument("--break-steps", type=int, default=24000)
    ap.add_argument("--rounds", type=int, default=12)
    ap.add_argument("--chunk", type=int, default=0, help="steps per turn; 0: about 1.5e6 particle-steps")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--compression-repeats", type=int, default=0)
    ap.add_argument("--workdir", default=os.path.join(HERE, "work"))
    ap.add_argument("--out", default=os.path.join(HERE, "..", "results", "broken_bonds.json"))
    args = ap.parse_args()
    if args.rounds < 3 or args.chunk < 0 or args.break_steps < 0 or args.threads < 1 or args.compression_repeats < 0:
        ap.error(f"--rounds = {args.rounds}, --chunk = {args.chunk}, --break-steps = {args.break_steps}, "
                 f"--threads = {args.threads}, --compression-repeats = {args.compression_repeats}: rounds must be "
                 f">= 3, chunk, break-steps and compression-repeats >= 0, threads >= 1")
    os.makedirs(args.workdir, exist_ok=True)
    rows = []
    for n in args.sizes:
        for row in measure(n, args.break_steps, args.rounds, args.chunk, args.threads, args.workdir):
            rows.append(row)
            print(f"n={n:6d} {row['system']:>10s}: {row['broken_share']:.0%} broken, {row['compactions']} compactions, "
                  f"{row['particle_steps_per_s']:.3e} particle-steps/s, x{row['speed_vs_off_median']:.3f} of off "
                  f"(quartiles {row['speed_vs_off_q25']:.3f}-{row['speed_vs_off_q75']:.3f})", flush=True)
    out = {"written": time.strftime("%Y-%m-%dT%H:%M:%S"), "rounds": args.rounds, "break_steps": args.break_steps,
           "threads": args.threads, "load_average": os.getloadavg(),
           "snowdem": {"version": snowdem.__version__, "build": snowdem.build_info, "file": snowdem.__file__},
           "rows": rows}
    if args.compression_repeats:
        out["compression"] = compression_pairs(args.compression_repeats, args.threads)
    common.write_json(args.out, out)
    with open(os.path.splitext(args.out)[0] + ".md", "w") as f:
        f.write(markdown(out))


if __name__ == "__main__":
    main()
