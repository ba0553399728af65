"""Forward kinematics, Jacobian and limits against DESIGN.md's Panda facts."""

import numpy as np
import pytest

import reach
from conftest import NEUTRAL, REPO, SEED_Q


def test_fk_at_the_seed_configuration(robot):
    pose = robot.fk(SEED_Q)
    assert pose.shape == (4, 4) and pose.dtype == np.float64
    np.testing.assert_allclose(pose[:3, 3], [0.5545, 0.0, 0.5215], atol=1e-9)
    np.testing.assert_allclose(pose[:3, :3], np.diag([1.0, -1.0, -1.0]), atol=1e-9)
    np.testing.assert_array_equal(pose[3], [0.0, 0.0, 0.0, 1.0])


def test_limits_are_franka_s(robot):
    assert robot.dof == 7 and len(robot.joint_names) == 7
    np.testing.assert_allclose(
        robot.lower_limits, [-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973]
    )
    np.testing.assert_allclose(
        robot.upper_limits, [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973]
    )
    np.testing.assert_allclose(robot.velocity_limits, [2.175] * 4 + [2.61] * 3)
    assert robot.within_limits(NEUTRAL) and not robot.within_limits(SEED_Q * 0)


def test_fk_batch_equals_single_calls(robot):
    rng = np.random.default_rng(1)
    qs = rng.uniform(robot.lower_limits, robot.upper_limits, (50, 7))
    batch = robot.fk_batch(qs)
    assert batch.shape == (50, 4, 4)
    for q, pose in zip(qs, batch):
        np.testing.assert_array_equal(robot.fk(q), pose)
    assert robot.fk_batch(np.zeros((0, 7))).shape == (0, 4, 4)


def test_jacobian_matches_finite_differences(robot):
    q = np.array([0.3, -0.5, 0.2, -2.0, 0.1, 1.8, 0.4])
    j = robot.jacobian(q)
    assert j.shape == (6, 7)
    h = 1e-6
    for k in range(7):
        dq = np.zeros(7)
        dq[k] = h
        a, b = robot.fk(q - dq), robot.fk(q + dq)
        np.testing.assert_allclose((b[:3, 3] - a[:3, 3]) / (2 * h), j[:3, k], atol=1e-6)
        # The angular column: the skew part of dR R^T.
        w = (b[:3, :3] - a[:3, :3]) / (2 * h) @ robot.fk(q)[:3, :3].T
        np.testing.assert_allclose([w[2, 1], w[0, 2], w[1, 0]], j[3:, k], atol=1e-6)


def test_a_urdf_robot():
    path = REPO / "kinematics" / "robots" / "ur5.urdf"
    ur5 = reach.Robot.from_urdf(path, "base_link", "ee_link")
    assert ur5.dof == 6
    same = reach.Robot.from_urdf_string(path.read_text(), "base_link", "ee_link")
    q = np.array([0.1, -1.2, 1.0, -0.5, 0.3, 0.2])
    np.testing.assert_array_equal(ur5.fk(q), same.fk(q))
    # The Panda's URDF to its flange (link 8, where the hand sits): 0.103 m above the tool point.
    panda = reach.Robot.from_urdf(REPO / "kinematics" / "robots" / "panda.urdf", "panda_link0", "panda_link8")
    flange = panda.fk(SEED_Q)
    np.testing.assert_allclose(flange[:3, 3], [0.5545, 0.0, 0.5215 + 0.103], atol=1e-9)


def test_unknown_link_is_a_kinematics_error():
    path = REPO / "kinematics" / "robots" / "ur5.urdf"
    with pytest.raises(reach.KinematicsError, match="no link named `nowhere`"):
        reach.Robot.from_urdf(path, "base_link", "nowhere")


def test_fk_batch_reads_any_layout(robot):
    """Strided, Fortran-order and integer input give the poses of contiguous float64."""
    rng = np.random.default_rng(5)
    qs = rng.uniform(robot.lower_limits, robot.upper_limits, (40, 7))
    expected = robot.fk_batch(qs)
    np.testing.assert_array_equal(robot.fk_batch(np.asfortranarray(qs)), expected)
    np.testing.assert_array_equal(robot.fk_batch(qs[::2]), expected[::2])
    np.testing.assert_array_equal(robot.fk_batch(qs.tolist()), expected)
    whole = np.round(qs).astype(np.int64)
    np.testing.assert_array_equal(robot.fk_batch(whole), robot.fk_batch(whole.astype(float)))
    assert expected.flags.c_contiguous and expected.flags.writeable


def test_fk_results_are_independent(robot):
    """Each call returns a new array: changing one leaves the next call's result alone."""
    first = robot.fk(SEED_Q)
    first[:] = 0.0
    np.testing.assert_allclose(robot.fk(SEED_Q)[:3, 3], [0.5545, 0.0, 0.5215], atol=1e-9)
    strided = np.stack([SEED_Q, NEUTRAL], axis=1)[:, 0]
    assert not strided.flags.c_contiguous
    np.testing.assert_array_equal(robot.fk(strided), robot.fk(SEED_Q))
