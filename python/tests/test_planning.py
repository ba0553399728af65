"""Planning on the stacking queries (every edge re-checked by the exact model), smoothing
and time parameterisation."""

import numpy as np
import pytest

import reach
from conftest import interpolate

PADDING = 0.005  # the planning model's, as in reach-planning's tests


def checkers(robot, scene, query):
    ignore = query["ignore_objects"]
    planning = reach.CollisionChecker(robot, scene, padding=PADDING, ignore=ignore)
    exact = reach.CollisionChecker(robot, scene, backend="parry", ignore=ignore)
    return planning, exact


def assert_valid(path, start, goal, exact):
    np.testing.assert_array_equal(path[0], start)
    np.testing.assert_array_equal(path[-1], goal)
    assert not exact.in_collision_batch(interpolate(path, 0.005)).any()


@pytest.mark.parametrize("planner", ["rrt-connect", "birrt", "hybrid"])
def test_hard_queries(robot, stacking, stacking_scene, planner):
    for query in (q for q in stacking["queries"] if q["hard"]):
        planning, exact = checkers(robot, stacking_scene, query)
        start, goal = np.array(query["start"]), np.array(query["goal"])
        for seed in range(2):
            path = planning.plan(start, goal, planner=planner, seed=seed, timeout=10.0)
            assert path.ndim == 2 and path.shape[1] == 7 and len(path) > 2, query["name"]
            assert_valid(path, start, goal, exact)
            assert planning.is_path_free(path)


def test_easy_queries_are_straight_lines(robot, stacking, stacking_scene):
    for query in (q for q in stacking["queries"] if not q["hard"]):
        planning, exact = checkers(robot, stacking_scene, query)
        start, goal = np.array(query["start"]), np.array(query["goal"])
        path = planning.plan(start, goal)
        assert len(path) == 2, query["name"]
        assert_valid(path, start, goal, exact)


def test_same_seed_same_path(robot, stacking, stacking_scene):
    query = next(q for q in stacking["queries"] if q["hard"])
    planning, _ = checkers(robot, stacking_scene, query)
    a = planning.plan(query["start"], query["goal"], seed=7, timeout=10.0)
    b = planning.plan(query["start"], query["goal"], seed=7, timeout=10.0)
    np.testing.assert_array_equal(a, b)


def test_smoothing_and_timing(robot, stacking, stacking_scene):
    query = next(q for q in stacking["queries"] if q["hard"])
    planning, exact = checkers(robot, stacking_scene, query)
    start, goal = np.array(query["start"]), np.array(query["goal"])
    path = planning.plan(start, goal, planner="rrt", seed=1, timeout=10.0)
    smooth = planning.smooth(path, seed=1, attempts=200)
    length = lambda p: np.linalg.norm(np.diff(p, axis=0), axis=1).sum()
    assert length(smooth) < length(path)
    assert_valid(smooth, start, goal, exact)

    vmax, amax = robot.velocity_limits, robot.acceleration_limits
    traj = reach.Trajectory(smooth, vmax, amax)
    assert traj.duration > 0 and traj.dof == 7
    times, q, v, a = traj.sample_uniform(0.002)
    assert times[0] == 0 and times[-1] == pytest.approx(traj.duration)
    np.testing.assert_allclose(q[0], start, atol=1e-12)
    np.testing.assert_allclose(q[-1], goal, atol=1e-12)
    np.testing.assert_allclose(v[[0, -1]], 0.0, atol=1e-12)
    assert (np.abs(v) <= vmax * (1 + 1e-9)).all() and (np.abs(a) <= amax * (1 + 1e-9)).all()
    # Velocities are the derivative of positions.
    np.testing.assert_allclose(np.gradient(q, times, axis=0)[1:-1], v[1:-1], atol=2e-2)
    # The timed path passes its waypoints at their times, and stays collision free.
    at, _, _ = traj.sample(traj.waypoint_times)
    np.testing.assert_allclose(at, traj.waypoints, atol=1e-12)
    assert not exact.in_collision_batch(q).any()
    one, vel, acc = traj.sample(0.5 * traj.duration)
    assert one.shape == vel.shape == acc.shape == (7,)
