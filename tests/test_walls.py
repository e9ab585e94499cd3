"""Walls: plate forces and the confining cylinder."""
import numpy as np
import pytest

import snowdem as sd


@pytest.mark.parametrize("law", ["ice", "hertz"])
def test_grain_resting_on_plate_reports_its_weight(law):
    r = 2.48e-3
    s = sd.Sample(np.array([[0.0, 0.0, r]]), np.array([r]))
    sysm = sd.System(s, contact_law=law, temperature_c=-10, local_damping=0.3)
    plate = sysm.add_plate((0, 0, 0), (0, 0, 1))
    sysm.run(40_000)
    weight = sysm.masses[0] * 9.81
    F = sysm.wall_force(plate)
    assert F[2] == pytest.approx(-weight, rel=1e-3)  # grains push the plate down
    assert abs(F[0]) < 1e-12 and abs(F[1]) < 1e-12
    assert np.linalg.norm(sysm.velocities[0]) < 1e-4


def test_column_on_plate_carries_total_weight():
    r = 2.48e-3
    pos = np.array([[0, 0, r + 2 * r * k * 1.0001] for k in range(5)])
    s = sd.Sample(pos, np.full(5, r))
    sysm = sd.System(s, contact_law="hertz", temperature_c=-10, local_damping=0.3, friction=0.5)
    plate = sysm.add_plate((0, 0, 0), (0, 0, 1))
    sysm.run(60_000)
    assert -sysm.wall_force(plate)[2] == pytest.approx(sysm.masses.sum() * 9.81, rel=1e-3)


@pytest.mark.parametrize("law", ["ice", "hertz"])
def test_grain_thrown_at_cylinder_stays_inside(law):
    r, Rc = 2.48e-3, 0.02
    s = sd.Sample(np.array([[0.0, 0.0, 0.0]]), np.array([r]))
    sysm = sd.System(s, contact_law=law, temperature_c=-10, gravity=(0, 0, 0))
    cyl = sysm.add_confining_cylinder((0, 0, 0), (0, 0, 1), Rc, friction=0.2)
    sysm.velocities[0] = [0.7, 0.5, 0.1]
    peak = 0.0
    while sysm.time < 0.1:  # about four crossings of the cylinder
        sysm.run(100)
        rho = np.hypot(*sysm.positions[0, :2])
        peak = max(peak, rho)
        assert rho + r < Rc + 0.05 * r  # overlap with the wall stays small
    assert peak + r > Rc - 1e-4  # it did reach the wall
    assert sysm.wall_contacts(cyl) in (0, 1)


def test_plate_inside_sample_is_refused():
    r = 2.5e-3
    s = sd.Sample(np.array([[0, 0, 0.0], [0, 0, 3 * r]]), np.full(2, r))
    sysm = sd.System(s, temperature_c=-10)
    with pytest.raises(ValueError, match="cuts into the sample"):
        sysm.add_plate((0, 0, 1.5 * r), (0, 0, 1))


def test_cylinder_too_small_is_refused():
    r = 2.5e-3
    s = sd.Sample(np.array([[0, 0, 0.0], [0.01, 0, 0]]), np.full(2, r))
    sysm = sd.System(s, temperature_c=-10)
    with pytest.raises(ValueError, match="does not contain grain"):
        sysm.add_confining_cylinder((0, 0, 0), (0, 0, 1), 0.011)


@pytest.mark.parametrize("threads", [1, 2])
def test_grain_in_the_corner_of_two_walls_carries_its_weight_on_both(threads):
    # gravity tilted towards the cylinder: the grain rests on the floor plate and on the
    # cylinder at once, so two walls' slots of one grain are summed in the same gather
    r, Rc, tilt = 2.48e-3, 0.02, 0.3
    g = 9.81 * np.array([np.sin(tilt), 0.0, -np.cos(tilt)])
    s = sd.Sample(np.array([[Rc - r, 0.0, r]]), np.array([r]))
    sysm = sd.System(s, contact_law="hertz", temperature_c=-10, local_damping=0.3, friction=0.5,
                     gravity=tuple(g), threads=threads)
    floor = sysm.add_plate((0, 0, 0), (0, 0, 1))
    cyl = sysm.add_confining_cylinder((0, 0, 0), (0, 0, 1), Rc, friction=0.5)
    sysm.run(40_000)
    weight = sysm.masses[0] * g
    F_floor, F_cyl = np.asarray(sysm.wall_force(floor)), np.asarray(sysm.wall_force(cyl))
    assert sysm.wall_contacts(floor) == 1 and sysm.wall_contacts(cyl) == 1
    assert np.linalg.norm(sysm.velocities[0]) < 1e-4
    # the walls together hold the weight, each a large part of it (friction shares it out)
    assert F_floor + F_cyl == pytest.approx(weight, rel=1e-3, abs=1e-6 * np.linalg.norm(weight))
    assert F_floor[2] < 0.5 * weight[2] and F_cyl[0] > 0.5 * weight[0]


def test_grains_between_two_walls_do_not_depend_on_the_thread_count():
    r, Rc = 2.48e-3, 0.02
    xy = np.array([(x, y) for x in np.arange(-Rc, Rc, 2.05 * r) for y in np.arange(-Rc, Rc, 2.05 * r)])
    xy = xy[np.hypot(xy[:, 0], xy[:, 1]) + r < Rc - 2.05 * r]
    ring = Rc - 1.001 * r  # and a ring of grains all but touching the cylinder
    angles = np.arange(0.0, 2 * np.pi, 2.1 * r / ring)[:-1]
    xy = np.vstack([xy, ring * np.column_stack([np.cos(angles), np.sin(angles)])])
    pos = np.vstack([np.column_stack([xy, np.full(len(xy), r * (1.01 + 2.05 * k))]) for k in range(3)])
    s = sd.Sample(pos, np.full(len(pos), r))
    states = []
    for threads in (1, 2):
        sysm = sd.System(s, contact_law="hertz", temperature_c=-10, local_damping=0.1, friction=0.5,
                         gravity=(3.0, 1.0, -9.81), threads=threads)
        floor = sysm.add_plate((0, 0, 0), (0, 0, 1))
        cyl = sysm.add_confining_cylinder((0, 0, 0), (0, 0, 1), Rc, friction=0.5)
        sysm.run(20_000)
        assert sysm.wall_contacts(floor) > 0 and sysm.wall_contacts(cyl) > 0
        states.append((sysm.positions.copy(), sysm.velocities.copy(), np.asarray(sysm.wall_force(floor)),
                       np.asarray(sysm.wall_force(cyl))))
    for a, b in zip(*states):
        assert np.array_equal(a, b)
