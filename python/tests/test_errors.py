"""Bad input raises reach's typed exceptions with the crates' messages, never a crash."""

import numpy as np
import pytest

import reach
from conftest import NEUTRAL, SEED_Q


def test_hierarchy():
    for cls in (reach.KinematicsError, reach.IkError, reach.CollisionError, reach.PlanError):
        assert issubclass(cls, reach.ReachError)
    assert issubclass(reach.ShapeError, reach.InputError)
    assert issubclass(reach.InputError, ValueError) and issubclass(reach.InputError, reach.ReachError)
    assert issubclass(reach.DTypeError, TypeError) and issubclass(reach.DTypeError, reach.ReachError)


@pytest.mark.parametrize(
    "call",
    [
        lambda r: r.fk(np.zeros(6)),
        lambda r: r.fk(np.zeros((7, 1))),
        lambda r: r.fk_batch(np.zeros(7)),
        lambda r: r.fk_batch(np.zeros((3, 6))),
        lambda r: r.jacobian([0.0] * 8),
        lambda r: r.ik(np.eye(3)),
        lambda r: r.ik(np.eye(4), seed=np.zeros(3)),
        lambda r: r.ik_batch(np.zeros((2, 4, 3))),
        lambda r: r.ik_batch(np.stack([np.eye(4)] * 2), seeds=np.zeros((3, 7))),
        lambda r: r.fk([[0.0, 1.0], [2.0]]),
    ],
)
def test_wrong_shapes(robot, call):
    with pytest.raises(reach.ShapeError):
        call(robot)
    with pytest.raises(ValueError):
        call(robot)


@pytest.mark.parametrize("bad", [np.array(["a"] * 7), np.zeros(7, dtype=complex), [None] * 7])
def test_wrong_dtypes(robot, bad):
    with pytest.raises(reach.DTypeError, match="must hold real numbers"):
        robot.fk(bad)
    with pytest.raises(TypeError):
        robot.jacobian(bad)


def test_lists_ints_and_other_floats_are_accepted(robot):
    expected = robot.fk(NEUTRAL)
    np.testing.assert_array_equal(robot.fk(list(NEUTRAL)), expected)
    np.testing.assert_array_equal(robot.fk(NEUTRAL.astype(np.float32).astype(np.float64)), robot.fk(NEUTRAL.astype(np.float32)))
    np.testing.assert_array_equal(robot.fk(np.zeros(7, dtype=int)), robot.fk(np.zeros(7)))
    # A non-contiguous view.
    np.testing.assert_array_equal(robot.fk(np.stack([NEUTRAL, NEUTRAL], axis=1)[:, 0]), expected)


def test_nan_is_the_kinematics_message(robot):
    q = SEED_Q.copy()
    q[2] = np.nan
    with pytest.raises(reach.KinematicsError, match=r"^joint value 2 is NaN, not a finite number$"):
        robot.fk(q)
    with pytest.raises(reach.KinematicsError, match=r"^qs\[1\]: joint value 2 is NaN"):
        robot.fk_batch(np.stack([SEED_Q, q]))
    with pytest.raises(reach.KinematicsError):
        robot.jacobian(q)


def test_ik_errors(robot):
    skewed = np.eye(4)
    skewed[0, 1] = 0.1
    with pytest.raises(reach.IkError, match="^invalid target pose: the rotation is not orthonormal"):
        robot.ik(skewed)
    nan = np.eye(4)
    nan[0, 3] = np.nan
    with pytest.raises(reach.IkError, match="^invalid target pose: non-finite entry"):
        robot.ik(nan)
    with pytest.raises(reach.IkError, match=r"^targets\[1\]: invalid target pose"):
        robot.ik_batch(np.stack([np.eye(4), nan]))
    with pytest.raises(reach.IkError, match="^invalid seed"):
        robot.ik(robot.fk(NEUTRAL), seed=np.full(7, 9.0))
    bottom = np.eye(4)
    bottom[3, 0] = 1.0
    with pytest.raises(reach.InputError, match="last row"):
        robot.ik(bottom)
    # A huge timeout is no limit in practice, not an overflow.
    assert robot.ik(robot.fk(NEUTRAL), timeout=1e300)[1].success
    for bad in ({"tolerance": -1.0}, {"timeout": 0.0}, {"angle_tolerance": np.nan}):
        with pytest.raises(reach.InputError):
            robot.ik(np.eye(4), **bad)


def test_collision_and_planning_errors(robot):
    with pytest.raises(reach.CollisionError):
        reach.Scene().add_sphere("ball", -1.0, [0, 0, 0])
    scene = reach.Scene()
    scene.add_box("b", [0.1, 0.1, 0.1], [0.5, 0, 0.5])
    with pytest.raises(reach.CollisionError):
        scene.add_box("b", [0.1, 0.1, 0.1], [0.5, 0, 0.5])  # the name is taken
    with pytest.raises(reach.InputError):
        scene.add_box("c", [0.1, 0.1, 0.1], [0, 0, 0], rotation=2 * np.eye(3))
    with pytest.raises(reach.InputError, match="unknown backend"):
        reach.CollisionChecker(robot, scene, backend="voxels")
    ur5 = reach.Robot.from_urdf_string(
        __import__("conftest").REPO.joinpath("kinematics/robots/ur5.urdf").read_text(), "base_link", "ee_link"
    )
    with pytest.raises(reach.InputError, match="geometry"):
        reach.CollisionChecker(ur5, scene)
    checker = reach.CollisionChecker(robot, reach.Scene.stacking())
    with pytest.raises(reach.ShapeError):
        checker.in_collision_batch(np.zeros((4, 3)))
    hand_in_table = np.array([0.0, 1.7, 0.0, -0.3, 0.0, 2.0, 0.0])
    with pytest.raises(reach.PlanError, match=r"^the start state is invalid"):
        checker.plan(hand_in_table, NEUTRAL)
    outside = NEUTRAL.copy()
    outside[0] = 5.0
    with pytest.raises(reach.PlanError, match=r"outside"):
        checker.plan(NEUTRAL, outside)
    with pytest.raises(reach.InputError, match="unknown planner"):
        checker.plan(NEUTRAL, NEUTRAL, planner="prm")
    with pytest.raises(reach.PlanError, match="parameter"):
        checker.plan(NEUTRAL, NEUTRAL, resolution=-1.0)
    with pytest.raises(reach.PlanError):
        reach.Trajectory(np.array([NEUTRAL, SEED_Q]), np.zeros(7), np.ones(7))
    with pytest.raises(reach.PlanError):
        reach.Trajectory(np.array([NEUTRAL, SEED_Q]), np.ones(6), np.ones(7))
    traj = reach.Trajectory(np.array([NEUTRAL, SEED_Q]), np.ones(7), np.ones(7))
    with pytest.raises(reach.InputError):
        traj.sample_uniform(0.0)
    with pytest.raises(reach.InputError):
        traj.sample(np.nan)
