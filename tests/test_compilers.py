"""The package built by other compilers gives the same bits (slow: each case builds the module).

snowdem is built where researchers are: GCC 11 is the compiler of Ubuntu 22.04 and RHEL 9 (its
vector extensions lack __builtin_shufflevector, which GCC 12 and Clang have: see
cpp/include/snowdem/vector_shuffle.hpp), Clang that of macOS and of many clusters' toolchains.
For each such compiler found on this machine, the package is installed from this checkout the way
a user would (``CXX=... pip install .``) into a temporary directory, and a squeezed bonded cube
(breaking bonds, creep, the vector bond kernel the CPU runs) is run there and here. Every kernel
repeats the scalar kernel's operations in order, without FMA contraction, and the rest of the core
is built for plain x86-64, so the two builds must agree bit for bit -- not within a tolerance.

Run with ``python -m pytest -m slow tests/test_compilers.py``; a compiler not installed is skipped
with the package that provides it on Debian.
"""
import json
import os
import shutil
import site
import subprocess
import sys

import numpy as np
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
HERE = os.path.dirname(os.path.abspath(__file__))

# (case, candidate executables, the Debian package that provides one)
COMPILERS = [
    ("gcc-11", ["g++-11"], "g++-11"),
    ("clang", ["clang++", "clang++-16", "clang++-15", "clang++-14"], "clang-14 libomp-14-dev"),
]

# The run compared: tests/test_chunked_threads.py's cube, shorter. Prints the build and the kernel.
RUN = r"""
import json, sys
import numpy as np
sys.path.insert(0, {here!r})
from bonded import cube_packing, squeezed
import snowdem
pos, radii, bonds = cube_packing(n_side=10)
system, _ = squeezed(pos, radii, bonds, speed=2.0, temperature_c=-5, threads=1, dt=4e-7,
                     tensile_strength=2e4, compressive_strength=2e5, time_scale=1e3)
system.run(400)
b = system.bond_arrays()
np.savez(sys.argv[1], positions=np.asarray(system.positions), velocities=np.asarray(system.velocities),
         angular_velocities=np.asarray(system.angular_velocities),
         **{{k: b[k] for k in ("normal_stress", "shear_stress", "torsion_stress", "bending_stress", "radius", "intact")}})
print(json.dumps({{"file": snowdem.__file__, "build": snowdem._core.build_info, "kernel": system.bond_kernel,
                  "broken": int(system.bond_counts()["broken"])}}))
"""


def _python_env(prefix_dirs):
    # -S keeps an editable install's import hook from shadowing the build under test; the
    # site-packages directories (numpy) go on the path after it, by hand
    env = dict(os.environ, OMP_NUM_THREADS="1")
    env["PYTHONPATH"] = os.pathsep.join(list(prefix_dirs) + site.getsitepackages())
    return env


def _run_here(tmp_path, prefix_dirs, name):
    out = tmp_path / f"{name}.npz"
    flags = ["-S"] if prefix_dirs else []
    env = _python_env(prefix_dirs) if prefix_dirs else dict(os.environ, OMP_NUM_THREADS="1")
    done = subprocess.run([sys.executable, *flags, "-c", RUN.format(here=HERE), str(out)], env=env,
                          capture_output=True, text=True, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1]), np.load(out)


@pytest.mark.slow
@pytest.mark.parametrize("case,candidates,package", COMPILERS, ids=[c[0] for c in COMPILERS])
def test_other_compilers_build_the_same_bits(tmp_path, case, candidates, package):
    compiler = next((c for c in candidates if shutil.which(c)), None)
    if compiler is None:
        pytest.skip(f"none of {candidates} installed (Debian: apt-get install {package})")
    target = tmp_path / "site"
    env = dict(os.environ, CXX=compiler)
    # a fresh build directory, so nothing of the installed build is reused
    env["SKBUILD_BUILD_DIR"] = str(tmp_path / "build")
    subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "--quiet", "--target", str(target), ROOT],
                   env=env, check=True, capture_output=True, text=True)

    other, other_state = _run_here(tmp_path, [str(target)], case)
    ours, our_state = _run_here(tmp_path, [], "installed")
    assert other["file"].startswith(str(target)), other  # the new build ran, not the installed one
    family = "Clang" if case == "clang" else "GNU 11."
    assert family in other["build"] and "simd_bonds=ON" in other["build"], other["build"]
    assert other["kernel"] == ours["kernel"], (other, ours)
    assert ours["broken"] > 0 and other["broken"] == ours["broken"]
    for key in our_state.files:
        assert np.array_equal(other_state[key], our_state[key]), (case, key)
