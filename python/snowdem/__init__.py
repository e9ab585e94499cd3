"""snowdem: discrete element modelling of snow.

Snow is modelled as ice grains joined by sintered bonds that deform elastically, creep, grow
and break, all depending on temperature (reference: "A discrete element framework for
modeling the mechanical behaviour of snow", Part II, Granular Matter, 2020).
"""
import os as _os

# The OpenMP threads of a step wait for each other several times a step. GCC's runtime spins
# 300,000 times before a waiting thread sleeps; beside other busy processes the spinning thread
# holds the core that the thread it waits for needs, and a 2-thread run fell up to 10x behind
# (session 16, 20,000 bonded grains beside two CPU-bound processes, 200 steps: 0.76-8.1 s, medians
# 3.4 and 4.5 s in two series; with 30,000 spins 0.41-1.9 s, medians 0.59 and 1.2 s; on a quiet
# host both 1.52e7 particle-steps/s; benchmarks/README.md). Set before libgomp is loaded (with
# _core), and only where the user has chosen neither the spin count nor a wait policy.
if "GOMP_SPINCOUNT" not in _os.environ and "OMP_WAIT_POLICY" not in _os.environ:
    _os.environ["GOMP_SPINCOUNT"] = "30000"

from ._core import __version__, build_info, Sample  # noqa: F401,E402
from . import ice  # noqa: F401
from .system import (  # noqa: F401
    Loader,
    NumericalInstabilityError,
    Physics,
    System,
    WallMaterial,
    physics_dict,
    wall_material,
)
from .sample import SampleSpec, Sample  # noqa: F401,E402  (the Python Sample, with its mould and spec)
from .generate import generate_sample, bond_network  # noqa: F401,E402
from . import presets  # noqa: F401,E402
from .presets import preset  # noqa: F401,E402
from .density import density_field, local_solid_fraction, plot_density_slice  # noqa: F401,E402
from .store import StoreError, load_sample, save_sample  # noqa: F401,E402
from .experiment import compression_test  # noqa: F401,E402
from .result import CompressionResult  # noqa: F401,E402
from .timescale import CreepIntervalWarning, TimeScalingWarning, choose_time_scaling, physics_rules  # noqa: F401,E402
from .plot import (plot_bond_network, plot_confined_stress_density, plot_strength_vs_bonding,  # noqa: F401,E402
                   plot_stress_strain, plot_yield_vs_rate)
from . import literature  # noqa: F401,E402
from .store import load, load_result, save_result, write_xdmf  # noqa: F401,E402
from .sweep import load_sweep, sweep, sweep_points, read_config as read_sweep_config  # noqa: F401,E402
