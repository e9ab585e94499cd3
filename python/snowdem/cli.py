"""The `snowdem` command: demo, run, sweep, plot, validate. `snowdem <command> --help` for details."""
import argparse
import json
import sys
import time


def _cmd_demo(args):
    import snowdem as sd

    t0 = time.perf_counter()
    print(f"snowdem {sd.__version__}: generating the 'small' sample (408 kg/m^3, N_b = 3, r_b/r_g = 0.5) ...")
    sample = sd.generate_sample(sd.preset("small", seed=args.seed))
    print(f"  {sample.n_grains} grains, {sample.n_bonds} bonds, density {sample.density():.1f} kg/m^3")
    print(f"unconfined compression at {args.strain_rate:g} 1/s, {args.temperature_c:g} C, to {args.final_strain:.0%} strain ...")
    res = sd.compression_test(sample, strain_rate=args.strain_rate, temperature_c=args.temperature_c,
                              final_strain=args.final_strain, record_every=args.final_strain / 200,
                              progress=not args.quiet)
    fig = res.plot()
    fig.savefig(args.output, dpi=120, bbox_inches="tight")
    s = res.summary()
    print(f"  yield strength {s['yield_strength'] / 1e3:.2f} kPa at strain {s['yield_strain']:.4f}, regime {s['regime']}")
    print(f"  time scale S = {s['time_scale']:.3g}, {res.settings['time_scaling']['scheme']}; "
          f"run {res.wall_time:.1f} s, total {time.perf_counter() - t0:.1f} s")
    print(f"  plot written to {args.output}")
    return 0


def _cmd_run(args):
    import snowdem as sd

    if args.sample:
        sample = sd.Sample.load(args.sample)
    else:
        sample = sd.generate_sample(sd.preset(args.preset, seed=args.seed))
    res = sd.compression_test(sample, mode=args.mode, strain_rate=args.strain_rate, temperature_c=args.temperature_c,
                              final_strain=args.final_strain, record_every=args.record_every,
                              time_scaling=args.time_scaling if args.time_scaling == "auto" else float(args.time_scaling),
                              progress=not args.quiet)
    fig = res.plot()
    png = args.output.rsplit(".", 1)[0] + ".png"
    fig.savefig(png, dpi=120, bbox_inches="tight")
    with open(args.output.rsplit(".", 1)[0] + ".json", "w") as f:
        json.dump({"summary": res.summary(), "series": {k: list(map(float, v)) for k, v in res.series.items()}}, f)
    print(json.dumps(res.summary(), indent=1, default=str))
    return 0


def _cmd_sweep(args):
    try:
        import tomllib
    except ModuleNotFoundError:  # Python < 3.11
        import tomli as tomllib
    import snowdem as sd

    try:
        with open(args.config, "rb") as f:
            cfg = tomllib.load(f)
    except FileNotFoundError:
        raise FileNotFoundError(f"{args.config}: no such sweep config") from None
    except tomllib.TOMLDecodeError as e:
        raise ValueError(f"{args.config}: not valid TOML ({e})") from None
    known = {"store", "presets", "specs", "strain_rates", "temperatures_c", "modes", "processes", "test"}
    unknown = sorted(set(cfg) - known)
    if unknown:
        raise ValueError(f"{args.config}: unknown key(s) {', '.join(unknown)}; known: {', '.join(sorted(known))}")
    import inspect

    from .system import SYSTEM_OPTIONS

    allowed = (set(inspect.signature(sd.compression_test).parameters) - {"sample", "system_options", "progress"}
               | set(SYSTEM_OPTIONS))
    bad = sorted(set(cfg.get("test", {})) - allowed)
    if bad:
        raise ValueError(f"{args.config}: unknown key(s) in [test]: {', '.join(bad)}; known: {', '.join(sorted(allowed))}")
    specs = [sd.preset(p) for p in cfg.get("presets", [])] + [sd.SampleSpec.from_dict(s) for s in cfg.get("specs", [])]
    if not specs:
        raise ValueError(f"{args.config}: give 'presets' (names) or 'specs' (tables of SampleSpec fields)")
    df = sd.sweep(specs, strain_rates=cfg.get("strain_rates", [4e-3]), temperatures_c=cfg.get("temperatures_c", [-10.0]),
                  modes=cfg.get("modes", ["unconfined"]), store=cfg.get("store", "snowdem-sweep"),
                  processes=cfg.get("processes"), progress=not args.quiet, **cfg.get("test", {}))
    out = cfg.get("store", "snowdem-sweep").rstrip("/") + ".csv"
    df.to_csv(out, index=False)
    print(df.drop(columns=[c for c in df.columns if c.startswith("spec_")]).to_string())
    print(f"table written to {out}")
    return 0


def _cmd_plot(args):
    import os

    import snowdem as sd

    obj = sd.load(args.path)
    base = args.output or (args.path.rstrip("/").rsplit(".", 1)[0] + ".png")
    if isinstance(obj, sd.CompressionResult):
        fig = obj.plot()
    elif hasattr(obj, "columns"):
        fig = sd.plot_yield_vs_rate(obj)
    else:
        raise ValueError(f"{args.path}: nothing to plot in a sample file (use snowdem.plot_density_slice)")
    fig.savefig(base, dpi=120, bbox_inches="tight")
    print(f"plot written to {base}")
    return 0


def _cmd_validate(args):
    from . import validation

    level = "quick" if args.quick else "full"
    cases = args.case or None
    t0 = time.perf_counter()
    outcomes = validation.run(cases, level=level, store=args.store, processes=args.processes,
                              progress=not args.quiet)
    path = validation.write_report(outcomes, args.report, level=level, wall_time=time.perf_counter() - t0)
    for o in outcomes:
        print(f"  {o.status:5s} {o.case}: {o.ours} (gap {o.gap})")
    known = sum(o.status == "known deviation" for o in outcomes)
    print(f"{sum(o.passed for o in outcomes)} of {len(outcomes)} cases pass, {known} known deviations; "
          f"report written to {path}")
    return 0 if all(o.status != "fail" for o in outcomes) else 1


def _positive_float(name):
    def parse(text):
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a number, got {text!r}") from None
        if not v > 0:
            raise argparse.ArgumentTypeError(f"{name} must be > 0, got {text}")
        return v

    return parse


def build_parser():
    p = argparse.ArgumentParser(prog="snowdem", description="Discrete element modelling of snow")
    sub = p.add_subparsers(dest="command", required=True)

    d = sub.add_parser("demo", help="a small sample, one compression test and its plot (about a minute)")
    d.add_argument("--strain-rate", type=_positive_float("--strain-rate"), default=4e-3, help="1/s (default 4e-3)")
    d.add_argument("--temperature-c", type=float, default=-10.0, help="Celsius (default -10)")
    d.add_argument("--final-strain", type=_positive_float("--final-strain"), default=0.1)
    d.add_argument("--seed", type=int, default=1)
    d.add_argument("--output", default="snowdem-demo.png", help="PNG file for the stress-strain plot")
    d.add_argument("--quiet", action="store_true")
    d.set_defaults(func=_cmd_demo)

    r = sub.add_parser("run", help="one compression test of a preset or saved sample")
    src = r.add_mutually_exclusive_group()
    src.add_argument("--preset", default="small", help="sample preset (see snowdem.presets.names())")
    src.add_argument("--sample", help="HDF5 sample file written by Sample.save")
    r.add_argument("--mode", choices=("unconfined", "confined"), default="unconfined")
    r.add_argument("--strain-rate", type=_positive_float("--strain-rate"), default=4e-3)
    r.add_argument("--temperature-c", type=float, default=-10.0)
    r.add_argument("--final-strain", type=_positive_float("--final-strain"), default=0.3)
    r.add_argument("--record-every", type=_positive_float("--record-every"), default=0.002)
    r.add_argument("--time-scaling", default="auto", help="'auto' or a time scale S >= 1")
    r.add_argument("--seed", type=int, default=1)
    r.add_argument("--output", default="snowdem-run.json", help="result JSON (a PNG is written beside it)")
    r.add_argument("--quiet", action="store_true")
    r.set_defaults(func=_cmd_run)

    s = sub.add_parser("sweep", help="a sweep described by a TOML file (presets/specs x rates x temperatures x modes)")
    s.add_argument("config", help="TOML: store, presets or specs, strain_rates, temperatures_c, modes, processes, [test]")
    s.add_argument("--quiet", action="store_true")
    s.set_defaults(func=_cmd_sweep)

    pl = sub.add_parser("plot", help="plot a result file (stress-strain) or a sweep store (yield vs rate)")
    pl.add_argument("path")
    pl.add_argument("--output", help="PNG file (default: beside the input)")
    pl.set_defaults(func=_cmd_plot)
    v = sub.add_parser("validate", help="reproduce the paper's findings and compare with the literature; "
                                        "writes a markdown report with figures")
    v.add_argument("--quick", action="store_true",
                   help="small samples, time-scaled (about 1-5 min on 2 cores); default: the paper's samples (hours)")
    v.add_argument("--case", action="append", metavar="NAME",
                   help="run only this case (repeatable); names: " + ", ".join(_case_names()))
    v.add_argument("--store", default="validation-runs", help="directory of the runs (resumable)")
    v.add_argument("--report", default="validation-report.md", help="markdown report to write")
    v.add_argument("--processes", type=int, default=None, help="parallel runs (default: all cores)")
    v.add_argument("--quiet", action="store_true")
    v.set_defaults(func=_cmd_validate)
    return p


def _case_names():
    from .validation.cases import CASES

    return list(CASES)


def main(argv=None):
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except (ValueError, TypeError, FileNotFoundError) as e:
        print(f"snowdem {args.command}: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
