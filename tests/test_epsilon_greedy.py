"""Epsilon-greedy: exact action probabilities, uniform ties, a seeded statistical test."""

from __future__ import annotations

import numpy as np
import pytest

from qlearn_edu.exploration import epsilon_greedy, epsilon_greedy_probs, greedy_action, pick_greedy

# chi-square critical values at false-alarm rate 1e-3
CHI2_CRIT_1E3 = {1: 10.83, 2: 13.82, 3: 16.27}


def test_exact_probabilities_with_ties():
    q = np.array([1.0, 3.0, 3.0, 0.0])
    p = epsilon_greedy_probs(q, 0.3)
    # random branch 0.3/4 each; greedy branch 0.7 split over the two tied maxima
    np.testing.assert_allclose(p, [0.075, 0.425, 0.425, 0.075])
    np.testing.assert_allclose(epsilon_greedy_probs(q, 0.0), [0, 0.5, 0.5, 0])
    np.testing.assert_allclose(epsilon_greedy_probs(q, 1.0), [0.25] * 4)


def test_batched_probabilities():
    Q = np.array([[0.0, 1.0], [2.0, 2.0]])
    p = epsilon_greedy_probs(Q, np.array([0.2, 0.5]))
    np.testing.assert_allclose(p, [[0.1, 0.9], [0.5, 0.5]])


def test_sampling_matches_exact_probabilities():
    """20000 seeded draws, chi-square goodness of fit with 3 dof at false-alarm rate 1e-3."""
    q = np.array([1.0, 3.0, 3.0, 0.0])
    rng = np.random.default_rng(123)
    n = 20_000
    draws = np.array([epsilon_greedy(q, 0.3, rng) for _ in range(n)])
    counts = np.bincount(draws, minlength=4)
    expected = n * epsilon_greedy_probs(q, 0.3)
    chi2 = float(((counts - expected) ** 2 / expected).sum())
    assert chi2 < CHI2_CRIT_1E3[3]
    # The test has power against the known mistakes:
    first_index = np.array([0.075, 0.775, 0.075, 0.075]) * n  # argmax tie-breaking
    excluding_greedy = np.array([0.1, 0.4, 0.4, 0.1]) * n  # random branch over non-greedy only
    for wrong in (first_index, excluding_greedy):
        assert ((counts - wrong) ** 2 / wrong).sum() > CHI2_CRIT_1E3[3]


def test_batched_sampling_matches():
    rng = np.random.default_rng(7)
    Q = np.tile([2.0, 2.0, 1.0], (30_000, 1))
    a = epsilon_greedy(Q, 0.1, rng)
    assert a.shape == (30_000,)
    counts = np.bincount(a, minlength=3)
    expected = 30_000 * epsilon_greedy_probs(Q[0], 0.1)
    assert ((counts - expected) ** 2 / expected).sum() < CHI2_CRIT_1E3[2]


def test_greedy_ties_are_uniform():
    rng = np.random.default_rng(1)
    picks = np.array([greedy_action(np.zeros(3), rng) for _ in range(9000)])
    counts = np.bincount(picks, minlength=3)
    assert ((counts - 3000) ** 2 / 3000).sum() < CHI2_CRIT_1E3[2]


def test_reproducible_and_returns_int():
    a = [epsilon_greedy(np.array([0.0, 1.0]), 0.5, np.random.default_rng(3)) for _ in range(2)]
    assert a[0] == a[1] and isinstance(a[0], int)


@pytest.mark.parametrize("eps", [-0.1, 1.1])
def test_bad_epsilon(eps):
    with pytest.raises(ValueError, match=r"epsilon must be in \[0, 1\]"):
        epsilon_greedy(np.zeros(3), eps, 0)
    with pytest.raises(ValueError, match=r"epsilon must be in \[0, 1\]"):
        epsilon_greedy_probs(np.zeros(3), eps)


def test_bad_shapes():
    with pytest.raises(ValueError, match="q_values must have a last axis"):
        epsilon_greedy(np.float64(1.0), 0.1, 0)
    with pytest.raises(ValueError, match="epsilon must be a number or an array of shape"):
        epsilon_greedy(np.zeros((4, 3)), np.array([0.1, 0.2]), 0)


def test_nan_values_rejected():
    with pytest.raises(ValueError, match="q_values contains NaN"):
        epsilon_greedy(np.array([np.nan, np.nan]), 0.0, 0)


def _documented_pick(q: np.ndarray, eps: float, u_explore: float, u_pick: float) -> int:
    """The docstring's rule for one state, written out."""
    if u_explore < eps:
        return int(u_pick * q.size)
    G = np.flatnonzero(q == q.max())
    return int(G[int(u_pick * len(G))])


def test_draws_are_two_uniforms_per_state_as_documented():
    """One state: ``rng.random(2)``; a batch: ``rng.random((2, *batch))``, every state's rule."""
    rng = np.random.default_rng(11)
    Q = rng.integers(0, 3, size=(500, 4)).astype(float)  # many ties
    a = epsilon_greedy(Q, 0.3, np.random.default_rng(5))
    u_explore, u_pick = np.random.default_rng(5).random((2, 500))
    want = [_documented_pick(Q[i], 0.3, u_explore[i], u_pick[i]) for i in range(500)]
    np.testing.assert_array_equal(a, want)
    one, stream = np.random.default_rng(6), np.random.default_rng(6)
    for i in range(200):
        u = stream.random(2)
        assert epsilon_greedy(Q[i], 0.3, one) == _documented_pick(Q[i], 0.3, u[0], u[1])
    assert one.random() == stream.random()  # nothing else was drawn


def test_greedy_action_draws_one_uniform_per_state():
    Q = np.array([[1.0, 1.0, 0.0, 1.0], [0.0, 2.0, 2.0, 2.0], [5.0, 0.0, 0.0, 0.0]])
    u = np.array([0.0, 0.5, 0.999])
    np.testing.assert_array_equal(pick_greedy(Q, u), [0, 2, 0])
    picks = greedy_action(Q, np.random.default_rng(2))
    want = pick_greedy(Q, np.random.default_rng(2).random(3))
    np.testing.assert_array_equal(picks, want)


def test_pick_greedy_is_the_kth_greedy_action_at_the_extremes_of_u():
    """Every tie pattern of 1..6 actions, u at 0, just below each k/|G| and at the largest double < 1."""
    top = np.nextafter(1.0, 0.0)
    for A in range(1, 7):
        codes = np.arange(1, 1 << A)
        member = (codes[:, None] >> np.arange(A)) & 1 == 1
        q = np.where(member, 1.0, 0.0)
        for u in (0.0, 0.25, 0.5, np.nextafter(0.5, 0.0), np.nextafter(1 / 3, 0.0), top):
            got = pick_greedy(q, np.full(codes.size, u))
            for row, g in zip(member, got, strict=True):
                G = np.flatnonzero(row)
                assert g == G[int(u * G.size)]


@pytest.mark.parametrize(
    "q, u, message",
    [
        (np.float64(1.0), 0.5, "q_values must have a last axis"),
        (np.zeros((3, 2)), np.zeros(4), r"u must be uniforms of the batch shape \(3,\)"),
        (np.zeros((3, 2)), "half", "u must be uniforms"),
        (np.zeros((3, 2)), np.array([0.1, 1.0, 0.2]), r"u must be in \[0, 1\), got values in \[0.1, 1\]"),
        (np.zeros(2), -0.5, r"u must be in \[0, 1\)"),
        (np.array([[0.0, np.nan]]), 0.5, "q_values contains NaN"),
    ],
)
def test_pick_greedy_refuses_bad_input_by_name(q, u, message):
    with pytest.raises(ValueError, match=message):
        pick_greedy(q, u)


def test_pick_greedy_takes_lists_and_one_state():
    assert int(pick_greedy([1.0, 3.0, 3.0], 0.75)) == 2
    np.testing.assert_array_equal(pick_greedy([[1.0, 1.0], [0.0, 2.0]], [0.6, 0.1]), [1, 1])
