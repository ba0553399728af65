#!/usr/bin/env python3
"""reach's Python overhead: FK, IK and planning timings, beside roboticstoolbox-python's
when it is installed in the same interpreter.

    VENV/bin/python python/bench.py          # a table
    VENV/bin/python python/bench.py --json   # one JSON object

Keys: fk_us (one Panda FK call), numpy_zeros_4x4_us (one small numpy array, for scale),
fk_batch_10k_ms, ik_us (one solve of a random reachable target), ik_success_rate,
ik_batch_10k_ms (all cores), plan_stacking_median_ms (RRT-Connect on the 15 stacking queries,
3 seeds each, sphere model padded 5 mm; twelve are straight lines, so
plan_stacking_hard_median_ms gives the median of the three hard ones too). All wall times;
cpu_fk_us, cpu_fk_batch_10k_ms, cpu_ik_us and cpu_ik_batch_10k_ms are the same calls' CPU
time (summed over a batch's threads), which other jobs on a shared machine inflate far less,
and load_average_1min the load they ran under. With roboticstoolbox-python: rtb_fk_us,
rtb_fk_batch_10k_ms, rtb_ik_us, rtb_ik_success_rate (its `ik_LM`, default options).
"""

import argparse
import json
import os
import pathlib
import statistics
import sys
import time

import numpy as np

import reach

DATA = pathlib.Path(__file__).parent / "tests" / "data" / "stacking_queries.json"


# The CPU time this process used (all its threads), beside the wall time: on a machine other
# jobs load, the wall time of a call includes the time the scheduler gave them, its CPU time
# does not (a batch's CPU time is summed over its threads, rayon's idle spinning included).
CPU = {}


def best_per_call(fn, calls, repeats=5, key=None):
    """Seconds per call: the best of `repeats` runs of `calls` calls (the best CPU time
    per call goes to CPU[key])."""
    best, best_cpu = float("inf"), float("inf")
    for _ in range(repeats):
        t, c = time.perf_counter(), time.process_time()
        for _ in range(calls):
            fn()
        best = min(best, (time.perf_counter() - t) / calls)
        best_cpu = min(best_cpu, (time.process_time() - c) / calls)
    if key:
        CPU[key] = best_cpu
    return best


def best_once(fn, repeats=5, key=None):
    best, best_cpu = float("inf"), float("inf")
    for _ in range(repeats):
        t, c = time.perf_counter(), time.process_time()
        fn()
        best = min(best, time.perf_counter() - t)
        best_cpu = min(best_cpu, time.process_time() - c)
    if key:
        CPU[key] = best_cpu
    return best


def random_targets(robot, n, seed):
    rng = np.random.default_rng(seed)
    qs = rng.uniform(robot.lower_limits, robot.upper_limits, (n, robot.dof))
    return qs, robot.fk_batch(qs)


def ours():
    robot = reach.Robot.panda()
    q = np.array([0.3, -0.5, 0.2, -2.0, 0.1, 1.8, 0.4])
    out = {"fk_us": best_per_call(lambda: robot.fk(q), 20000, key="fk") * 1e6}
    # The cost of making one small numpy array here, for scale (fk makes one and reads one).
    out["numpy_zeros_4x4_us"] = best_per_call(lambda: np.zeros((4, 4)), 20000) * 1e6
    qs, targets = random_targets(robot, 10000, 0)
    out["fk_batch_10k_ms"] = best_once(lambda: robot.fk_batch(qs), repeats=10, key="fk_batch") * 1e3

    # The targets as separate (4, 4) arrays made beforehand, as roboticstoolbox's below:
    # slicing a row out of the stack costs about as much as a small solve.
    single = list(targets[:2000])
    t, c = time.perf_counter(), time.process_time()
    reports = [robot.ik(target)[1] for target in single]
    out["ik_us"] = (time.perf_counter() - t) / len(single) * 1e6
    CPU["ik"] = (time.process_time() - c) / len(single)
    out["ik_success_rate"] = sum(r.success for r in reports) / len(single)
    out["ik_batch_10k_ms"] = best_once(lambda: robot.ik_batch(targets), repeats=3, key="ik_batch") * 1e3
    _, ok = robot.ik_batch(targets)
    out["ik_batch_success_rate"] = float(ok.mean())
    out["plan_stacking_median_ms"], out["plan_stacking_hard_median_ms"] = plan_median(robot)
    out["cores"] = os.cpu_count()
    out["cpu_fk_us"] = CPU["fk"] * 1e6
    out["cpu_fk_batch_10k_ms"] = CPU["fk_batch"] * 1e3
    out["cpu_ik_us"] = CPU["ik"] * 1e6
    out["cpu_ik_batch_10k_ms"] = CPU["ik_batch"] * 1e3
    out["load_average_1min"] = os.getloadavg()[0]
    return out


def plan_median(robot):
    queries = json.loads(DATA.read_text())["queries"]
    scene = reach.Scene.stacking()
    times, hard = [], []
    for query in queries:
        checker = reach.CollisionChecker(
            robot, scene, padding=0.005, ignore=query["ignore_objects"]
        )
        for seed in range(3):
            t = time.perf_counter()
            checker.plan(query["start"], query["goal"], seed=seed, timeout=10.0)
            times.append(time.perf_counter() - t)
            if query["hard"]:
                hard.append(times[-1])
    return statistics.median(times) * 1e3, statistics.median(hard) * 1e3


def roboticstoolbox():
    """roboticstoolbox-python's figures on the same inputs, or None when not installed."""
    try:
        import roboticstoolbox as rtb
    except ImportError:
        return None
    panda = rtb.models.Panda()
    q = np.array([0.3, -0.5, 0.2, -2.0, 0.1, 1.8, 0.4])
    out = {"rtb_fk_us": best_per_call(lambda: panda.fkine(q), 2000) * 1e6}
    robot = reach.Robot.panda()
    qs, targets = random_targets(robot, 10000, 0)
    out["rtb_fk_batch_10k_ms"] = best_once(lambda: panda.fkine(qs), repeats=2) * 1e3
    # Its tool frame differs from reach's (our tool point is 0.103 m past the hand): solve
    # for its own FK of the same joint values.
    poses = [panda.fkine(qq).A for qq in qs[:300]]
    successes, t = 0, time.perf_counter()
    for pose in poses:
        successes += bool(panda.ik_LM(pose).success)
    out["rtb_ik_us"] = (time.perf_counter() - t) / len(poses) * 1e6
    out["rtb_ik_success_rate"] = successes / len(poses)
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args()
    figures = ours()
    peer = roboticstoolbox()
    if peer is None:
        note = "roboticstoolbox-python is not installed in this interpreter: reach's figures alone"
        figures["roboticstoolbox"] = None
    else:
        figures.update(peer)
        note = None
    if args.json:
        print(json.dumps(figures))
        return
    rows = [
        ("FK, one call (us)", "fk_us", 1.0),
        ("FK, batch of 10,000 (ms)", "fk_batch_10k_ms", 2.0),
        ("IK, one solve (us)", "ik_us", 5.0),
        ("IK success rate", "ik_success_rate", None),
        ("IK, batch of 10,000 (ms)", "ik_batch_10k_ms", 20.0),
        ("plan, stacking median (ms)", "plan_stacking_median_ms", None),
        ("plan, 3 hard queries median (ms)", "plan_stacking_hard_median_ms", None),
    ]
    print(f"{'':34} {'reach':>10} {'goal':>8} {'roboticstoolbox':>16}")
    for label, key, goal in rows:
        peer_value = figures.get("rtb_" + key)
        peer_text = f"{peer_value:16.3f}" if peer_value is not None else f"{'-':>16}"
        goal_text = f"{goal:8.1f}" if goal is not None else f"{'':8}"
        print(f"{label:34} {figures[key]:10.3f} {goal_text} {peer_text}")
    print(f"({figures['cores']} cores, load average {figures['load_average_1min']:.1f}; numpy.zeros((4, 4)) takes {figures['numpy_zeros_4x4_us']:.3f} us here)")
    print(
        "CPU time (this process, all threads): FK {cpu_fk_us:.3f} us, fk_batch {cpu_fk_batch_10k_ms:.3f} ms, "
        "IK {cpu_ik_us:.3f} us, ik_batch {cpu_ik_batch_10k_ms:.3f} ms".format(**figures)
    )
    if note:
        print(note)


if __name__ == "__main__":
    sys.exit(main())
