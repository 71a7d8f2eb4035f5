"""Exercise 2: Mitchell's rule for nondeterministic worlds, alpha_n = 1/(1 + visits_n(s, a)) (eq. 13.10-13.11)."""

from __future__ import annotations

import numpy as np

from qlearn_edu.grading.checks.worlds import (
    describe_transition,
    exact_q,
    learned_judge,
    random_grid,
    random_mdp,
    stream,
)
from qlearn_edu.grading.spec import Case, Check, fmt, sequence_case
from qlearn_edu.gridworld import GridWorld
from qlearn_edu.learning.step_sizes import VisitCount
from qlearn_edu.learning.tabular import q_learning_update

FN = "q_update_visits"
ORDER = ("Q", "visits", "s", "a", "r", "s_next", "gamma", "terminal")
_ALPHA = VisitCount()
# Transitions of one 'learns' case: the reference is within 0.25 of Q* on most streams of this
# length (a stream where it is not is replaced), and the check's calls are most of what grading
# an ex02 file costs (15000 before, for a tolerance the reference met with more room).
LEARN_STEPS = 6000


def reference(Q, visits, s, a, r, s_next, gamma, terminal):
    visits[s, a] += 1  # the current visit is counted: the first update of a pair uses 1/2
    q_learning_update(Q, s, a, r, s_next, _ALPHA(s, a, visits[s, a]), gamma, terminal)


def _single(Q, visits, s, a, r, s_next, gamma, terminal) -> Case:
    show = (
        f"Q = {fmt(Q)}, visits = {fmt(visits)}, s = {s}, a = {a}, r = {r:g}, s_next = {s_next}, "
        f"gamma = {gamma:g}, terminal = {terminal}"
    )
    cols = {
        "s": np.array([s]),
        "a": np.array([a]),
        "r": np.array([float(r)]),
        "s_next": np.array([s_next]),
        "terminal": np.array([terminal]),
    }
    return sequence_case(
        FN,
        ORDER,
        state={"Q": Q, "visits": visits},
        columns=cols,
        consts={"gamma": gamma},
        reference=reference,
        show=show,
    )


def _random_single(rng: np.random.Generator, *, first: bool, terminal: bool) -> Case:
    S, A = int(rng.integers(3, 6)), int(rng.integers(2, 4))
    Q = np.round(rng.uniform(-5, 5, (S, A)), 2)
    visits = rng.integers(1, 9, size=(S, A))
    s, s_next = (int(x) for x in rng.choice(S, 2, replace=False))
    a = int(rng.integers(A))
    visits[s, a] = 0 if first else int(rng.integers(1, 9))
    r = float(np.round(rng.uniform(-2, 2), 2))
    return _single(Q, visits, s, a, r, s_next, float(np.round(rng.uniform(0.5, 0.95), 2)), terminal)


def first_visit(rng: np.random.Generator, hidden: bool) -> list[Case]:
    return [_random_single(rng, first=True, terminal=False) for _ in range(2 + hidden)]


def later_visits(rng: np.random.Generator, hidden: bool) -> list[Case]:
    return [_random_single(rng, first=False, terminal=False) for _ in range(2 + hidden)]


def terminal(rng: np.random.Generator, hidden: bool) -> list[Case]:
    return [_random_single(rng, first=bool(i % 2), terminal=True) for i in range(2)]


def sequence(rng: np.random.Generator, hidden: bool) -> list[Case]:
    mdp = random_mdp(rng, 4, 2, 0.8)
    cols = stream(mdp, 30, rng)
    Q = np.round(rng.uniform(-1, 1, (4, 2)), 2)
    visits = np.zeros((4, 2), dtype=np.int64)
    return [
        sequence_case(
            FN,
            ORDER,
            state={"Q": Q, "visits": visits},
            columns=cols,
            consts={"gamma": 0.8},
            reference=reference,
            describe_step=describe_transition(cols),
            show=f"30 transitions of a random 4-state MDP, starting from visits = 0 and Q = {fmt(Q)}",
        )
    ]


def _learning_case(mdp, name: str, rng: np.random.Generator, n: int, tol: float) -> Case:
    Q_star = exact_q(mdp)
    live = ~mdp.terminal
    Q0 = np.zeros(Q_star.shape)
    Q0[mdp.terminal] = 5.0  # a rule that bootstraps from terminal states would see this
    for _ in range(10):
        cols = stream(mdp, n, rng)
        Q, visits = Q0.copy(), np.zeros(Q0.shape, dtype=np.int64)
        for k in range(n):
            reference(
                Q,
                visits,
                int(cols["s"][k]),
                int(cols["a"][k]),
                float(cols["r"][k]),
                int(cols["s_next"][k]),
                mdp.gamma,
                bool(cols["terminal"][k]),
            )
        if np.abs(Q - Q_star)[live].max() <= tol:
            break
    else:  # pragma: no cover - the reference is far inside the tolerance
        raise RuntimeError(f"reference Q-learning missed Q* by more than {tol} on {name}")
    judge = learned_judge("Q", Q_star, np.broadcast_to(live[:, None], Q_star.shape), tol, "Q*")
    return sequence_case(
        FN,
        ORDER,
        state={"Q": Q0, "visits": np.zeros(Q0.shape, dtype=np.int64)},
        columns=cols,
        consts={"gamma": mdp.gamma},
        record="last",
        judge=judge,
        show=f"{n} random-behaviour transitions on {name}, visits = 0, Q = 0 (5 in terminal rows)",
    )


def learns(rng: np.random.Generator, hidden: bool) -> list[Case]:
    if hidden:
        grid = random_grid(rng, noise=float(rng.choice([0.2, 0.3])), gamma=0.7, goals=(1.0,), pit=-1.0)
        worlds = [
            (grid.mdp, "a slippery grid (gamma = 0.7)"),
            (random_mdp(rng, 5, 2, 0.7, 1), "a random MDP"),
        ]
        cases = []
        for mdp, name in worlds:
            for _ in range(5):  # a rare slow-mixing draw is replaced by a new world of the same kind
                try:
                    cases.append(_learning_case(mdp, name, rng, LEARN_STEPS, 0.25))
                    break
                except RuntimeError:
                    mdp = (
                        random_mdp(rng, 5, 2, 0.7, 1)
                        if name == "a random MDP"
                        else random_grid(rng, noise=0.2, gamma=0.7, goals=(1.0,), pit=-1.0).mdp
                    )
            else:  # pragma: no cover
                raise RuntimeError(f"reference Q-learning missed Q* on five draws of {name}")
        return cases
    else:
        worlds = [
            (GridWorld("BookGrid", gamma=0.7).mdp, "BookGrid (slip noise 0.2, gamma = 0.7)"),
            (random_mdp(rng, 5, 2, 0.7, 1), "a random 5-state MDP (gamma = 0.7)"),
        ]
    return [_learning_case(mdp, name, rng, LEARN_STEPS, 0.25) for mdp, name in worlds]


TITLE = "Q-learning with alpha_n = 1/(1 + visits)"
FUNCTIONS = (FN,)
SUMMARY = (
    "visits[s,a] += 1; alpha = 1/(1+visits[s,a]); Q(s,a) += alpha [r + gamma max Q(s',.) - Q(s,a)], in place"
)
CHECKS = (
    Check("first_visit", "the first update of a pair uses alpha = 1/2 and counts the visit", 2, first_visit),
    Check("later_visits", "after n earlier visits the update uses alpha = 1/(n + 2)", 2, later_visits),
    Check("terminal", "a terminal s_next has no future value", 2, terminal),
    Check("sequence", "30 updates in a row on a random MDP, Q and visits compared after each", 1, sequence),
    Check(
        "learns",
        f"learns Q* (within 0.25) on a slippery grid and a random MDP from {LEARN_STEPS} transitions",
        3,
        learns,
    ),
)
