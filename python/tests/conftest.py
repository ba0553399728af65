"""Shared fixtures: the Panda, the stacking queries (tests/data) and their scene."""

import json
import pathlib

import numpy as np
import pytest

import reach

DATA = pathlib.Path(__file__).parent / "data"
REPO = pathlib.Path(__file__).resolve().parents[2]

# DESIGN.md's Panda facts.
SEED_Q = np.array([0.0, 0.0, 0.0, -np.pi / 2, 0.0, np.pi / 2, np.pi / 4])
NEUTRAL = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])


@pytest.fixture(scope="session")
def robot():
    return reach.Robot.panda()


@pytest.fixture(scope="session")
def stacking():
    return json.loads((DATA / "stacking_queries.json").read_text())


def scene_from_json(objects):
    """The stacking scene built through the Python API from the file's objects."""
    scene = reach.Scene()
    for o in objects:
        if o["type"] == "box":
            assert o["euler_xyz"] == [0.0, 0.0, 0.0]
            scene.add_box(o["name"], o["half_extents"], o["center"])
        else:
            scene.add_cylinder(o["name"], o["radius"], o["length"], o["center"], axis=o["axis"])
    return scene


@pytest.fixture(scope="session")
def stacking_scene(stacking):
    return scene_from_json(stacking["scene"]["objects"])


def interpolate(path, step):
    """States along every edge of `path` at most `step` rad apart, ends included."""
    states = [path[0]]
    for a, b in zip(path[:-1], path[1:]):
        n = max(1, int(np.ceil(np.linalg.norm(b - a) / step)))
        s = np.arange(1, n + 1)[:, None] / n
        states.extend(a + s * (b - a))
    return np.array(states)
