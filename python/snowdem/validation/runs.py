"""The compression tests the validation cases need, at two levels of effort.

quick: the 147-grain 'small' cylinder (30 x 30 mm), time-scaled to an effective rate of
       QUICK_EFFECTIVE_RATE (about a minute a run on one core); the scaling lowers brittle
       strengths by about 6.5 % on average and a single sample scatters by about 5 % besides
       (validation/scaling_bias.py at 0.55 1/s, docs/numerics.md), so quick results are checked
       for the shape of the findings, not for magnitudes.
full:  the paper's 70 x 80 mm cylinders (2,100-3,000 grains) with the automatic, accurate
       time scaling (hours per run: see validation/README.md).
Runs are sweep points: they run in parallel, land in a store as they finish, and a stopped
validation resumes without redoing finished runs.
"""
from ..presets import preset

QUICK_EFFECTIVE_RATE = 0.5  # 1/s; inertial number ~1e-3 on the small sample at 100 kPa
#: particle-steps a full-level run may take: enough for the accurate automatic scaling (I = 7.5e-5,
#: about 2.2e10 particle-steps for 30 % strain on the 408 kg/m^3 paper sample). With the default
#: budget (2e9) the slow rates would be capped at an effective 0.55 1/s, ~6.5 % low in brittle
#: yield (docs/numerics.md, speed against accuracy).
FULL_BUDGET = 3e10
LEVELS = ("quick", "full")

_FULL_PRESET = {(408, 3.0, 0.5): "paper_408", (408, 3.5, 0.5): "paper_408_nb35", (408, 4.0, 0.9): "paper_408_nb40",
                (511, 3.5, 0.5): "paper_511", (580, 3.5, 0.5): "paper_580"}


def spec_for(level, density=408.0, coordination=3.0, bond_ratio=0.5, seed=1):
    """The sample spec of a run: the paper's cylinder (full) or the small one (quick)."""
    if level == "full":
        name = _FULL_PRESET.get((round(density), coordination, bond_ratio))
        if name:
            return preset(name, seed=seed)
        return preset("paper_408", density=density, coordination=coordination, bond_ratio=bond_ratio, seed=seed)
    return preset("small", density=density, coordination=coordination, bond_ratio=bond_ratio, seed=seed)


def point(level, *, strain_rate, temperature_c, final_strain, mode="unconfined", record_every=None,
          snapshot_strains=(), **spec_kw):
    """One sweep point (a dict) for a validation run."""
    if level not in LEVELS:
        raise ValueError(f"level = {level!r} is not known: choose from {', '.join(LEVELS)}")
    extra = {}
    if level == "quick":
        scaling = max(1.0, QUICK_EFFECTIVE_RATE / strain_rate)
    else:
        scaling = "auto"
        extra["budget"] = FULL_BUDGET
    if record_every is None:
        # fine enough to resolve a brittle peak at ~0.1 % strain (the load-cell mean smooths it)
        record_every = min(5e-5, final_strain / 200) if final_strain <= 0.05 else final_strain / 1000
    return {"spec": spec_for(level, **spec_kw).to_dict(), "mode": mode, "strain_rate": float(strain_rate),
            "temperature_c": float(temperature_c), "final_strain": float(final_strain),
            "record_every": float(record_every), "snapshot_strains": [float(s) for s in snapshot_strains],
            "time_scaling": scaling, **extra}
