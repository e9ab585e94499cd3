"""A checkpoint of the state version 5 (bond records with the three unused viscoplastic strains,
before session 12) and what that build computed after it: the fixture of
test_reliability.py::test_version_5_checkpoint_restores.

    PYTHONPATH=<a build of 676fc17> python -S tests/checkpoint_v5.py

wrote tests/data/checkpoint_v5.npz with the build of commit 676fc17 (checkpoint version 5): a
bonded 27-grain cube squeezed by a plate with creep sped up by the time scale, 300 steps, the
state saved, then 300 steps more and the grains' and bonds' state recorded.
"""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import snowdem as sd  # noqa: E402

from bonded import cube_packing, squeezed  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
FIXTURE = os.path.join(HERE, "data", "checkpoint_v5.npz")
STEPS = 300


def build():
    return squeezed(*cube_packing(n_side=3), speed=0.5, temperature_c=-5, dt=4e-7, time_scale=1e4)[0]


def record(s):
    b = s.bond_arrays()
    return {"positions": np.array(s.positions), "velocities": np.array(s.velocities),
            "angular_velocities": np.array(s.angular_velocities), "normal_stress": np.array(b["normal_stress"]),
            "shear_stress": np.array(b["shear_stress"]), "bending_stress": np.array(b["bending_stress"]),
            "viscoplastic_normal_strain": np.array(b["viscoplastic_normal_strain"]), "radius": np.array(b["radius"])}


def assert_runs_on_as_recorded(now, ref):
    """The fields recorded after the resume against the fixture's: to round-off of the field's
    scale, not bit for bit, since session 15's creep update (relax_cubic, bond.hpp) rounds otherwise
    than 676fc17's (measured: within 1e-12 of each field's largest value after the 300 steps; a
    field read into the wrong place differs by its whole size)."""
    for k, v in now.items():
        scale = np.max(np.abs(ref[k]))
        assert np.max(np.abs(v - ref[k])) <= 1e-9 * scale, (k, np.max(np.abs(v - ref[k])), scale)


def main():
    s = build()
    s.run(STEPS)
    state = np.frombuffer(s.save_state(), dtype=np.uint8)
    s.run(STEPS)
    np.savez_compressed(FIXTURE, state=state, **record(s))
    print(f"wrote {FIXTURE} ({state.size} bytes of state) with {sd.__file__}")


if __name__ == "__main__":
    main()
