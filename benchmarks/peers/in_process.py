"""Timing snowdem Systems side by side in one process (kernel_ab.py, thread_speedup.py): each round
runs every System for the same steps, in an order reversed every other round, so that the ratios
of one round come from the same seconds of a noisy shared host."""
import os
import statistics
import time

import numpy as np

import common
import snowdem


def alternate(systems, rounds, chunk):
    """Run `chunk` steps of every System per round for `rounds` rounds; the wall times, per System."""
    times = [[] for _ in systems]
    for r in range(rounds):
        order = range(len(systems)) if r % 2 == 0 else reversed(range(len(systems)))
        for i in order:
            t0 = time.perf_counter()
            systems[i].run(chunk)
            times[i].append(time.perf_counter() - t0)
    return times


def ratio_summary(ratios, prefix):
    """The median, quartiles, min and max of per-round ratios, as prefix_median, prefix_q25, ..."""
    return {f"{prefix}_median": statistics.median(ratios), f"{prefix}_q25": float(np.percentile(ratios, 25)),
            f"{prefix}_q75": float(np.percentile(ratios, 75)), f"{prefix}_min": min(ratios),
            f"{prefix}_max": max(ratios)}


def provenance():
    """The snowdem that ran: version, build and file."""
    return {"version": snowdem.__version__, "build": snowdem.build_info, "file": snowdem.__file__}


def write_results(path, rows, **settings):
    """The rows as JSON at path, with the settings, the time, the load average and the snowdem that ran."""
    common.write_json(path, {"written": time.strftime("%Y-%m-%dT%H:%M:%S"), **settings,
                             "load_average": os.getloadavg(), "snowdem": provenance(), "rows": rows})
