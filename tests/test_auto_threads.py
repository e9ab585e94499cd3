"""The thread count of a System built with threads=0 (parallel.hpp, auto_threads): one thread per
1,000 grains, at least one, at most the OpenMP maximum -- a small sample's step is too short for
a second thread to pay (benchmarks/README.md, session 23). The results do not depend on it
(test_chunked_threads.py); these tests check the rule and that it is what a run uses and records."""
import os
import subprocess
import sys

import pytest

import snowdem as sd
from snowdem import _core

from bonded import cube_packing


def test_rule_against_its_formula():
    most = _core.max_threads()
    per = _core.grains_per_thread
    assert per == 1000
    for n in (0, 1, 147, per - 1, per, 2 * per - 1, 2 * per, 3 * per + 7, 10**6):
        assert _core.auto_threads(n) == max(1, min(most, n // per)), n


def test_rule_follows_omp_num_threads():
    # the maximum is the OpenMP runtime's: OMP_NUM_THREADS caps it (a fresh process reads it)
    code = "from snowdem import _core; print(_core.max_threads(), _core.auto_threads(10**6), _core.auto_threads(2500))"
    env = dict(os.environ, OMP_NUM_THREADS="3")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120, check=True)
    most, big, mid = map(int, out.stdout.split())
    if not _core.openmp:
        assert (most, big, mid) == (1, 1, 1)
    else:
        assert (most, big, mid) == (3, 3, 2)


@pytest.mark.parametrize("n_side", [5, 13])  # 125 and 2,197 grains: one thread, then two (on 2+ cores)
def test_a_system_uses_the_rule(n_side):
    pos, radii, _ = cube_packing(n_side)
    s, n = sd.Sample(pos, radii), len(radii)
    assert sd.System(s, temperature_c=-10).threads == _core.auto_threads(n)  # the rule, tested above
    assert sd.System(s, temperature_c=-10, threads=2).threads == 2  # an explicit count is kept
