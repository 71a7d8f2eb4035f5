"""The vector env reuses the last observation's wrapped angle for the next reward: same bits as
computing it afresh, and neither editing a returned observation nor assigning ``state`` fools it."""

import numpy as np

from qlearn_edu.continuous import ContinuousVectorEnv, Pendulum


def _run(mutate_obs: bool, steps: int = 400, seed: int = 3):
    pend = Pendulum()
    env = ContinuousVectorEnv(pend, num_envs=16, dt=0.05, episode_seconds=4.0)
    obs, _ = env.reset(seed=seed, options={"state": [0.0, 8.0]})  # spinning: the angle leaves [-pi, pi)
    rng = np.random.default_rng(seed)
    rewards, fresh, spun = [], [], False
    for _ in range(steps):
        s = env.state.copy()
        a = rng.integers(3, size=16)
        if mutate_obs:
            obs[:] = 0.0  # the caller scribbles on the observation it was given
        obs, r, *_ = env.step(a)
        rewards.append(r)
        spun = spun or bool(np.any(np.abs(s[:, 0]) > 2 * np.pi))
        fresh.append(pend.step_actions(s, a, 0.05)[1])  # angle_normalize computed from the state
    assert spun  # the wrap was exercised beyond one turn
    return np.array(rewards), np.array(fresh)


def test_rewards_equal_fresh_computation_bit_for_bit():
    rewards, fresh = _run(mutate_obs=False)
    assert np.array_equal(rewards, fresh)
    rewards2, _ = _run(mutate_obs=True)
    assert np.array_equal(rewards2, rewards)


def test_assigning_state_is_seen_by_the_next_reward():
    pend = Pendulum()
    env = ContinuousVectorEnv(pend, num_envs=4, dt=0.05, episode_seconds=10.0)
    env.reset(seed=0)
    env.step(np.zeros(4, dtype=np.int64))
    s = np.array([[7.0, 0.5], [-7.0, -1.0], [np.pi, 0.0], [0.1, 2.0]])  # two angles beyond pi
    env.state = s.copy()
    a = np.array([0, 1, 2, 1])
    _, r, *_ = env.step(a)
    assert np.array_equal(r, pend.step_actions(s, a, 0.05)[1])
    assert r[0] == -(((7.0 + np.pi) % (2 * np.pi) - np.pi) ** 2 + 0.1 * 0.25 + 0.001 * 4.0) * 0.05
