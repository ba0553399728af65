"""IK round trips, failures with their report, and ik_batch against ik."""

import numpy as np
import pytest

import reach
from conftest import NEUTRAL as NEUTRAL_Q


def random_qs(robot, n, seed):
    rng = np.random.default_rng(seed)
    margin = 0.05 * (robot.upper_limits - robot.lower_limits)
    return rng.uniform(robot.lower_limits + margin, robot.upper_limits - margin, (n, robot.dof))


def test_round_trips(robot):
    for q in random_qs(robot, 40, 2):
        target = robot.fk(q)
        solution, report = robot.ik(target, timeout=None)
        assert report.success and bool(report), report
        assert robot.within_limits(solution)
        reached = robot.fk(solution)
        assert np.linalg.norm(reached[:3, 3] - target[:3, 3]) <= 1e-5
        angle = np.arccos(np.clip((np.trace(reached[:3, :3].T @ target[:3, :3]) - 1) / 2, -1, 1))
        assert angle <= 1e-5 and report.position_error <= 1e-5


def test_tolerance_and_seed_are_used(robot):
    q = random_qs(robot, 1, 3)[0]
    solution, report = robot.ik(robot.fk(q), seed=q, tolerance=1e-9)
    assert report.success and report.position_error <= 1e-9
    # From the answer itself as the seed, the solver returns a configuration at that pose.
    np.testing.assert_allclose(robot.fk(solution), robot.fk(q), atol=1e-8)


def test_unreachable_target_gives_none_and_the_report(robot):
    target = np.eye(4)
    target[:3, 3] = [3.0, 0.0, 0.5]
    solution, report = robot.ik(target, timeout=0.002)
    assert solution is None and not report.success
    assert report.position_error > 1.0 and report.iterations > 0
    assert "success=False" in repr(report)


def test_batch_equals_single_calls(robot):
    qs = random_qs(robot, 30, 4)
    targets = robot.fk_batch(qs)
    far = np.eye(4)
    far[:3, 3] = [3.0, 0.0, 0.5]
    targets = np.concatenate([targets, far[None]])
    solutions, ok = robot.ik_batch(targets, timeout=None)
    assert solutions.shape == (31, 7) and ok.dtype == np.bool_
    assert ok[:30].all() and not ok[30] and np.isnan(solutions[30]).all()
    for target, q in zip(targets[:30], solutions[:30]):
        single, report = robot.ik(target, timeout=None)
        np.testing.assert_allclose(single, q, atol=1e-12)
    # One seed per target.
    per_target, ok2 = robot.ik_batch(targets[:30], seeds=qs, timeout=None)
    assert ok2.all()
    for target, q, seed in zip(targets[:30], per_target, qs):
        single, _ = robot.ik(target, seed=seed, timeout=None)
        np.testing.assert_allclose(single, q, atol=1e-12)


def test_generic_solver_on_a_urdf_robot():
    from conftest import REPO

    ur5 = reach.Robot.from_urdf(REPO / "kinematics" / "robots" / "ur5.urdf", "base_link", "ee_link")
    q = np.array([0.1, -1.2, 1.0, -0.5, 0.3, 0.2])
    solution, report = ur5.ik(ur5.fk(q), timeout=None)
    assert report.success
    np.testing.assert_allclose(ur5.fk(solution), ur5.fk(q), atol=1e-5)


def test_threads_share_a_robot(robot):
    """A batch in one thread (GIL released) while another thread solves and checks: both
    get the answers they get alone."""
    import threading

    qs = random_qs(robot, 2000, 8)
    targets = robot.fk_batch(qs)
    alone, _ = robot.ik_batch(targets, timeout=None)
    result = {}
    worker = threading.Thread(target=lambda: result.update(batch=robot.ik_batch(targets, timeout=None)))
    worker.start()
    for target in targets[:200]:
        single, report = robot.ik(target, timeout=None)
        assert report.success
        np.testing.assert_allclose(robot.fk(single), target, atol=1e-5)
    worker.join()
    np.testing.assert_array_equal(result["batch"][0], alone)


def half_turn_targets():
    """Gripper-down targets whose rotations are half turns and near them (trace near -1),
    and the tool spun about its axis over a range: every branch of a matrix-to-quaternion
    conversion."""
    down = np.diag([1.0, -1.0, -1.0])
    targets = []
    for angle in [0.0, 1e-9, 0.5, np.pi / 2, np.pi - 1e-9, np.pi, -2.5]:
        c, s = np.cos(angle), np.sin(angle)
        spin = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        target = np.eye(4)
        target[:3, :3] = down @ spin
        target[:3, 3] = [0.45, 0.1, 0.35]
        targets.append(target)
    return np.stack(targets)


def test_half_turn_targets_are_reached(robot):
    for target in half_turn_targets():
        solution, report = robot.ik(target, timeout=None)
        assert report.success, (target, report)
        np.testing.assert_allclose(robot.fk(solution), target, atol=2e-5)


def test_nearly_orthonormal_rotations(robot):
    """reach-ik's threshold (|R^T R - I| <= 1e-6): just inside is solved (to the rotation it
    is nearest), just outside is its error."""
    target = robot.fk(NEUTRAL_Q)
    inside = target.copy()
    inside[0, 0] *= 1 + 4e-7
    solution, report = robot.ik(inside, timeout=None)
    assert report.success
    np.testing.assert_allclose(robot.fk(solution), target, atol=1e-5)
    outside = target.copy()
    outside[0, 0] *= 1 + 4e-6
    with pytest.raises(reach.IkError, match="not orthonormal"):
        robot.ik(outside)
    with pytest.raises(reach.IkError, match=r"^targets\[1\]: invalid target pose"):
        robot.ik_batch(np.stack([target, outside]))


def test_batch_reads_any_layout_and_dtype(robot):
    """Non-contiguous views, Fortran order, lists and float32 seeds are converted; the
    answers are those of contiguous float64 input."""
    qs = random_qs(robot, 20, 11)
    targets = robot.fk_batch(qs)
    expected, ok = robot.ik_batch(targets, seeds=qs, timeout=None)
    assert ok.all()
    strided = np.swapaxes(np.swapaxes(targets, 1, 2).copy(), 1, 2)
    assert not strided.flags.c_contiguous
    fortran_seeds = np.asfortranarray(qs)
    got, _ = robot.ik_batch(strided, seeds=fortran_seeds, timeout=None)
    np.testing.assert_array_equal(got, expected)
    got, _ = robot.ik_batch(targets.tolist(), seeds=qs.tolist(), timeout=None)
    np.testing.assert_array_equal(got, expected)
    # One (4, 4) target is a batch of one.
    one, ok_one = robot.ik_batch(targets[0], timeout=None)
    assert one.shape == (1, 7) and ok_one.shape == (1,) and ok_one[0]
    np.testing.assert_array_equal(one[0], robot.ik(targets[0], timeout=None)[0])
    # Every row of the output is the solver's own (a view of nothing the caller holds).
    assert got.flags.c_contiguous and got.flags.writeable


def test_empty_batch(robot):
    qs, ok = robot.ik_batch(np.zeros((0, 4, 4)))
    assert qs.shape == (0, 7) and ok.shape == (0,) and ok.dtype == np.bool_


def test_first_invalid_target_is_reported(robot):
    targets = np.stack([robot.fk(NEUTRAL_Q)] * 12)
    targets[7, 0, 1] = 0.3  # not a rotation
    targets[9, 3, 0] = 1.0  # not a pose
    with pytest.raises(reach.IkError, match=r"^targets\[7\]: invalid target pose"):
        robot.ik_batch(targets)
    targets[3, 3, 2] = 2.0
    with pytest.raises(reach.InputError, match=r"^targets\[3\]: the last row"):
        robot.ik_batch(targets)


def test_batch_equals_single_calls_with_the_generic_solver():
    """A chain that is no Panda (Levenberg-Marquardt with restarts, one clone per thread's
    chunk): the batch gives each single call's answer."""
    from conftest import REPO

    ur5 = reach.Robot.from_urdf(REPO / "kinematics" / "robots" / "ur5.urdf", "base_link", "ee_link")
    qs = random_qs(ur5, 12, 21)
    targets = ur5.fk_batch(qs)
    batch, ok = ur5.ik_batch(targets, timeout=None)
    assert batch.shape == (12, 6)
    for target, q, solved in zip(targets, batch, ok):
        single, report = ur5.ik(target, timeout=None)
        assert solved == report.success
        if solved:
            np.testing.assert_array_equal(single, q)
            np.testing.assert_allclose(ur5.fk(q), target, atol=1e-5)
