"""The bond update, the pairs' contacts, the drift and the gather run in chunks of fixed size that
the threads share out as they go (cpp/include/snowdem/chunks.hpp): a thread done with its own run
of chunks takes the others' last ones. Which thread runs which chunk changes from run to run;
nothing else may. Every bond, pair and grain writes only its own rows, and each chunk's sums go
to the chunk's own slot and are added in chunk order (the walls' contacts likewise, in fixed
chunks of each wall's candidates), so the state is bit-identical for any thread count, and so are
the ledger's entries summed over the chunks (creep, fracture, the gather's global damping, the
contacts' friction, damping and plastic work, the applied loads' work) -- which with the static
split of the threads before were grouped by thread and differed in the last digits.
"""
import numpy as np
import pytest

from bonded import cube_packing, squeezed

STATE = ("positions", "velocities", "angular_velocities", "forces", "torques")
BOND_STATE = ("normal_stress", "shear_stress", "torsion_stress", "bending_stress", "radius", "intact")
# summed chunk by chunk (bond_forces.cpp, forces.cpp)
CHUNK_SUMS = ("dissipated_creep", "dissipated_fracture", "dissipated_global_damping", "dissipated_friction",
              "dissipated_contact_damping")


def _squeezed_cube(threads):
    # 1,728 grains and 2,271 bonds: 7 chunks of grains (256) and 5 of bonds (512), so that with 2
    # and 3 threads some runs of chunks are stolen from; weak bonds that break, creep sped up by
    # the time scale, Cundall damping for the gather's sums
    pos, radii, bonds = cube_packing(n_side=12)
    system, _ = squeezed(pos, radii, bonds, speed=2.0, temperature_c=-5, threads=threads, dt=4e-7,
                         tensile_strength=2e4, compressive_strength=2e5, time_scale=1e3, local_damping=0.05)
    system.run(400)
    return system


def test_chunks_shared_out_among_threads_give_the_same_bits():
    ref = _squeezed_cube(1)
    assert len(ref.positions) > 6 * 256 and ref.bond_counts()["intact"] + ref.bond_counts()["broken"] > 4 * 512
    assert ref.bond_counts()["broken"] > 50  # the fracture bookkeeping ran in several chunks
    ref_bonds, ref_energy = ref.bond_arrays(), ref.energy()
    assert all(ref_energy[k] > 0.0 for k in CHUNK_SUMS)
    for threads in (2, 3, 2):  # twice with 2: the chunks need not go to the same threads
        system = _squeezed_cube(threads)
        for k in STATE:
            assert np.array_equal(np.asarray(getattr(system, k)), np.asarray(getattr(ref, k))), (threads, k)
        bonds = system.bond_arrays()
        for k in BOND_STATE:
            assert np.array_equal(bonds[k], ref_bonds[k]), (threads, k)
        energy = system.energy()
        for k in CHUNK_SUMS:
            assert energy[k] == ref_energy[k], (threads, k, energy[k] - ref_energy[k])


@pytest.mark.parametrize("n_side", [2, 3])
def test_fewer_chunks_than_threads(n_side):
    # 8 or 27 grains, one chunk each of grains and bonds: the threads with no run of their own
    # find nothing to take, and the result is the one-thread result
    pos, radii, bonds = cube_packing(n_side=n_side)
    runs = []
    for threads in (1, 3):
        system, _ = squeezed(pos, radii, bonds, speed=2.0, temperature_c=-5, threads=threads, dt=4e-7,
                             time_scale=1e3)
        system.run(200)
        runs.append((np.array(system.positions), system.bond_arrays()["normal_stress"],
                     system.energy()["dissipated_creep"]))
    assert runs[1][2] > 0.0
    assert np.array_equal(runs[0][0], runs[1][0]) and np.array_equal(runs[0][1], runs[1][1])
    assert runs[0][2] == runs[1][2]


def test_applied_loads_and_the_ice_contact_law_give_the_same_sums_on_any_thread_count():
    # the drift's external work and the ice law's plastic dissipation, summed chunk by chunk: an
    # unbonded 1,728-grain cube (7 chunks of grains) under a downward load on every grain, squeezed
    # between plates, with the ice contact law
    pos, radii, _ = cube_packing(n_side=12)
    runs = []
    for threads in (1, 2, 3):
        system, _ = squeezed(pos, radii, np.zeros((0, 2), int), speed=2.0, temperature_c=-5, threads=threads,
                             dt=4e-7, contact_law="ice")
        system.external_forces[:] = (0.0, 0.0, -1e-3)
        system.run(400)
        runs.append((np.array(system.positions), system.energy()))
    ref_pos, ref_energy = runs[0]
    assert ref_energy["external_work"] > 0.0 and ref_energy["dissipated_plastic"] > 0.0
    for pos_t, energy in runs[1:]:
        assert np.array_equal(pos_t, ref_pos)
        for k in ("external_work", "dissipated_plastic", "dissipated_friction", "dissipated_contact_damping"):
            assert energy[k] == ref_energy[k], (k, energy[k] - ref_energy[k])
