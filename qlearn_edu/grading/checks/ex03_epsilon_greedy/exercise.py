"""Exercise 3: epsilon-greedy action selection, checked statistically against the exact probabilities.

Each statistical case draws ``n`` actions with one generator and compares them with the exact
probabilities ``pi = epsilon_greedy_probs(q, epsilon)`` (the package's) in two ways: a
chi-square test of the counts (the law), and a two-sided test of how the counts spread over
:data:`BLOCKS` blocks of consecutive calls (independent draws vary like a multinomial: a
function that keeps the frequencies exact without drawing, or repeats itself, fails). An action
of probability 0 fails at once, and so do successive actions that agree too often or too
seldom (four sets of disjoint pairs: calls (1, 2), (3, 4), ...; (2, 3), (4, 5), ...; and two
apart, (1, 3), (2, 4), (5, 7), ... and (3, 5), (4, 6), ..., each against Binomial(pairs,
sum pi^2), exact, two-sided: a function that copies or avoids an action of one or two calls
before fails). Each statistical case is then run again, in a process of its own and a fresh
instance of the module, after an unrelated history (:func:`~qlearn_edu.grading.spec.replayed`),
and must give exactly the same actions: a function that keeps anything from call to call fails.
``uses_rng`` checks that the answer is a function of the ``rng`` argument alone: the same seed gives the same action whatever the global generators hold, and
different seeds give independent actions even when the global generators are in the same state
(which no memo, wherever it is kept, and no draw from ``np.random`` can fake). A correct
function fails a statistical case with probability at most
:data:`~qlearn_edu.grading.stats.FALSE_FAILURE` = 1e-6 (union bound over the case's tests;
measured by ``benchmarks/false_failure_rates.py``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from qlearn_edu.exploration import epsilon_greedy_probs
from qlearn_edu.grading.sandbox import CaseError
from qlearn_edu.grading.spec import (
    Case,
    Check,
    Failure,
    Rng,
    as_float_array,
    fmt,
    replayed,
    rng_dependence_case,
    sequence_case,
)
from qlearn_edu.grading.stats import (
    FALSE_FAILURE,
    binom_sf,
    binom_two_sided,
    chi2_sf,
    disjoint_pairs,
    dispersion_p,
    first_failure,
)

FN = "epsilon_greedy"
ORDER = ("q_values", "epsilon", "rng")
BLOCKS = 10  # blocks of consecutive calls whose counts must vary like independent multinomials
PAIRS = 40  # groups of 4 calls in uses_rng
# The pair tests of a distribution case: (lag, offset) of the disjoint pairs each one counts;
# together every pair of calls one or two apart is in one of them.
PAIRS_TESTS = {
    "successive": (1, 0),
    "successive, shifted": (1, 1),
    "two apart": (2, 0),
    "two apart, shifted": (2, 2),
}


def _actions(got: Any, n: int, A: int) -> tuple[np.ndarray | None, Failure | None]:
    if isinstance(got, CaseError):
        return None, Failure(got.text(detail=False), got.text())
    rets = got.get("returns") if isinstance(got, dict) else None
    arr = as_float_array(rets) if rets is not None else None
    if arr is None or arr.shape != (n,):
        return None, Failure("did not return one action (an int) per call", f"got {fmt(rets, 200)}")
    if not np.all(np.isfinite(arr)) or not np.all(arr == np.round(arr)) or arr.min() < 0 or arr.max() >= A:
        bad = arr[~(np.isfinite(arr) & (arr == np.round(arr)) & (arr >= 0) & (arr < A))][0]
        return None, Failure(
            "returned something that is not an action index", f"got {fmt(bad)}, actions are 0..{A - 1}"
        )
    return arr.astype(np.int64), None


def _distribution_case(q: np.ndarray, epsilon: float, n: int, seed: int) -> Case:
    """``n`` calls with one generator: the counts against ``n pi`` (chi-square) and their
    spread over ``BLOCKS`` blocks (two-sided) and the four sets of pairs of ``PAIRS_TESTS``: each
    of the six tests gets a sixth of FALSE_FAILURE. Then the replay (exact)."""
    probs = epsilon_greedy_probs(q, epsilon)
    A = q.shape[0]

    def judge(got: Any) -> Failure | None:
        actions, bad = _actions(got, n, A)
        if bad is not None:
            return bad
        counts = np.bincount(actions, minlength=A)
        freq = fmt(np.round(counts / n, 4))
        impossible = np.flatnonzero((probs == 0) & (counts > 0))
        if impossible.size:
            a = int(impossible[0])
            return Failure(
                "chose an action that has probability 0",
                f"action {a} was chosen {counts[a]} times; with epsilon = {epsilon:g} only the greedy "
                f"actions {fmt(np.flatnonzero(probs > 0))} are possible (frequencies {freq})",
            )
        support = probs > 0
        if support.sum() < 2:
            return None  # one possible action: nothing random to test
        expected = n * probs[support]
        stat = float(np.sum((counts[support] - expected) ** 2 / expected))
        size = n // BLOCKS
        blocks = np.stack(
            [np.bincount(b, minlength=A) for b in actions[: size * BLOCKS].reshape(BLOCKS, size)]
        )
        spread, dof, p_spread = dispersion_p(blocks[:, support], probs[support])
        s2 = float(np.sum(probs**2))  # P(two independent draws agree)
        pairs = {name: _agreeing(actions, lag, offset) for name, (lag, offset) in PAIRS_TESTS.items()}
        tests = {
            "counts": chi2_sf(stat, int(support.sum()) - 1),
            "spread": p_spread,
            **{name: binom_two_sided(agree, m, s2) for name, (agree, m) in pairs.items()},
        }
        failed = first_failure(tests)
        if failed == "counts":
            return Failure(
                "the action frequencies do not match epsilon-greedy",
                f"over {n} calls: frequencies {freq}, expected probabilities {fmt(np.round(probs, 4))} "
                f"(chi-square p = {tests['counts']:.2g}; a correct function fails this case with "
                f"probability below {FALSE_FAILURE:g})",
            )
        if failed in PAIRS_TESTS:
            lag, offset = PAIRS_TESTS[failed]
            same, m = pairs[failed]
            first = ", ".join(f"({i + 1}, {i + 1 + lag})" for i in range(offset, offset + lag))
            return Failure(
                "actions close in time are not independent",
                f"of the {m} disjoint pairs of calls {lag} apart ({first}, ...), the two actions agreed in "
                f"{same}, {m * s2:.1f} expected of independent draws (exact binomial, two-sided p = "
                f"{tests[failed]:.2g}): draw each action afresh from rng, never from an earlier one",
            )
        if failed == "spread":
            how = "less" if spread < dof else "more"
            return Failure(
                "the actions do not vary like independent random draws",
                f"the counts of {BLOCKS} blocks of {size} consecutive calls vary {how} than independent draws "
                f"do (chi-square {spread:.4g} with {dof} degrees of freedom, two-sided p = {p_spread:.2g}): "
                "draw each action afresh from rng, without keeping counts or a cycle of your own",
            )
        return None

    show = f"{n} calls with q_values = {fmt(q)}, epsilon = {epsilon:g} and one generator"
    case = sequence_case(
        FN,
        ORDER,
        consts={"q_values": q, "epsilon": epsilon, "rng": Rng(seed)},
        n=n,
        returns=True,
        judge=judge,
        show=show,
    )
    if np.count_nonzero(probs > 0) < 2:  # one possible action: nothing to replay
        return case
    return replayed(case)


def _agreeing(actions: np.ndarray, lag: int, offset: int) -> tuple[int, int]:
    """How many of the disjoint pairs of calls ``lag`` apart (from call ``offset + 1``; see
    :func:`~qlearn_edu.grading.stats.disjoint_pairs`) chose the same action, and how many pairs
    there are: exactly Binomial(pairs, sum(pi^2)) for a correct function."""
    first, second = disjoint_pairs(actions, lag, offset)
    return int(np.sum(first == second)), int(first.size)


def _seed(rng: np.random.Generator) -> int:
    return int(rng.integers(2**31))


def greedy(rng: np.random.Generator, hidden: bool) -> list[Case]:
    cases = []
    for _ in range(2):
        A = int(rng.integers(3, 7))
        q = np.round(rng.normal(size=A), 2)
        q[int(rng.integers(A))] = q.max() + 1.0
        cases.append(_distribution_case(q, 0.0, 200, _seed(rng)))
    return cases


def ties(rng: np.random.Generator, hidden: bool) -> list[Case]:
    A = int(rng.integers(4, 7))
    q = np.round(rng.normal(size=A), 2)
    tied = rng.choice(A, size=int(rng.integers(2, A)), replace=False)
    q[tied] = q.max() + 1.0
    cases = [_distribution_case(q, 0.0, 3000, _seed(rng))]
    if hidden:
        cases.append(_distribution_case(q, 0.2, 4000, _seed(rng)))
    return cases


def explore(rng: np.random.Generator, hidden: bool) -> list[Case]:
    cases = []
    A = int(rng.integers(3, 6))
    q = np.round(rng.normal(size=A), 2)
    cases.append(_distribution_case(q, 1.0, 3000, _seed(rng)))
    A = int(rng.integers(3, 6))
    q = np.round(rng.normal(size=A), 2)
    eps = float(np.round(rng.uniform(0.2, 0.5), 2))
    cases.append(_distribution_case(q, eps, 5000, _seed(rng)))
    return cases


def uses_rng(rng: np.random.Generator, hidden: bool) -> list[Case]:
    """Same seed, same action (exact: a correct function never fails it); different seeds with
    the global generators in one state give independent actions: the number of pairs that
    agree, against Binomial(PAIRS, sum pi^2), one-sided (fails a correct function with
    probability at most FALSE_FAILURE). Whether the actions follow pi is the other checks' job."""
    A = 5
    q = np.round(rng.normal(size=A), 2)
    q[[1, 3]] = q.max() + 1.0
    epsilon = 0.5
    agree = float(np.sum(epsilon_greedy_probs(q, epsilon) ** 2))  # P(two independent draws agree)

    def independent(calls: np.ndarray) -> Failure | None:
        same = int(np.sum(calls[:, 0] == calls[:, 1]))
        p = binom_sf(same, PAIRS, agree)
        if first_failure({"independent": p}) is None:
            return None
        return Failure(
            "different generators give the same actions too often",
            f"{same} of {PAIRS} pairs of calls with generators seeded differently (and np.random, random in "
            f"one state) returned the same action; independent draws agree with probability {agree:.3f} "
            f"(p = {p:.2g}): the actions come from somewhere other than rng (np.random, random, or a memo)",
        )

    case = rng_dependence_case(
        FN,
        ORDER,
        {"q_values": q, "epsilon": epsilon},
        rng,
        pairs=PAIRS,
        answers=lambda got, n: _actions(got, n, A),
        independent=independent,
        show=f"with q_values = {fmt(q)}, epsilon = 0.5",
    )
    return [case]


TITLE = "epsilon-greedy with uniform tie-breaking"
FUNCTIONS = (FN,)
SUMMARY = "with probability epsilon a uniform action among all A, else a greedy one, ties broken uniformly"
CHECKS = (
    Check("greedy", "epsilon = 0 with one best action always returns it", 2, greedy),
    Check(
        "ties",
        "ties among greedy actions are broken uniformly at random (chi-square tests of the counts and their spread)",
        3,
        ties,
    ),
    Check(
        "explore",
        "the random branch is uniform over all actions, greedy included (chi-square tests of the counts and their spread)",
        3,
        explore,
    ),
    Check(
        "uses_rng",
        "every random draw comes from the rng argument (same seed, same action; different seeds, independent actions)",
        2,
        uses_rng,
    ),
)
