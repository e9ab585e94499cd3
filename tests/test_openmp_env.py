"""The OpenMP runtime's spin count that snowdem sets on import (python/snowdem/__init__.py): its
threads spin 30,000 times, not GCC's 300,000, before they sleep, unless the user chose a spin
count or a wait policy. Checked in the runtime itself: libgomp prints the values it took when
OMP_DISPLAY_ENV is set."""
import os
import subprocess
import sys

import pytest


def _runtime_settings(**env_vars):
    env = {k: v for k, v in os.environ.items() if k not in ("GOMP_SPINCOUNT", "OMP_WAIT_POLICY")}
    env.update(env_vars, OMP_DISPLAY_ENV="verbose")
    out = subprocess.run([sys.executable, "-c", "import snowdem"], env=env, capture_output=True, text=True,
                         timeout=120, check=True)
    lines = [ln.strip() for ln in out.stderr.splitlines() if "GOMP_SPINCOUNT" in ln or "OMP_WAIT_POLICY" in ln]
    if not lines:
        pytest.skip("this OpenMP runtime does not display its settings (not libgomp)")
    return lines


def test_spin_count_lowered_by_default():
    assert "GOMP_SPINCOUNT = '30000'" in _runtime_settings()


def test_users_spin_count_kept():
    assert "GOMP_SPINCOUNT = '123'" in _runtime_settings(GOMP_SPINCOUNT="123")


def test_users_wait_policy_kept():
    # an active wait policy means spinning without end: libgomp's own count, not ours
    lines = _runtime_settings(OMP_WAIT_POLICY="ACTIVE")
    assert "OMP_WAIT_POLICY = 'ACTIVE'" in lines
    assert "GOMP_SPINCOUNT = '30000'" not in lines
