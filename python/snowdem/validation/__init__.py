"""Validation against literature measurements: the reference paper's findings, reproduced.

    outcomes = snowdem.validation.run(level="quick", store="validation-runs")
    snowdem.validation.write_report(outcomes, "validation/report.md")

or `snowdem validate [--quick]` on the command line. Cases are in cases.py, the runs they need
in runs.py, the report in report.py.
"""
import os

from .cases import CASES, NOT_CHECKED, Outcome
from .runs import LEVELS, QUICK_EFFECTIVE_RATE, point, spec_for
from .report import write_report

__all__ = ["CASES", "NOT_CHECKED", "Outcome", "LEVELS", "QUICK_EFFECTIVE_RATE", "point", "spec_for", "run",
           "run_case", "write_report"]


def _select(names):
    if names is None:
        return list(CASES.values())
    unknown = [n for n in names if n not in CASES]
    if unknown:
        raise ValueError(f"validation case(s) {unknown} not known: choose from {', '.join(CASES)}")
    return [CASES[n] for n in names]


def run(cases=None, level="quick", store="validation-runs", processes=None, progress=None, extra=None):
    """Run the cases (names; all by default) at `level` ('quick' or 'full'): their runs go through
    snowdem.sweep into `store` (resumable), then each case judges its results. Returns a list of
    Outcomes, each with the results it used in `outcome.results` and its `outcome.figure()`.
    extra: settings added to every run (a study of one option, e.g. validation/growth_factor_scan.py);
    such runs are other points, so they never mix with the default ones in a store."""
    from ..store import load_sample
    from ..sweep import _key, load_sweep, sweep

    if level not in LEVELS:
        raise ValueError(f"level = {level!r} is not known: choose from {', '.join(LEVELS)}")
    selected = _select(cases)

    def points_of(case):
        return {n: {**p, **(extra or {})} for n, p in case.points(level).items()}

    wanted = {}
    for case in selected:
        for p in points_of(case).values():
            wanted[_key(p)] = p
    store = os.path.abspath(store)
    _check_store_physics(store)
    sweep(points=list(wanted.values()), store=store, processes=processes, progress=progress)
    table = load_sweep(store, keys=list(wanted), results=True).set_index("key")
    outcomes = []
    for case in selected:
        named = points_of(case)
        failed = [n for n, p in named.items() if table.loc[_key(p), "status"] != "done"]
        if failed:
            errors = "; ".join(f"{n}: {table.loc[_key(named[n]), 'error']}" for n in failed)
            out = Outcome(case.name, case.finding, "-", "runs failed", errors, False, case.tolerance, "-")
            out.results = {}
        else:
            results = {n: table.loc[_key(p), "result"] for n, p in named.items()}
            samples = {n: load_sample(os.path.join(store, f"sample-{_key(p['spec'])}.h5")) for n, p in named.items()}
            out = case.judge(results, level, samples)
            out.results = results
        out.figure_ref = case.figure
        outcomes.append(out)
    return outcomes


STORE_PHYSICS_FILE = "physics.json"


def _check_store_physics(store):
    """A validation store reuses finished runs; runs made with other ice constants (e.g. before
    the neck creep calibration) or another snowdem version must not be judged as if they were
    this model's. The store records both on first use; a mismatch is refused."""
    import json

    from .. import _core, ice

    current = {"snowdem_version": _core.__version__, "ice": ice.params_to_dict()}
    marker = os.path.join(store, STORE_PHYSICS_FILE)
    has_runs = os.path.isdir(store) and any(n.endswith(".h5") and not n.startswith("sample-")
                                            for n in os.listdir(store))
    if os.path.exists(marker):
        with open(marker) as f:
            recorded = json.load(f)
        if recorded != json.loads(json.dumps(current)):
            diff = [k for k in current["ice"] if recorded.get("ice", {}).get(k) != current["ice"][k]]
            what = f"ice constants {', '.join(diff)}" if diff else "snowdem version"
            raise ValueError(f"{store}: its runs were made with other {what} than this snowdem's; "
                             "use another --store or remove this one")
        return
    if has_runs:
        raise ValueError(f"{store}: its runs do not record the physics they were made with (an older snowdem); "
                         "use another --store or remove this one")
    os.makedirs(store, exist_ok=True)
    with open(marker, "w") as f:
        json.dump(current, f, indent=1)


def run_case(name, level="quick", store="validation-runs", processes=None):
    """One case: its Outcome."""
    return run([name], level=level, store=store, processes=processes, progress=False)[0]
