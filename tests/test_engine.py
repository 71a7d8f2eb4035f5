"""The engine with one run is the readable loop, bit for bit, for every rule; its bookkeeping holds with many.

Each single-run loop (Q-learning, SARSA, expected SARSA, Watkins's / Peng's / naive Q(lambda),
SARSA(lambda)) and ``run_batch`` / ``run_lambda_batch`` with ``runs=1`` and the same seed must give
identical arrays: Q, visit counts, returns, discounted returns, lengths and how episodes ended.
The one-step methods are checked on both engine paths (NumPy lockstep, ``scalar_below=0``, and the
scalar path), on a world with random slips, several start states and a time limit, so that every
random draw (starts, outcomes, exploration, ties) is exercised.
"""

from __future__ import annotations

import numpy as np
import pytest

from qlearn_edu import FiniteMDP, GridWorld, value_iteration
from qlearn_edu._fast import GreedyPicker, kth_greedy
from qlearn_edu.exploration import epsilon_greedy
from qlearn_edu.learning import (
    expected_sarsa,
    naive_q_lambda,
    peng_q_lambda,
    q_learning,
    run_batch,
    run_lambda_batch,
    sarsa,
    sarsa_lambda,
    watkins_q_lambda,
)

ONE_STEP = {"q_learning": q_learning, "sarsa": sarsa, "expected_sarsa": expected_sarsa}
LAMBDA = {"watkins": watkins_q_lambda, "peng": peng_q_lambda, "naive": naive_q_lambda, "sarsa": sarsa_lambda}
FIELDS = ("Q", "visits", "returns", "discounted_returns", "lengths", "terminated")


@pytest.fixture(scope="module")
def slippery():
    """BookGrid with slip noise 0.2, started uniformly from three states (random starts)."""
    mdp = GridWorld("BookGrid", noise=0.2).mdp
    start = np.zeros(mdp.n_states)
    start[[0, 1, 4]] = [0.5, 0.25, 0.25]
    return FiniteMDP(mdp.P, mdp.R, mdp.gamma, mdp.terminal, start=start)


def assert_same(single, batch):
    for name in FIELDS:
        np.testing.assert_array_equal(getattr(single, name), getattr(batch, name)[0], err_msg=name)


@pytest.mark.parametrize("method", list(ONE_STEP))
@pytest.mark.parametrize("alpha", [0.3, "visits", "sample-average", "deterministic"])
@pytest.mark.parametrize("scalar_below", [0, 24])
def test_one_step_engine_of_one_run_is_the_loop(slippery, method, alpha, scalar_below):
    kw = dict(episodes=40, alpha=alpha, epsilon=0.3, max_steps=15, seed=7)
    single = ONE_STEP[method](slippery, **kw)
    batch = run_batch(slippery, runs=1, method=method, scalar_below=scalar_below, **kw)
    assert_same(single, batch)
    assert single.terminated.any() and not single.terminated.all()  # both endings occurred
    assert len(np.unique(np.nonzero(single.visits)[0])) > 5  # many states visited: not a trivial run


@pytest.mark.parametrize("method", list(LAMBDA))
@pytest.mark.parametrize("trace", ["accumulating", "replacing"])
@pytest.mark.parametrize("alpha", [0.3, "visits"])
def test_lambda_engine_of_one_run_is_the_loop(slippery, method, trace, alpha):
    kw = dict(episodes=25, lam=0.7, epsilon=lambda k: 0.5 / (1 + k / 10), trace=trace, max_steps=12, seed=11)
    single = LAMBDA[method](slippery, alpha=alpha, **kw)
    batch = run_lambda_batch(slippery, runs=1, method=method, alpha=alpha, **kw)
    assert_same(single, batch)
    assert single.terminated.any() and not single.terminated.all()


def test_the_comparison_has_power(slippery):
    """A different seed, or a different step size, changes the arrays: equality above is not vacuous."""
    kw = dict(episodes=40, epsilon=0.3, max_steps=15)
    single = q_learning(slippery, alpha=0.3, seed=7, **kw)
    assert not np.array_equal(single.Q, run_batch(slippery, runs=1, alpha=0.3, seed=8, **kw).Q[0])
    assert not np.array_equal(single.Q, run_batch(slippery, runs=1, alpha=0.31, seed=7, **kw).Q[0])


def test_a_generator_seed_gives_the_same_stream_as_its_int():
    mdp = GridWorld("BridgeGrid").mdp
    a = run_batch(mdp, runs=1, episodes=20, seed=np.random.default_rng(5))
    b = q_learning(mdp, episodes=20, seed=np.random.default_rng(5))
    np.testing.assert_array_equal(a.Q[0], b.Q)


@pytest.mark.parametrize("scalar_below", [0, 5, 1000])
def test_bookkeeping_of_many_runs_on_every_path(slippery, scalar_below):
    """Every run does all its episodes; visits count every step; returns are sums of rewards."""
    out = run_batch(
        slippery, runs=12, episodes=9, alpha=0.5, epsilon=0.2, max_steps=20, seed=1, scalar_below=scalar_below
    )
    assert np.all(out.lengths >= 1)
    np.testing.assert_array_equal(out.visits.sum(axis=(1, 2)), out.lengths.sum(axis=1))
    assert np.all(out.lengths <= 20) and np.all(out.terminated | (out.lengths == 20))  # else cut at the limit
    assert out.terminated.any() and not out.terminated.all()
    live = ~slippery.terminal
    assert np.all(out.Q[:, ~live] == 0.0) and np.any(out.Q[:, live] != 0.0)


def test_lanes_refill_with_runs_not_yet_started():
    """With 3 lanes for 10 runs each run still does all its episodes and learns Q* exactly."""
    mdp = GridWorld("MitchellGrid").mdp
    exact = value_iteration(mdp).Q
    out = run_batch(
        mdp, runs=10, episodes=300, alpha="deterministic", epsilon=1.0, seed=3, lanes=3, scalar_below=0
    )
    assert np.all(out.lengths >= 1)
    np.testing.assert_array_equal(out.Q, np.broadcast_to(exact, out.Q.shape))
    lam = run_lambda_batch(mdp, runs=6, episodes=30, method="watkins", lam=0.5, alpha=0.5, seed=0, lanes=4)
    assert np.all(lam.lengths >= 1)
    np.testing.assert_array_equal(lam.visits.sum(axis=(1, 2)), lam.lengths.sum(axis=1))


def test_q_history_is_the_same_on_both_paths_for_one_run():
    mdp = GridWorld("BookGrid", noise=0.2).mdp
    kw = dict(runs=1, episodes=30, alpha=0.3, epsilon=0.2, seed=4, record_Q_at=[5, 17, 30])
    vector = run_batch(mdp, scalar_below=0, **kw)
    scalar = run_batch(mdp, **kw)
    np.testing.assert_array_equal(vector.Q_history, scalar.Q_history)
    np.testing.assert_array_equal(scalar.Q_history[:, -1], scalar.Q)
    assert not np.array_equal(scalar.Q_history[:, 0], scalar.Q_history[:, 1])


def test_engine_arguments_are_checked():
    mdp = GridWorld("MitchellGrid").mdp
    with pytest.raises(ValueError, match="method must be one of 'q_learning', 'sarsa', 'expected_sarsa'"):
        run_batch(mdp, runs=1, episodes=1, method="watkins")
    with pytest.raises(ValueError, match="lanes must be an integer"):
        run_batch(mdp, runs=2, episodes=1, lanes=0)
    with pytest.raises(ValueError, match="scalar_below must be an integer"):
        run_batch(mdp, runs=2, episodes=1, scalar_below=-1)
    with pytest.raises(ValueError, match=r"epsilon must have shape \(3\), got \(2,\)"):
        run_batch(mdp, runs=3, episodes=1, epsilon=[0.1, 0.2])


@pytest.mark.parametrize("A", [1, 2, 3, 4, 5, 8, 11])
def test_the_engines_greedy_picker_is_the_running_count_rule(A):
    """Every tie pattern (or many, for 11 actions) and uniforms at the edges of each interval."""
    rng = np.random.default_rng(A)
    if A <= 8:
        codes = np.arange(1, 1 << A)
        q = np.where((codes[:, None] >> np.arange(A)) & 1 == 1, 2.0, 1.0)
    else:
        q = rng.integers(0, 2, size=(3000, A)).astype(float)
    q = np.repeat(q, 6, axis=0)
    edges = np.array(
        [0.0, np.nextafter(0.5, 0.0), 0.5, np.nextafter(2 / 3, 0.0), 0.2, np.nextafter(1.0, 0.0)]
    )
    u = np.resize(edges, q.shape[0])
    np.testing.assert_array_equal(GreedyPicker(A)(q, u), kth_greedy(q, u))
    nan_row = np.full((1, A), np.nan)
    assert GreedyPicker(A)(nan_row, np.array([0.7]))[0] == 0  # no greedy action: action 0


@pytest.mark.parametrize("A", [3, 4, 11])
def test_the_engines_epsilon_greedy_is_the_documented_batch_rule(A):
    """GreedyPicker.epsilon_greedy (the engine's act) gives exploration.epsilon_greedy's actions for
    the same uniforms: explore rows take floor(u_pick A), the others the k-th greedy action."""
    q = np.random.default_rng(A).integers(0, 2, size=(4000, A)).astype(float)
    eps = np.where(np.arange(4000) % 2 == 0, 0.3, 0.0)
    want = epsilon_greedy(q, eps, np.random.default_rng(9))
    u_explore, u_pick = np.random.default_rng(9).random((2, 4000))
    got = GreedyPicker(A).epsilon_greedy(q, eps, u_explore, u_pick)
    np.testing.assert_array_equal(got, want)
    assert (u_explore < eps).sum() > 500  # both branches are exercised
