"""Side-by-side speed of snowdem, LAMMPS, LIGGGHTS and YADE on the same scene.

    python benchmarks/peers/run.py [--sizes 5000 20000] [--threads 1 2] [--repeats 3]
                                   [--codes snowdem lammps liggghts yade [snowdem-ice] [snowdem-creep8] [snowdem-auto] [snowdem-bond]]
                                   [--scenes unbonded bonded] [--no-install] [--quick]

Installs the peers from Debian if missing (apt-get install lammps liggghts yade; root needed),
writes the packing once from a seed (benchmarks/scenes.py's jittered lattice, see common.py),
runs every code one after another (never two at once) and writes
benchmarks/results/peers.json and benchmarks/results/peers.md. What each code runs:
benchmarks/peers/README.md. A benchmark measures; it asserts nothing.

Each (scene, grains, threads) cell runs all codes in turn, `repeats` times, so that each repeat
gives a snowdem / peer ratio measured minutes apart at most; the table reports the median rate
with its min and max, and the median of those per-repeat ratios.
"""
import argparse
import json
import os
import platform
import re
import shutil
import subprocess
import sys
import threading
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import common  # noqa: E402
import lammps_scene  # noqa: E402

RESULTS = os.path.join(os.path.dirname(HERE), "results")
# snowdem-creep8 / snowdem-auto: the bonded scene with multi-rate creep, creep_interval 8 or the
# interval the run chooses within the accuracy limit ('auto'; docs/numerics.md).
# snowdem-bond: the bond issue 8 names (normal, shear, torsion, bending, creep in every step, and
# fracture) without the package's two further bond laws, neck growth and pressure melting
# (snowdem_run.PHYSICS_SETS).
ALL_CODES = ["snowdem", "snowdem-ice", "snowdem-creep8", "snowdem-auto", "snowdem-bond", "lammps", "liggghts", "yade"]
CREEP_INTERVAL = {"snowdem-creep8": 8, "snowdem-auto": "auto"}
PHYSICS = {"snowdem-bond": "bond"}
# the variants of the bonded scene, each with its own ratio column against the peers (named by the suffix)
VARIANTS = {code: code.removeprefix("snowdem-") for code in [*CREEP_INTERVAL, *PHYSICS]}
DEFAULT_CODES = ["snowdem", "lammps", "liggghts", "yade"]
PEERS = {"lammps": "lmp", "liggghts": "liggghts", "yade": "yade"}


# ---- installing and naming the peers -----------------------------------------------------------
def ensure_peers(codes, install):
    missing = [c for c in codes if c in PEERS and shutil.which(PEERS[c]) is None]
    if missing and install:
        pkgs = sorted({"lammps": "lammps", "liggghts": "liggghts", "yade": "yade"}[c] for c in missing)
        pkgs += ["openmpi-bin"]
        print(f"installing {' '.join(pkgs)} (apt-get)...", flush=True)
        if os.geteuid() != 0:
            print("  not root: cannot apt-get install; those peers are skipped", flush=True)
        else:
            env = dict(os.environ, DEBIAN_FRONTEND="noninteractive")
            subprocess.run(["apt-get", "update", "-q"], env=env, check=False, stdout=subprocess.DEVNULL)
            subprocess.run(["apt-get", "install", "-y", "-q"] + pkgs, env=env, check=False,
                           stdout=subprocess.DEVNULL)
    return {c: (shutil.which(PEERS[c]) is not None) if c in PEERS else True for c in codes}


def _pkg_version(name):
    try:
        return subprocess.run(["dpkg-query", "-W", "-f=${Version}", name], capture_output=True,
                              text=True, timeout=20).stdout.strip() or None
    except Exception:
        return None


def versions(avail, cwd):
    import snowdem as sd

    v = {"snowdem": {"version": sd.__version__, "build": sd.build_info}}
    for code in ("snowdem-ice", *VARIANTS):
        v[code] = v["snowdem"]
    if avail.get("lammps"):
        head = subprocess.run(["lmp", "-h"], capture_output=True, text=True, timeout=60, cwd=cwd).stdout
        m = re.search(r"LAMMPS \((.*?)\)", head) or re.search(r"Simulator - (.*)", head)
        pk = re.search(r"Installed packages:\s*\n\s*\n(.*?)\n\s*\n", head, re.S)
        v["lammps"] = {"version": m.group(1).strip() if m else None, "debian": _pkg_version("lammps"),
                       "packages": " ".join(pk.group(1).split()) if pk else None,
                       "openmp_suffix": "OPENMP" in (pk.group(1) if pk else "")}
    if avail.get("liggghts"):
        head = subprocess.run(["liggghts", "-h"], capture_output=True, text=True, timeout=60,
                              cwd=cwd).stdout  # it writes log.liggghts in its working directory
        m = re.search(r"LIGGGHTS \(Version (.*?)[,)]", head)
        v["liggghts"] = {"version": m.group(1) if m else None, "debian": _pkg_version("liggghts"),
                         "bond_styles": "Bond styles" in head}
    if avail.get("yade"):
        out = subprocess.run(["yade", "--version"], capture_output=True, text=True, timeout=120, cwd=cwd).stdout
        m = re.search(r"Yade version: (\S+)", out)
        v["yade"] = {"version": m.group(1) if m else None, "debian": _pkg_version("yade")}
    if shutil.which("mpirun"):
        out = subprocess.run(["mpirun", "--version"], capture_output=True, text=True, timeout=60).stdout
        v["mpi"] = out.splitlines()[0] if out else None
    return v


# ---- running one process with its peak memory ---------------------------------------------------
def run_process(cmd, log, env=None, cwd=None, timeout=600):
    """Run cmd with stdout+stderr to log; returns (returncode, wall seconds, peak RSS of the
    process tree summed over processes (sampled every 0.1 s, bytes), max RSS of the largest
    single process (kernel, bytes))."""
    import psutil

    peak = [0]
    with open(log, "w") as out:
        t0 = time.perf_counter()
        p = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT, env=env, cwd=cwd)
        done = threading.Event()

        def sample():
            try:
                root = psutil.Process(p.pid)
            except psutil.Error:
                return
            while not done.is_set():
                try:
                    tot = root.memory_info().rss + sum(c.memory_info().rss for c in root.children(recursive=True))
                    peak[0] = max(peak[0], tot)
                except psutil.Error:
                    pass
                done.wait(0.1)

        th = threading.Thread(target=sample, daemon=True)
        th.start()
        try:
            deadline = time.time() + timeout
            while True:
                pid, status, ru = os.wait4(p.pid, os.WNOHANG)
                if pid:
                    break
                if time.time() > deadline:
                    for c in psutil.Process(p.pid).children(recursive=True):
                        c.kill()
                    p.kill()
                    pid, status, ru = os.wait4(p.pid, 0)
                    with open(log, "a") as f:
                        f.write(f"\nkilled by the harness after {timeout} s\n")
                    break
                time.sleep(0.05)
        finally:
            done.set()
            th.join()
        p.returncode = os.waitstatus_to_exitcode(status)
        return p.returncode, time.perf_counter() - t0, peak[0], ru.ru_maxrss * 1024


def _mpi(threads, cmd):
    if threads == 1:
        return cmd
    return ["mpirun", "--allow-run-as-root", "-np", str(threads)] + cmd


WAIT_POLICY = {"value": None}  # set in main(): None (runtime defaults) or "passive"


def _env(threads):
    env = dict(os.environ, OMP_NUM_THREADS=str(threads))
    if WAIT_POLICY["value"] == "passive":
        # idle OpenMP threads sleep instead of spinning, idle MPI ranks yield the core
        env["OMP_WAIT_POLICY"] = "passive"
        env["OMPI_MCA_mpi_yield_when_idle"] = "1"
    return env


def measure(code, sc, bonded, threads, rep, args, workdir):
    n = sc["grains"]
    tag = f"{code}_{n}_{'b' if bonded else 'u'}_t{threads}_r{rep}"
    log = os.path.join(workdir, tag + ".log")
    rec = {"code": code, "grains": n, "bonded": bonded, "threads": threads, "repeat": rep,
           "load_average_1min_before": os.getloadavg()[0], "wait_policy": WAIT_POLICY["value"] or "default"}
    final = None
    if code.startswith("snowdem"):
        cfg = {"scene": sc, "bonded": bonded, "threads": threads, "warmup": args.warmup,
               "steps": args.steps, "contact_law": "ice" if code == "snowdem-ice" else "hertz",
               "creep_interval": CREEP_INTERVAL.get(code, 1), "physics": PHYSICS.get(code, "all"),
               "out": os.path.join(workdir, tag + ".json"), "final": os.path.join(workdir, tag + ".npy")}
        cpath = os.path.join(workdir, tag + ".cfg.json")
        with open(cpath, "w") as f:
            json.dump(cfg, f)
        rc, wall, peak, maxrss = run_process([sys.executable, os.path.join(HERE, "snowdem_run.py"), cpath],
                                             log, env=_env(threads), cwd=HERE, timeout=args.timeout)
        if rc == 0:
            with open(cfg["out"]) as f:
                r = json.load(f)
            rec.update(loop_seconds=r["loop_seconds"], steps=r["steps"], kinetic_energy=r["kinetic_energy"],
                       setup_seconds=r["setup_seconds"], contact_law=r["contact_law"],
                       creep_interval=r["creep_interval"], final_creep_interval=r.get("final_creep_interval"),
                       max_creep_split=r.get("max_creep_split"),
                       bonds_intact=r["bonds_intact"] if bonded else None,
                       critical_timestep=r["critical_timestep"], critical_mode=r["critical_mode"],
                       engine_memory_bytes=r["memory_bytes_reported"])
            final = np.load(cfg["final"])
    elif code in ("lammps", "liggghts"):
        if code == "lammps":
            inp, dump = lammps_scene.write_lammps(sc, bonded, workdir, args.warmup, args.steps)
            exe = "lmp"
        else:
            inp, dump = lammps_scene.write_liggghts(sc, workdir, args.warmup, args.steps)
            exe = "liggghts"
        if os.path.exists(dump):
            os.remove(dump)
        rc, wall, peak, maxrss = run_process(_mpi(threads, [exe, "-in", inp, "-log", "none"]), log,
                                             env=_env(1), cwd=workdir, timeout=args.timeout)
        if rc == 0:
            with open(log) as f:
                r = lammps_scene.parse_log(f.read())
            rec.update(loop_seconds=r["loop_seconds"], steps=r["steps"], kinetic_energy=r["kinetic_energy"],
                       procs=r["procs"], sections=r["sections"], neighbor_pairs=r["neighbors"],
                       bonds_intact=len(common.load_packing(sc)[2]) if bonded else None)
            final = lammps_scene.read_dump(dump, n)
    elif code == "yade":
        cfg = {"scene": sc, "bonded": bonded, "threads": threads, "warmup": args.warmup,
               "steps": args.yade_steps, "dt": common.DT, "skin": common.SKIN,
               "bond_factor": common.BOND_FACTOR,
               "material": {"young": common.YOUNG, "poisson": common.POISSON, "density": common.DENSITY,
                            "friction": common.FRICTION, "restitution": common.RESTITUTION,
                            "gravity": common.GRAVITY},
               "out": os.path.join(workdir, tag + ".json"), "final": os.path.join(workdir, tag + ".npy")}
        cpath = os.path.join(workdir, tag + ".cfg.json")
        with open(cpath, "w") as f:
            json.dump(cfg, f)
        env = _env(threads)
        env["YADE_BENCH_CONFIG"] = cpath
        for k in ("PYTHONPATH", "PYTHONHOME"):
            env.pop(k, None)
        rc, wall, peak, maxrss = run_process(["yade", "-n", "-x", "-j", str(threads),
                                              os.path.join(HERE, "yade_scene.py")], log, env=env, cwd=workdir,
                                             timeout=args.timeout)
        if rc == 0 and os.path.exists(cfg["out"]):
            with open(cfg["out"]) as f:
                r = json.load(f)
            rec.update(loop_seconds=r["loop_seconds"], steps=r["steps"], kinetic_energy=r["kinetic_energy"],
                       setup_seconds=r["setup_seconds"], bonds_intact=r["bonds_intact"] if bonded else None,
                       bonds_made=r["bonds_made"] if bonded else None, yade_threads=r["threads"],
                       pwave_timestep=r["pwave_timestep"])
            final = np.load(cfg["final"])
        elif rc == 0:
            rc = -1
    else:
        raise ValueError(code)
    rec.update(returncode=rc, wall_seconds=wall, peak_rss_bytes=peak, max_process_rss_bytes=maxrss)
    if rc != 0 or "loop_seconds" not in rec:
        with open(log, errors="replace") as f:
            tail = f.read()[-1500:]
        rec["error"] = f"exit code {rc}; log tail: {tail}"
        return rec
    rec["particle_steps_per_s"] = n * rec["steps"] / rec["loop_seconds"]
    rec.update(common.physics_check(sc, final, bonded))
    return rec


# ---- summary --------------------------------------------------------------------------------
def _per_repeat_ratios(rows, runs, cell, reference):
    """reference's rate / each run's rate, repeat by repeat, in one (bonded, grains, threads) cell."""
    ref = {r["repeat"]: r["particle_steps_per_s"] for r in rows
           if (r["bonded"], r["grains"], r["threads"], r["code"]) == (*cell, reference) and "particle_steps_per_s" in r}
    return [ref[r["repeat"]] / r["particle_steps_per_s"] for r in runs if r["repeat"] in ref]


def summarize(rows, reference="snowdem"):
    cells = {}
    for r in rows:
        cells.setdefault((r["bonded"], r["grains"], r["threads"], r["code"]), []).append(r)
    out = []
    for (bonded, n, th, code), rs in sorted(cells.items(), key=lambda kv: (kv[0][0], kv[0][1], kv[0][2],
                                                                           ALL_CODES.index(kv[0][3]))):
        ok = [r for r in rs if "particle_steps_per_s" in r]
        s = {"scene": "bonded" if bonded else "unbonded", "grains": n, "threads": th, "code": code,
             "runs": len(rs), "ok_runs": len(ok)}
        if not ok:
            s["error"] = rs[0].get("error", "no successful run")
            out.append(s)
            continue
        rate = np.array([r["particle_steps_per_s"] for r in ok])
        s.update(particle_steps_per_s_median=float(np.median(rate)), min=float(rate.min()), max=float(rate.max()),
                 steps=ok[0]["steps"], peak_rss_mb=max(r["peak_rss_bytes"] for r in ok) / 2 ** 20,
                 max_process_rss_mb=max(r["max_process_rss_bytes"] for r in ok) / 2 ** 20,
                 kinetic_energy_end=float(np.median([r["kinetic_energy"] for r in ok if r["kinetic_energy"] is not None]))
                 if any(r["kinetic_energy"] is not None for r in ok) else None)
        for k in ("touching_unbonded_pairs_per_grain", "max_overlap_over_mean_radius",
                  "max_displacement_over_mean_radius", "max_bond_strain", "bonds_intact"):
            vals = [r[k] for r in ok if r.get(k) is not None]
            if vals:
                s[k] = float(np.median(vals))
        # ratios snowdem / this code, repeat by repeat; the same for each variant, where it ran
        ratios = _per_repeat_ratios(rows, ok, (bonded, n, th), reference)
        if ratios and code != reference:
            s["ratio_snowdem_over_code_median"] = float(np.median(ratios))
            s["ratio_min"], s["ratio_max"] = float(min(ratios)), float(max(ratios))
        for variant, short in VARIANTS.items():
            rv = _per_repeat_ratios(rows, ok, (bonded, n, th), variant)
            if rv and not code.startswith("snowdem"):
                s[f"ratio_{short}_over_code_median"] = float(np.median(rv))
                s[f"ratio_{short}_min"], s[f"ratio_{short}_max"] = float(min(rv)), float(max(rv))
        if code == "snowdem-auto":
            s["final_creep_interval"] = [r.get("final_creep_interval") for r in ok]
            s["max_creep_split"] = max((r.get("max_creep_split") or 0.0) for r in ok)
        out.append(s)
    # memory per grain from the difference between the two sizes (removes the runtime's baseline)
    sizes = sorted({s["grains"] for s in out})
    if len(sizes) >= 2:
        a, b = sizes[0], sizes[-1]
        for s in out:
            if s["grains"] != b or "peak_rss_mb" not in s:
                continue
            other = [t for t in out if t["grains"] == a and t["code"] == s["code"] and t["scene"] == s["scene"]
                     and t["threads"] == s["threads"] and "peak_rss_mb" in t]
            if other:
                s["marginal_bytes_per_grain"] = (s["peak_rss_mb"] - other[0]["peak_rss_mb"]) * 2 ** 20 / (b - a)
    return out


def _fmt(x, f="{:.2e}"):
    return "-" if x is None else f.format(x)


def markdown(summary, meta, skipped):
    variants = [(v, short) for v, short in VARIANTS.items()
                if any(f"ratio_{short}_over_code_median" in s for s in summary)]
    L = ["# Peer comparison: snowdem, LAMMPS, LIGGGHTS, YADE on the same scene", "",
         f"Written by `python benchmarks/peers/run.py` on {meta['time']} ({meta['cpus']} cpus, "
         f"{meta['machine']}, {meta.get('cpu', 'CPU not recorded')}; 1-min load average {meta['load_average_at_start'][0]:.1f} at start, "
         f"{meta['load_average_at_end'][0]:.1f} at end; OpenMP/MPI wait policy: {meta['wait_policy']}). "
         "Scene and caveats: `benchmarks/peers/README.md`."
         + ("" if meta.get("complete") else " **Partial: the run was interrupted.**"), "",
         f"Scene: {meta['scene']['description']}", "",
         f"Time step {common.DT:g} s for every code; snowdem's own stability limit for the scene: "
         + ", ".join(f"{k}: {v:.2e} s" for k, v in meta["snowdem_critical_timestep"].items()) + ".", "",
         "Particle-steps/s: grains x timed steps / loop time (setup and warm-up excluded), median of "
         f"{meta['repeats']} runs (min-max). Ratio: snowdem (Hertz law) / code, per repeat, median (min-max); "
         "> 1 means snowdem is faster. Threads: snowdem and YADE OpenMP threads; LAMMPS and LIGGGHTS MPI "
         "ranks (mpirun -np). RSS: peak resident memory of the whole process tree (all MPI ranks summed), "
         "including each code's runtime; B/grain: the RSS difference between the two sizes per extra grain.", "",
         "| scene | grains | thr | code | particle-steps/s | (min-max) | snowdem / code | RSS MB | B/grain | "
         "KE end (J) | contacts/grain | bonds intact | max overlap / r |"
         + "".join(f" {v} / code |" for v, _ in variants),
         "|---|---|---|---|---|---|---|---|---|---|---|---|---|" + "---|" * len(variants)]
    for s in summary:
        if "error" in s:
            L.append(f"| {s['scene']} | {s['grains']} | {s['threads']} | {s['code']} | failed | | | | | | | | |")
            continue
        ratio = "-" if "ratio_snowdem_over_code_median" not in s else \
            f"{s['ratio_snowdem_over_code_median']:.2f} ({s['ratio_min']:.2f}-{s['ratio_max']:.2f})"
        L.append(f"| {s['scene']} | {s['grains']} | {s['threads']} | {s['code']} | "
                 f"{s['particle_steps_per_s_median']:.2e} | {s['min']:.2e}-{s['max']:.2e} | {ratio} | "
                 f"{s['peak_rss_mb']:.0f} | {_fmt(s.get('marginal_bytes_per_grain'), '{:.0f}')} | "
                 f"{_fmt(s.get('kinetic_energy_end'))} | {_fmt(s.get('touching_unbonded_pairs_per_grain'), '{:.2f}')} | "
                 f"{_fmt(s.get('bonds_intact'), '{:.0f}')} | {_fmt(s.get('max_overlap_over_mean_radius'))} |"
                 + "".join(" - |" if f"ratio_{k}_over_code_median" not in s else
                           f" {s[f'ratio_{k}_over_code_median']:.2f} ({s[f'ratio_{k}_min']:.2f}-{s[f'ratio_{k}_max']:.2f}) |"
                           for _, k in variants))
    autos = [s for s in summary if s.get("code") == "snowdem-auto" and "final_creep_interval" in s]
    if autos:
        L += ["", "snowdem-auto (creep_interval='auto'): the interval each run ended on and the largest (N - 1) x "
              "per step of its creep updates (the accuracy limit is 1e-3, docs/numerics.md): "
              + "; ".join(f"{s['grains']} grains, {s['threads']} thr: N = {s['final_creep_interval']}, "
                          f"(N - 1) x <= {s['max_creep_split']:.2e}" for s in autos) + "."]
    if skipped:
        L += ["", "Not run:", ""] + [f"- {k}: {v}" for k, v in skipped.items()]
    L += ["", "Versions:", ""]
    ran = {s["code"] for s in summary}
    for k, v in meta["versions"].items():
        if k in ran or k == "mpi":
            L.append(f"- {k}: {v}")
    return "\n".join(L) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", type=int, nargs="+", default=[5000, 20000])
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--codes", nargs="+", default=DEFAULT_CODES, choices=ALL_CODES,
                    help="optional: snowdem-ice (snowdem with its ice contact law), snowdem-auto (bonded scene "
                         "with the creep interval the run chooses, creep_interval='auto'), snowdem-creep8 (bonded "
                         "scene with multi-rate creep, creep_interval 8), snowdem-bond (bonded scene, the bond "
                         "issue 8 names: creep every step, no neck growth, no pressure melting)")
    ap.add_argument("--scenes", nargs="+", default=["unbonded", "bonded"], choices=["unbonded", "bonded"])
    ap.add_argument("--steps", type=int, default=1000, help="timed steps (snowdem, LAMMPS, LIGGGHTS)")
    ap.add_argument("--yade-steps", type=int, default=200, help="timed steps for YADE (about 10x slower)")
    ap.add_argument("--warmup", type=int, default=200, help="untimed steps before the timed ones")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--workdir", default=os.path.join(HERE, "work"))
    ap.add_argument("--out", default=os.path.join(RESULTS, "peers.json"))
    ap.add_argument("--md", default=os.path.join(RESULTS, "peers.md"))
    ap.add_argument("--no-install", action="store_true", help="do not apt-get install missing peers")
    ap.add_argument("--wait-policy", choices=["auto", "default", "passive"], default="auto",
                    help="passive: OMP_WAIT_POLICY=passive and OMPI_MCA_mpi_yield_when_idle=1 for every "
                         "code; auto (default): passive when the 1-min load average exceeds the core "
                         "count minus 0.5 at start (a shared, oversubscribed machine), else runtime defaults")
    ap.add_argument("--timeout", type=float, default=600, help="seconds before one run is killed (failed)")
    ap.add_argument("--quick", action="store_true", help="smoke test: 1000 grains, 1 thread, 1 repeat, few steps")
    ap.add_argument("--render", metavar="JSON", help="only rewrite --md from an existing peers.json")
    args = ap.parse_args()
    if args.render:
        with open(args.render) as f:
            d = json.load(f)
        with open(args.md, "w") as f:
            f.write(markdown(summarize(d["runs"]), d, d.get("not_run", {})))
        print(f"written {args.md}")
        return
    if args.quick:
        args.sizes, args.threads, args.repeats = [1000], [1], 1
        args.steps, args.yade_steps, args.warmup = 300, 100, 50
    t_start = time.perf_counter()
    load0 = os.getloadavg()
    busy = load0[0] > (os.cpu_count() or 1) - 0.5
    WAIT_POLICY["value"] = "passive" if args.wait_policy == "passive" or (args.wait_policy == "auto" and busy) else None
    print(f"load average {load0[0]:.2f} on {os.cpu_count()} cpus: wait policy "
          f"{WAIT_POLICY['value'] or 'runtime default'}", flush=True)
    os.makedirs(args.workdir, exist_ok=True)
    os.makedirs(RESULTS, exist_ok=True)
    avail = ensure_peers(args.codes, not args.no_install)
    skipped = {c: f"`{PEERS[c]}` not found (Debian package not installed)" for c, ok in avail.items() if not ok}
    codes = [c for c in args.codes if avail[c]]
    ver = versions(avail, args.workdir)
    if "liggghts" in codes and not ver.get("liggghts", {}).get("bond_styles"):
        skipped["liggghts (bonded scene)"] = ("LIGGGHTS-PUBLIC 3.8 has no bond styles (no `Bond styles` in "
                                              "`liggghts -h`): unbonded scene only")
    if "lammps" in codes:
        skipped["lammps OpenMP"] = ("this Debian build has no OPENMP package (no /omp styles): "
                                    "2 threads = 2 MPI ranks")
    print("versions:", json.dumps(ver), flush=True)

    scenes_ = {}
    for n in args.sizes:
        t = time.perf_counter()
        scenes_[n] = common.make_packing(n, args.seed, args.workdir)
        print(f"packing {n}: {scenes_[n]['bonds_per_grain']:.2f} bonds/grain, "
              f"{scenes_[n]['initial_pairs_within_1um_per_grain']:.2f} pairs/grain closer than 1 um, solid fraction "
              f"{scenes_[n]['solid_fraction']:.3f} ({time.perf_counter() - t:.1f} s)", flush=True)

    # snowdem's stability limit for the scene (Hertz law, the smallest size)
    import snowdem_run

    crit = {name: snowdem_run.build(scenes_[args.sizes[0]], name == "bonded", 1).critical_timestep()
            for name in ("unbonded", "bonded")}

    def write(rows, complete):
        summary = summarize(rows)
        sc0 = scenes_[args.sizes[0]]
        meta = {"benchmark": "peers", "time": time.strftime("%Y-%m-%dT%H:%M:%S"), "machine": platform.machine(),
                "cpu": common.cpu_model(), "cpus": os.cpu_count(), "load_average_at_start": load0, "load_average_at_end": os.getloadavg(), "repeats": args.repeats,
                "steps": {"snowdem/lammps/liggghts": args.steps, "yade": args.yade_steps, "warmup": args.warmup},
                "versions": ver, "snowdem_critical_timestep": crit,
                "scene": {"description": (
                    f"ice grains r = {common.R_MIN * 1e3:.3f}-{common.R_MAX * 1e3:.3f} mm, {common.DENSITY:g} kg/m^3, "
                    f"E = {common.YOUNG / 1e9:g} GPa, nu = {common.POISSON}, friction {common.FRICTION}, "
                    f"restitution {common.RESTITUTION}, gravity; jittered cubic lattice (scenes.packing, seed "
                    f"{args.seed}, spacing {common.SPACING}) with its overlaps removed (every pair >= "
                    f"{common.GAP / 2 * 1e9:.0f} nm apart, {sc0['initial_pairs_within_1um_per_grain']:.2f} pairs/grain "
                    f"closer than 1 um; solid fraction "
                    f"{sc0['solid_fraction']:.2f} of the bounding box); rigid floor, top plate moving down at "
                    f"{common.STRAIN_RATE:g} x height per second; bonded: pairs closer than {common.BOND_FACTOR} x "
                    f"the sum of radii ({sc0['bonds_per_grain']:.2f} bonds/grain at {sc0['grains']} grains)"),
                    "dt": common.DT, "sizes": {str(n): {k: v for k, v in s.items() if not k.endswith("_file")}
                                               for n, s in scenes_.items()}},
                "wait_policy": WAIT_POLICY["value"] or "runtime defaults",
                "not_run": skipped, "harness_seconds": time.perf_counter() - t_start,
                "complete": complete}
        with open(args.out, "w") as f:
            json.dump({**meta, "summary": summary, "runs": rows}, f, indent=1, default=float)
        with open(args.md, "w") as f:
            f.write(markdown(summary, meta, skipped))
        return meta

    rows = []
    print(f"{'scene':>8} {'grains':>6} {'thr':>3} {'code':>11} {'rep':>3} {'p-steps/s':>10} {'RSS MB':>7} "
          f"{'KE J':>9} {'cont/gr':>7} {'maxov/r':>8}", flush=True)
    for scene_name in args.scenes:
        bonded = scene_name == "bonded"
        for n in args.sizes:
            for th in args.threads:
                for rep in range(args.repeats):
                    for code in codes:
                        if bonded and code == "liggghts" and not ver.get("liggghts", {}).get("bond_styles"):
                            continue
                        if not bonded and code in VARIANTS:  # no bonds: the same run as snowdem
                            continue
                        r = measure(code, scenes_[n], bonded, th, rep, args, args.workdir)
                        rows.append(r)
                        if "error" in r:
                            print(f"{scene_name:>8} {n:>6} {th:>3} {code:>11} {rep:>3} FAILED: {r['error'][:300]}",
                                  flush=True)
                        else:
                            print(f"{scene_name:>8} {n:>6} {th:>3} {code:>11} {rep:>3} "
                                  f"{r['particle_steps_per_s']:>10.3e} {r['peak_rss_bytes'] / 2**20:>7.0f} "
                                  f"{_fmt(r['kinetic_energy'], '{:9.2e}')} "
                                  f"{r.get('touching_unbonded_pairs_per_grain', float('nan')):>7.2f} "
                                  f"{r.get('max_overlap_over_mean_radius', float('nan')):>8.1e}", flush=True)
                write(rows, complete=False)  # partial results survive an interrupted run
    meta = write(rows, complete=True)
    print(f"written {args.out} and {args.md} ({meta['harness_seconds']:.0f} s)")


if __name__ == "__main__":
    main()
