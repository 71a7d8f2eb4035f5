"""The scalar path: one run at a time in plain Python, for small batches and the last lanes.

A NumPy call costs about a microsecond whatever its size, so a lockstep step over a handful of
lanes pays dozens of them for a handful of transitions. Here Q is a list of lists and the
uniforms are drawn in blocks (``Generator.random`` produces the same numbers one by one or in a
block: the world's draws), so one step costs about a microsecond of Python plus the explorer's
generator call. The arithmetic is the one-run rules' own, in the same order: the results
are the loop's, bit for bit. Drawing in blocks leaves the world's generator further advanced
than the loop would (the unused numbers of the last block).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..step_sizes import Constant, VisitCount
from .learners import Tables
from .settings import Epsilons
from .world import World

ONE_STEP_METHODS = ("q_learning", "sarsa", "expected_sarsa")
BLOCK = 4096  # uniforms of the world drawn per call


def finish_run(
    world: World,
    learner: Tables,
    method: str,
    records: Any,
    run: int,
    s: int,
    a: int,
    t: int,
    episode: int,
    G: float,
    Gd: float,
    discount: float,
    episodes: int,
    epsilons: Epsilons,
    max_steps: int | None,
    rng: np.random.Generator,
    env_rng: np.random.Generator,
) -> None:
    """Continue run ``run`` from state ``s`` with action ``a`` chosen, to the end of its episodes."""
    Q = learner.Q[run].tolist()
    visits = learner.visits[run].tolist()
    rule = learner.steps.rule_of(run)
    constant = rule.alpha if isinstance(rule, Constant) else None
    visit_count = type(rule) is VisitCount
    A, K, gamma = world.A, world.K, learner.gamma
    cdf_of, next_of, reward_of, terminal_of = (
        world.cdf_list, world.next_state_list, world.reward_list, world.terminal_list
    )  # fmt: skip
    limit = max_steps if max_steps is not None else -1
    eps = float(epsilons.of(run, episode))
    wb, wi = env_rng.random(BLOCK).tolist(), 0
    draw_uniforms = rng.random

    def choose(q: list[float]) -> int:
        # epsilon_greedy's draws: the explore test, then the pick.
        u_explore, u_pick = draw_uniforms(2).tolist()
        if u_explore < eps:
            return int(u_pick * A)
        m = max(q)
        if q.count(m) == 1:  # (u_pick * 1 < 1 picks the only greedy action)
            return q.index(m)
        G = [b for b in range(A) if q[b] == m]
        if not G:
            return 0  # NaN in Q: reported at the end
        return G[int(u_pick * len(G))]

    while True:
        if wi == BLOCK:
            wb, wi = env_rng.random(BLOCK).tolist(), 0
        u = wb[wi]
        wi += 1
        pair = s * A + a
        cdf = cdf_of[pair]
        k = 0
        for j in range(K - 1):
            if cdf[j] <= u:
                k += 1
        s_next = next_of[pair][k]
        r = reward_of[pair][k]
        terminal = terminal_of[s_next]
        t += 1
        q_next = Q[s_next]
        if method == "sarsa":
            a_next = choose(q_next)
        visits[s][a] += 1
        n = visits[s][a]
        if constant is not None:
            alpha = constant
        elif visit_count:
            alpha = 1.0 / (1.0 + n)
        else:
            alpha = rule(s, a, np.int64(n))
        q = Q[s]
        if terminal:
            future = 0.0
        elif method == "q_learning":
            future = max(q_next)
        elif method == "sarsa":
            future = q_next[a_next]
        else:  # expected SARSA: pi is epsilon-greedy in Q, ties sharing the greedy mass
            m = max(q_next)
            count = q_next.count(m)
            future = 0.0
            for b in range(A):
                future += (eps / A + ((1.0 - eps) * (1.0 if q_next[b] == m else 0.0)) / count) * q_next[b]
        delta = r + gamma * future - q[a]
        q[a] = q[a] + alpha * delta
        G += r
        Gd += discount * r
        discount *= gamma
        if terminal or t == limit:
            records.returns[run, episode] = G
            records.discounted[run, episode] = Gd
            records.lengths[run, episode] = t
            records.terminated[run, episode] = terminal
            episode += 1
            if records.history is not None and records.slot_of[episode] >= 0:
                records.history[run, records.slot_of[episode]] = Q
            if episode == episodes:
                break
            G, Gd, discount, t = 0.0, 0.0, 1.0, 0
            if wi == BLOCK:
                wb, wi = env_rng.random(BLOCK).tolist(), 0
            s = world.start(wb[wi])
            wi += 1
            eps = float(epsilons.of(run, episode))
            a = choose(Q[s])
        else:
            s = s_next
            a = a_next if method == "sarsa" else choose(q_next)
    learner.Q[run] = Q
    learner.visits[run] = visits
