"""Collision on the stacking queries: starts and goals free, the hard queries' straight lines
blocked, the easy ones free; batch equals single calls; the scene built from the file equals
the built-in one."""

import numpy as np
import pytest

import reach
from conftest import NEUTRAL, interpolate


def checker(robot, scene, query=None, backend="parry", padding=0.0):
    ignore = query["ignore_objects"] if query else []
    return reach.CollisionChecker(robot, scene, backend=backend, padding=padding, ignore=ignore)


def test_starts_and_goals_are_free_and_hard_lines_blocked(robot, stacking, stacking_scene):
    for query in stacking["queries"]:
        exact = checker(robot, stacking_scene, query)
        spheres = checker(robot, stacking_scene, query, backend="spheres", padding=0.005)
        start, goal = np.array(query["start"]), np.array(query["goal"])
        for q in (start, goal):
            assert not exact.in_collision(q) and not spheres.in_collision(q), query["name"]
        line = interpolate(np.array([start, goal]), 0.005)
        blocked = exact.in_collision_batch(line).any()
        assert blocked == query["hard"], query["name"]


def test_the_file_s_scene_is_the_built_in_one(robot, stacking_scene):
    assert len(stacking_scene) == 14 and "turntable_disc" in stacking_scene.names
    a, b = checker(robot, stacking_scene), checker(robot, reach.Scene.stacking())
    qs = np.random.default_rng(5).uniform(robot.lower_limits, robot.upper_limits, (300, 7))
    ours, builtin = a.in_collision_batch(qs), b.in_collision_batch(qs)
    np.testing.assert_array_equal(ours, builtin)
    assert 0 < ours.sum() < len(qs)  # both outcomes occur


def test_batch_equals_single_calls(robot, stacking_scene):
    for backend in ("spheres", "parry"):
        c = checker(robot, stacking_scene, backend=backend)
        qs = np.random.default_rng(6).uniform(robot.lower_limits, robot.upper_limits, (100, 7))
        batch = c.in_collision_batch(qs)
        assert batch.dtype == np.bool_ and batch.shape == (100,)
        np.testing.assert_array_equal(batch, [c.in_collision(q) for q in qs])


def test_distance_and_contacts(robot, stacking_scene):
    c = checker(robot, stacking_scene)
    d = c.distance(NEUTRAL)
    assert d is not None and 0.0 < d < 0.5
    hand_in_table = np.array([0.0, 1.7, 0.0, -0.3, 0.0, 2.0, 0.0])
    assert c.in_collision(hand_in_table) and c.distance(hand_in_table) <= 0.0


def test_shapes_block_where_they_are(robot):
    """A sphere, box or cylinder put on the tool point collides; moved away it does not."""
    tool = robot.fk(NEUTRAL)[:3, 3]
    for add in (
        lambda s, c: s.add_sphere("x", 0.05, c),
        lambda s, c: s.add_box("x", [0.05, 0.05, 0.05], c),
        lambda s, c: s.add_cylinder("x", 0.05, 0.1, c, axis=[1.0, 0.0, 0.0]),
    ):
        for centre, hit in ((tool, True), (tool + [0.0, 0.0, 0.6], False)):
            scene = reach.Scene()
            add(scene, centre)
            assert checker(robot, scene).in_collision(NEUTRAL) == hit


def test_disabling_an_object(robot):
    scene = reach.Scene()
    scene.add_sphere("ball", 0.05, robot.fk(NEUTRAL)[:3, 3])
    c = checker(robot, scene)
    assert c.in_collision(NEUTRAL)
    c.set_object_enabled("ball", False)
    assert not c.in_collision(NEUTRAL)
    assert not checker(robot, scene, {"ignore_objects": ["ball"]}).in_collision(NEUTRAL)
    with pytest.raises(reach.CollisionError):
        c.set_object_enabled("no such object", False)
