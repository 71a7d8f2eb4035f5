"""evaluate_snapshots: checkpoints scored in one lockstep pass give evaluate()'s numbers bit for bit."""

import numpy as np
import pytest

from qlearn_edu.continuous import ContinuousGrid, ContinuousVectorEnv, Pendulum
from qlearn_edu.continuous.controllers import zero_torque_controller
from qlearn_edu.continuous.features import TileCoding
from qlearn_edu.continuous.starts import grid_starts, pendulum_starts
from qlearn_edu.learning.continuous_evaluation import evaluate, evaluate_snapshots, snapshot
from qlearn_edu.learning.continuous_training import train
from qlearn_edu.learning.linear_learners import AdvantageLearner, QLearner


def _checkpointed(system, dt, tiles, seconds, checkpoints, seed):
    """Q-learning and advantage updating trained together; snapshots before training (all
    weights equal: every greedy choice is a tie, so the tie-breaking draws decide) and at each checkpoint."""
    feats = TileCoding.for_system(system, tiles, 4)
    A = system.n_actions
    q = QLearner(feats, A, dt=dt, gamma=system.gamma, alpha=0.1, runs=3, n_envs=4, explorer=0.2)
    au = AdvantageLearner(feats, A, dt=dt, gamma=system.gamma, alpha_v=0.3, alpha_a=1.0, runs=2, n_envs=4)
    learners = [q, au]
    env = ContinuousVectorEnv(system, num_envs=q.n_lanes + au.n_lanes, dt=dt, episode_seconds=2.0)
    frozen = [[snapshot(lr) for lr in learners]]
    train(
        env,
        learners,
        seconds=seconds,
        seed=seed,
        checkpoints=checkpoints,
        on_checkpoint=lambda _t: frozen.append([snapshot(lr) for lr in learners]),
    )
    return learners, frozen


@pytest.mark.parametrize(
    "system, dt, starts, tiles",
    [(Pendulum(), 0.02, pendulum_starts(), (6, 5)), (ContinuousGrid(), 0.1, grid_starts(), (4, 3))],
    ids=["pendulum", "room with terminals"],
)
def test_fused_scores_equal_one_evaluate_per_checkpoint(system, dt, starts, tiles):
    _, frozen = _checkpointed(system, dt, tiles, 3.0, (1.0, 2.0, 3.0), seed=5)
    assert len(frozen) == 4
    fused = evaluate_snapshots(system, dt, frozen, starts, seconds=3.0, seed=11)
    assert len(fused) == len(frozen)
    for ev, policies in zip(fused, frozen, strict=True):
        one = evaluate(system, dt, policies, starts, seconds=3.0, seed=11)
        for got, want in zip(ev.reward_rate + ev.discounted, one.reward_rate + one.discounted, strict=True):
            assert got.shape == want.shape
            assert np.array_equal(got, want)
    # the checkpoints differ (the test is not comparing one policy with itself)
    first, last = fused[0].discounted + fused[0].reward_rate, fused[-1].discounted + fused[-1].reward_rate
    assert not all(np.array_equal(a, b) for a, b in zip(first, last, strict=True))


def test_snapshot_is_frozen_and_controllers_fall_back_to_one_call_each():
    pend = Pendulum()
    learners, frozen = _checkpointed(pend, 0.02, (6, 5), 1.0, (1.0,), seed=2)
    q, au = learners
    assert np.array_equal(frozen[-1][0].w, q.w) and np.array_equal(frozen[-1][1].v, au.v)
    before = frozen[-1][0].w.copy()
    q.w += 1.0  # learning on after the snapshot does not move it
    assert np.array_equal(frozen[-1][0].w, before)
    zero = zero_torque_controller(pend)
    assert snapshot(zero) is zero
    lists = [[zero, *frozen[0]], [zero, *frozen[1]]]
    starts = pendulum_starts()
    mixed = evaluate_snapshots(pend, 0.02, lists, starts, seconds=1.0, seed=3)
    for ev, policies in zip(mixed, lists, strict=True):
        one = evaluate(pend, 0.02, policies, starts, seconds=1.0, seed=3)
        assert all(np.array_equal(a, b) for a, b in zip(ev.discounted, one.discounted, strict=True))
    assert evaluate_snapshots(pend, 0.02, [], starts, seconds=1.0, seed=3) == []


@pytest.mark.parametrize(
    "snapshots, message",
    [
        ("x", "snapshots must be a list of policy lists"),
        (5, "snapshots must be a list of policy lists"),
        ([zero_torque_controller(Pendulum())], r"snapshots\[0\] must be a list of learners or controllers"),
        (
            [[1]],
            r"snapshots\[0\]\[0\] must be a learner \(QLearner, AdvantageLearner\) or a Controller, got int",
        ),
    ],
)
def test_malformed_snapshots_are_refused_by_name(snapshots, message):
    with pytest.raises(TypeError, match=message):
        evaluate_snapshots(Pendulum(), 0.05, snapshots, pendulum_starts(), seconds=1.0, seed=0)
    with pytest.raises(TypeError, match="policies"):
        evaluate(Pendulum(), 0.05, "x", pendulum_starts(), seconds=1.0, seed=0)
