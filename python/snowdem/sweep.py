"""Sweeps: many compression tests over strain rates, temperatures, sample specs and modes.

Each run is one process (local pool by default) or one Dask task when a
`dask.distributed.Client` is given -- a LocalCluster, or a cluster from dask-jobqueue on
SLURM/PBS (docs/sweeps.md); nothing else changes. Every finished run is written at once to its
own HDF5 file in the store directory (atomically), so an interrupted sweep resumes where it
stopped: runs whose file exists are not run again, and a run cut off half-way resumes from its
checkpoint in the store (written every 1 % strain, `run-KEY.checkpoint`). While a run goes on,
its worker keeps `run-KEY.progress.json` (the strain reached), from which the sweep's bar
advances by fractions of runs. A run that fails records its error in the store and the others
go on.
"""
from dataclasses import dataclass
import hashlib
import itertools
import json
import os
import sys
import time
import traceback

import numpy as np

from . import _core
from .sample import SampleSpec

STORE_FORMAT = "snowdem-sweep"
POLL_SECONDS = 5.0  # how often a running sweep's bar reads its runs' progress files


def _key(point):
    return hashlib.sha1(json.dumps(point, sort_keys=True, default=str).encode()).hexdigest()[:16]


def point_options():
    """Settings a sweep point may carry: compression_test's keywords and the System options."""
    import inspect

    from .experiment import compression_test
    from .system import SYSTEM_OPTIONS

    return ((set(inspect.signature(compression_test).parameters) - {"sample", "system_options", "progress"})
            | set(SYSTEM_OPTIONS) | {"threads"})


def _check_point(point, k):
    if not isinstance(point, dict):
        raise TypeError(f"points[{k}] must be a dict (spec, strain_rate, temperature_c, mode, ...), "
                        f"got {type(point).__name__}")
    if "spec" not in point:
        raise ValueError(f"points[{k}] has no 'spec'")
    unknown = sorted(map(str, set(point) - point_options() - {"spec", "progress"}))
    if unknown:
        raise ValueError(f"points[{k}]: unknown setting(s) {', '.join(unknown)}; known: "
                         f"{', '.join(sorted(point_options()))}")
    try:
        SampleSpec.from_dict(point["spec"]).validate()
    except (TypeError, ValueError) as e:
        raise type(e)(f"points[{k}] spec: {e}") from None
    from .experiment import check_arguments

    try:
        check_arguments(**{n: v for n, v in point.items() if n not in ("spec", "threads", "progress")})
    except (TypeError, ValueError) as e:
        raise type(e)(f"points[{k}]: {e}") from None


def read_config(path):
    """A sweep described by a TOML file -> the keyword arguments of sweep(). Every problem --
    not TOML, unknown keys, unknown presets or SampleSpec fields, values of the wrong type --
    raises ValueError (FileNotFoundError) naming the file.

    Keys: store, presets (names), specs (tables of SampleSpec fields), strain_rates,
    temperatures_c, modes, processes, and a [test] table of compression_test settings."""
    try:
        import tomllib
    except ModuleNotFoundError:  # Python < 3.11
        import tomli as tomllib
    from .presets import preset

    path = os.fspath(path)
    try:
        with open(path, "rb") as f:
            cfg = tomllib.load(f)
    except FileNotFoundError:
        raise FileNotFoundError(f"{path}: no such sweep config") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as e:
        raise ValueError(f"{path}: not valid TOML ({e})") from None
    except OSError as e:
        raise ValueError(f"{path}: cannot be read ({e})") from None
    known = {"store", "presets", "specs", "strain_rates", "temperatures_c", "modes", "processes", "test"}
    unknown = sorted(set(cfg) - known)
    if unknown:
        raise ValueError(f"{path}: unknown key(s) {', '.join(unknown)}; known: {', '.join(sorted(known))}")

    def need(key, kind, what):
        v = cfg.get(key)
        if v is not None and not isinstance(v, kind):
            raise ValueError(f"{path}: {key} must be {what}, got {v!r}")
        return v

    need("store", str, "a directory path (string)")
    for key in ("presets", "specs", "strain_rates", "temperatures_c", "modes"):
        need(key, list, "a list")
    need("test", dict, "a table ([test])")
    processes = need("processes", int, "an integer")
    if isinstance(processes, bool) or (processes is not None and processes < 1):
        raise ValueError(f"{path}: processes must be an integer >= 1, got {processes!r}")
    bad = sorted(set(cfg.get("test", {})) - point_options())
    if bad:
        raise ValueError(f"{path}: unknown key(s) in [test]: {', '.join(bad)}; known: {', '.join(sorted(point_options()))}")
    try:
        specs = [preset(p) for p in cfg.get("presets", [])]
        for k, t in enumerate(cfg.get("specs", [])):
            try:
                specs.append(SampleSpec.from_dict(t))
            except (TypeError, ValueError) as e:
                raise ValueError(f"specs[{k}]: {e}") from None
        if not specs:
            raise ValueError("give 'presets' (names) or 'specs' (tables of SampleSpec fields)")
        for name, key in (("strain rate", "strain_rates"), ("temperature", "temperatures_c")):
            for v in cfg.get(key, []):
                if isinstance(v, bool) or not isinstance(v, (int, float)):
                    raise ValueError(f"{key}: every {name} must be a number, got {v!r}")
        for v in cfg.get("modes", []):
            if v not in ("unconfined", "confined"):
                raise ValueError(f"modes: {v!r} is not known: 'unconfined' or 'confined'")
        points = sweep_points(specs, cfg.get("strain_rates", [4e-3]), cfg.get("temperatures_c", [-10.0]),
                              cfg.get("modes", ["unconfined"]), **cfg.get("test", {}))
        for k, p in enumerate(points):
            _check_point(p, k)
    except (TypeError, ValueError) as e:
        raise ValueError(f"{path}: {e}") from None
    return {"points": points, "store": cfg.get("store", "snowdem-sweep"), "processes": processes}


def sweep_points(specs, strain_rates, temperatures_c, modes=("unconfined",), **common):
    """The cartesian product of sample specs (SampleSpec or dict), rates, temperatures, modes."""
    out = []
    for spec, rate, tc, mode in itertools.product(specs, strain_rates, temperatures_c, modes):
        sd = spec.to_dict() if isinstance(spec, SampleSpec) else dict(spec)
        out.append({"spec": sd, "strain_rate": float(rate), "temperature_c": float(tc), "mode": mode, **common})
    return out


def _paths(store, key):
    """A point's files in a sweep store."""
    return {name: os.path.join(store, f"run-{key}{ext}") for name, ext in
            (("result", ".h5"), ("checkpoint", ".checkpoint"), ("progress", ".progress.json"), ("error", ".error.json"))}


class _ProgressFile:
    """The strain a running point has reached, written to the store at most every few seconds
    (an estimate for the bar: unlike results and checkpoints, it need not survive a crash whole)."""

    INTERVAL = 2.0  # s

    def __init__(self, path, also=None):
        self.path, self.also, self.last = path, also, -1e300

    def __call__(self, strain, final_strain):
        if self.also is not None:
            self.also(strain, final_strain)
        now = time.monotonic()
        if now - self.last < self.INTERVAL and strain < final_strain:
            return
        self.last = now
        # written in place, not through a temporary file: a record torn by a kill reads as "not
        # known" (run_fraction), and a killed writer leaves no temporary in the store
        with open(self.path, "w") as f:
            json.dump({"strain": float(strain), "final_strain": float(final_strain), "time": time.time()}, f)


def run_fraction(store, key):
    """How far a point of a sweep store has got: 1 when finished, the strain reached over the
    final strain while it runs, 0 when not started (or unknown)."""
    paths = _paths(store, key)
    if os.path.exists(paths["result"]):
        return 1.0
    try:
        with open(paths["progress"]) as f:
            p = json.load(f)
        return min(1.0, max(0.0, float(p["strain"]) / float(p["final_strain"])))
    except (OSError, ValueError, KeyError, TypeError, ZeroDivisionError):
        return 0.0


def run_point(point, store, on_progress=None):
    """Run one point (in a worker): generate (or reuse) its sample, run the test -- resuming from
    its checkpoint in the store if an earlier attempt was cut off -- and write the result file.
    Returns the row for the DataFrame. Errors are returned, not raised. on_progress(strain,
    final_strain): called after every record (an in-process caller's bar)."""
    from .experiment import CheckpointError, compression_test
    from .generate import generate_sample
    from .store import load_sample, save_result, save_sample

    key = _key(point)
    paths = _paths(store, key)
    t0 = time.perf_counter()
    try:
        spec = SampleSpec.from_dict(point["spec"])
        sample_path = os.path.join(store, f"sample-{_key(point['spec'])}.h5")
        if os.path.exists(sample_path):
            sample = load_sample(sample_path)
        else:
            sample = generate_sample(spec, threads=point.get("threads", 1))
            save_sample(sample, sample_path)
        kwargs = {k: v for k, v in point.items() if k not in ("spec", "threads", "progress")}
        kwargs.setdefault("checkpoint", paths["checkpoint"])
        report = _ProgressFile(paths["progress"], on_progress)

        def attempt():
            return compression_test(sample, progress=report, threads=point.get("threads", 1), **kwargs)

        try:
            res = attempt()
        except CheckpointError:
            # left by another snowdem version or build, or damaged: start the run afresh
            os.remove(kwargs["checkpoint"])
            res = attempt()
        save_result(res, paths["result"])
        _remove(paths["progress"])  # (a run cut off keeps it: how far it got)
        return _row(point, key, res, time.perf_counter() - t0)
    except Exception as e:  # noqa: BLE001 - a failing point is recorded, the sweep goes on
        from .store import atomic_write

        _remove(paths["progress"])

        err = {"key": key, "point": point, "error": f"{type(e).__name__}: {e}", "traceback": traceback.format_exc()}
        text = json.dumps(err, indent=1, default=str)
        atomic_write(paths["error"], lambda f: f.write(text), "error record", mode="w")
        return {"key": key, **_flat(point), "status": "failed", "error": err["error"],
                "wall_time": time.perf_counter() - t0}


def _remove(path):
    if os.path.exists(path):
        os.remove(path)


def _flat(point):
    row = {k: v for k, v in point.items() if k != "spec"}
    for k, v in point["spec"].items():
        row[f"spec_{k}"] = v
    return row


def _row(point, key, res, wall):
    s = res.summary()
    return {"key": key, **_flat(point), "status": "done", "yield_strength": s["yield_strength"],
            "yield_strain": s["yield_strain"], "regime": s["regime"], "threshold_density": s["threshold_density"],
            "time_scale": s["time_scale"], "wall_time": wall, "run_wall_time": res.wall_time}


def _read_manifest(store):
    manifest = os.path.join(store, "sweep.json")
    if not os.path.exists(manifest):
        raise FileNotFoundError(f"{store}: not a snowdem sweep store (no sweep.json)")
    try:
        with open(manifest) as f:
            meta = json.load(f)
    except (OSError, ValueError) as e:
        raise ValueError(f"{manifest}: not a readable sweep manifest ({type(e).__name__}: {e})") from None
    if not isinstance(meta, dict) or meta.get("format") != STORE_FORMAT or not isinstance(meta.get("points"), dict):
        raise ValueError(f"{manifest}: not a snowdem sweep manifest (format {meta.get('format') if isinstance(meta, dict) else None!r})")
    return meta


def _init_store(store, points):
    from .store import atomic_write, remove_stale_temporaries

    os.makedirs(store, exist_ok=True)
    remove_stale_temporaries(store)  # left by writers killed on this host
    manifest = os.path.join(store, "sweep.json")
    meta = {"format": STORE_FORMAT, "snowdem_version": _core.__version__,
            "points": {_key(p): p for p in points}}
    if os.path.exists(manifest):
        old = _read_manifest(store)
        meta["points"] = {**old["points"], **meta["points"]}
    text = json.dumps(meta, indent=1, default=str)
    atomic_write(manifest, lambda f: f.write(text), "sweep manifest", mode="w")


def _check_main_reimportable():
    """The pool's workers are spawned: each re-imports the calling script by its path. A script
    read from standard input has no path, and the workers would die at start with nothing but
    BrokenProcessPool to say why; refuse it before any run instead."""
    main_file = getattr(sys.modules.get("__main__"), "__file__", None)
    if main_file is not None and not os.path.exists(main_file):
        raise RuntimeError(f"sweep: the worker processes re-import the calling script, but it was read from "
                           f"{main_file!r}, which they cannot open; save the script to a file (with the sweep "
                           f"under `if __name__ == \"__main__\":`), run it in a notebook, or pass processes=1")


def sweep(specs=None, strain_rates=(4e-3,), temperatures_c=(-10.0,), modes=("unconfined",), *, points=None,
          store="snowdem-sweep", client=None, processes=None, progress=None, **test_kwargs):
    """Run a sweep; returns a pandas DataFrame, one row a run (settings and derived numbers).

    specs: SampleSpecs (or dicts); the cartesian product with strain_rates, temperatures_c and
    modes is run, or give `points` (a list of dicts with spec, strain_rate, temperature_c,
    mode, ...) explicitly. test_kwargs go to compression_test (final_strain, record_every, ...).
    client: a dask.distributed.Client; else a local process pool of `processes` workers.
    """
    import pandas as pd

    if points is None:
        if specs is None:
            raise ValueError("give specs (with strain_rates, temperatures_c, modes) or points")
        points = sweep_points(specs, strain_rates, temperatures_c, modes, **test_kwargs)
    else:
        points = [{**test_kwargs, **p} for p in points]
        for p in points:
            if isinstance(p.get("spec"), SampleSpec):
                p["spec"] = p["spec"].to_dict()
    for k, p in enumerate(points):
        _check_point(p, k)  # refuse bad specs and unknown settings before any run
    store = os.path.abspath(store)
    _init_store(store, points)
    todo = [p for p in points if not os.path.exists(_paths(store, _key(p))["result"])]
    # a point that failed before is tried again
    rows = []
    show = progress if progress is not None else _tty()
    bar = None
    if show:
        from tqdm.auto import tqdm

        bar = tqdm(total=len(points), initial=len(points) - len(todo), desc="sweep", unit="run")
    done_before = len(points) - len(todo)
    running = [_key(p) for p in todo]

    def show_progress(finished):
        # finished runs plus the fractions the running ones have reached (their progress files)
        if bar:
            partial = sum(run_fraction(store, k) for k in running)
            bar.n = round(min(len(points), done_before + finished + partial), 2)
            bar.refresh()

    def drain(pending, wait_some):
        # futures -> keys; wait_some(futures) returns those done within POLL_SECONDS (maybe none)
        while pending:
            for fut in wait_some(list(pending)):
                rows.append(fut.result())
                running.remove(pending.pop(fut))
            show_progress(len(rows))

    try:
        if client is not None:
            import asyncio

            from dask.distributed import wait

            def dask_wait(futures):
                try:
                    return wait(futures, timeout=POLL_SECONDS, return_when="FIRST_COMPLETED")[0]
                except (TimeoutError, asyncio.TimeoutError):  # Dask raises where concurrent.futures
                    return []  # returns none done (asyncio's is not the builtin one before 3.11)

            drain({client.submit(run_point, p, store, pure=False): _key(p) for p in todo}, dask_wait)
        elif (processes or os.cpu_count() or 1) > 1 and len(todo) > 1:
            from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
            import multiprocessing

            _check_main_reimportable()

            ctx = multiprocessing.get_context("spawn")
            with ProcessPoolExecutor(max_workers=processes or os.cpu_count(), mp_context=ctx) as ex:
                drain({ex.submit(run_point, p, store): _key(p) for p in todo},
                      lambda futures: wait(futures, timeout=POLL_SECONDS, return_when=FIRST_COMPLETED)[0])
        else:
            for p in todo:
                k = len(rows)

                def inline(strain, final_strain, k=k):
                    if bar:
                        bar.n = round(done_before + k + min(1.0, strain / final_strain), 2)
                        bar.refresh()

                rows.append(run_point(p, store, on_progress=inline))
                running.remove(_key(p))
                show_progress(len(rows))
    finally:
        if bar:
            bar.close()
    from .store import remove_stale_temporaries

    # again at the end: a writer killed just before this sweep started may not have exited yet
    # when the store was opened (its temporary was then left alone as a live writer's)
    remove_stale_temporaries(store)
    keys = [_key(p) for p in points]
    return load_sweep(store, keys=keys)


def _tty():
    import sys

    return sys.stderr.isatty()


def load_sweep(store, keys=None, results=False):
    """The DataFrame of a sweep store (all its points, or those with the given keys): finished
    runs with their numbers, failed ones with their error, missing ones as 'pending' -- with
    `progress`, the fraction of the final strain a running (or cut-off) run has reached."""
    import pandas as pd

    from .store import load_result

    meta = _read_manifest(store)
    pts = meta["points"]
    rows = []
    for key in keys or list(pts):
        point = pts[key]
        paths = _paths(store, key)
        path, errp = paths["result"], paths["error"]
        if os.path.exists(path):
            res = load_result(path)
            row = _row(point, key, res, res.wall_time)
            if results:
                row["result"] = res
        elif os.path.exists(errp):
            try:
                with open(errp) as f:
                    err = json.load(f)["error"]
            except (OSError, ValueError, KeyError, TypeError) as e:
                err = f"(unreadable error record {errp}: {type(e).__name__}: {e})"
            row = {"key": key, **_flat(point), "status": "failed", "error": err}
        else:
            row = {"key": key, **_flat(point), "status": "pending", "progress": run_fraction(store, key)}
        rows.append(row)
    return pd.DataFrame(rows)
