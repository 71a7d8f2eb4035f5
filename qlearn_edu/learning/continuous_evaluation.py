"""Scoring greedy policies on a continuous system: every policy from fixed start states, in lockstep.

A *policy* here is anything with ``n_policies`` and ``greedy(obs, run, rng)``: a batched learner
of :mod:`qlearn_edu.learning.linear_learners` (one greedy policy per run) or a
:class:`~qlearn_edu.continuous.controllers.Controller` (one fixed policy).
"""

from __future__ import annotations

import copy
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._checks import as_array, as_generator
from ..continuous.envs import episode_steps
from ..continuous.system import ContinuousSystem, check_dt
from ..continuous.timescale import discretized_gamma
from ..exploration import _check_no_nan, _greedy, _pick_greedy

__all__ = ["Evaluation", "evaluate", "evaluate_snapshots", "greedy_steps", "snapshot"]


@dataclass(frozen=True)
class Evaluation:
    """Greedy returns from fixed start states, one array (n_policies, n_starts) per evaluated object.

    ``reward_rate``: the undiscounted mean reward per second over the episode (``sum_k r_k / T``);
    ``discounted``: the discounted return ``sum_k gamma**(k dt) r_k`` (comparable with V*).
    """

    reward_rate: list[np.ndarray]
    discounted: list[np.ndarray]


def greedy_steps(
    system: ContinuousSystem,
    dt: float,
    policies: Sequence[Any],
    starts: np.ndarray,
    steps: int,
    rng: np.random.Generator,
) -> tuple[list[slice], Iterator[tuple[np.ndarray, np.ndarray]]]:
    """Step every greedy policy of ``policies`` from each of ``starts`` (n_starts, d), all at once.

    Returns the lanes of each entry of ``policies`` (a slice into the lane axis, policy-major:
    ``n_policies * n_starts`` lanes) and an iterator over the steps yielding ``(s, r)``: the lanes'
    states (n, d) after the step and their rewards (n,). An episode that enters the terminal
    region stays there with reward 0; the iterator stops early once every lane has. Ties among
    greedy actions are broken with ``rng``, policy by policy in this order.
    """
    n_starts = starts.shape[0]
    blocks, members, offset = [], [], 0
    for p in policies:
        n = p.n_policies * n_starts
        blocks.append(slice(offset, offset + n))
        members.append(np.repeat(np.arange(p.n_policies), n_starts))
        offset += n

    # Consecutive learners with the same feature map share one feature computation per step.
    groups: list[tuple[Any, slice, list[int]]] = []
    for j, p in enumerate(policies):
        feats = getattr(p, "features", None)
        if feats is not None and groups and groups[-1][0] is feats:
            groups[-1] = (feats, slice(groups[-1][1].start, blocks[j].stop), [*groups[-1][2], j])
        else:
            groups.append((feats, blocks[j], [j]))

    # A learner's parameter rows for its lanes: run * F, fixed for the whole rollout.
    row_offset = {j: (members[j] * p.F)[:, None] for j, p in enumerate(policies) if hasattr(p, "raw_at")}

    def run() -> Iterator[tuple[np.ndarray, np.ndarray]]:
        s = np.tile(starts, (offset // n_starts, 1))
        alive = np.ones(offset, dtype=bool)
        all_alive = True
        a = np.zeros(offset, dtype=np.int64)
        for _ in range(steps):
            obs = system.wrap(s)
            for feats, span, members_of in groups:
                if feats is None:  # a controller
                    j = members_of[0]
                    a[blocks[j]] = policies[j].greedy(obs[blocks[j]], members[j], rng)
                    continue
                phi = feats.indices(obs[span])
                for j in members_of:  # the same tie-breaking draws, policy by policy, as greedy()
                    sl = blocks[j]
                    rows = row_offset[j] + phi[sl.start - span.start : sl.stop - span.start]
                    a[sl] = _greedy(policies[j].raw_at(rows), rng)  # greedy_action's kernel
            s_next, r = system.step_actions(s, a, dt, obs)
            s, r, all_alive = _end_terminated(system, s, s_next, r, alive, all_alive)
            yield s, r
            if not all_alive and not alive.any():
                return

    return blocks, run()


def _end_terminated(
    system: ContinuousSystem,
    s: np.ndarray,
    s_next: np.ndarray,
    r: np.ndarray,
    alive: np.ndarray,
    all_alive: bool,
) -> tuple[np.ndarray, np.ndarray, bool]:
    """One step's bookkeeping of terminal states: a lane that reaches one gets its terminal reward
    and then stays put with reward 0 (``alive`` is updated in place). Returns ``(s, r, all_alive)``."""
    term = system.terminal(s_next)
    if all_alive and not term.any():  # nothing ends (the pendulum never does)
        return s_next, r, True
    r = np.where(term, r + system.terminal_reward(s_next), r) * alive
    alive &= ~term
    return np.where(alive[:, None], s_next, s), r, bool(alive.all())


def _check_policies(policies: Any, name: str = "policies") -> list[Any]:
    """``policies`` as a list of greedy policies (learners or controllers), or a TypeError naming it."""
    if isinstance(policies, str) or not isinstance(policies, Sequence):
        raise TypeError(f"{name} must be a list of learners or controllers, got {type(policies).__name__}")
    for j, p in enumerate(policies):
        if not isinstance(getattr(p, "n_policies", None), int) or not (
            hasattr(p, "raw_at") or hasattr(p, "greedy")
        ):
            raise TypeError(
                f"{name}[{j}] must be a learner (QLearner, AdvantageLearner) or a Controller, "
                f"got {type(p).__name__}"
            )
    return list(policies)


def evaluate(
    system: ContinuousSystem,
    dt: float,
    policies: Sequence[Any],
    starts: Any,
    *,
    seconds: float,
    seed: int | np.random.Generator | None = None,
) -> Evaluation:
    """Run every greedy policy of ``policies`` (learners: one per run; :class:`Controller`: one)
    from each of ``starts`` (n_starts, d) for ``seconds`` at step ``dt``, all at once.

    The system is stepped with its own integrator; an episode that enters the terminal region
    stops there (its later rewards are 0). Ties among greedy actions are broken with ``seed``.
    """
    rng = as_generator(seed)
    dt = check_dt(dt)
    policies = _check_policies(policies)
    starts = system.check_state(np.atleast_2d(as_array("starts", starts)), "starts")
    steps = episode_steps(seconds, dt)
    blocks, stepping = greedy_steps(system, dt, policies, starts, steps, rng)
    total, disc = _returns(system, dt, stepping, blocks[-1].stop if blocks else 0)
    return _evaluation(total, disc, blocks, starts.shape[0], steps * dt)


def _returns(
    system: ContinuousSystem, dt: float, stepping: Iterator, n: int
) -> tuple[np.ndarray, np.ndarray]:
    """The undiscounted and discounted sums ``sum_k r_k``, ``sum_k gamma**(k dt) r_k`` over ``stepping``."""
    total = np.zeros(n)
    disc = np.zeros_like(total)
    discount = 1.0
    gamma_dt = discretized_gamma(system.gamma, dt)
    for _, r in stepping:
        total += r
        disc += discount * r
        discount *= gamma_dt
    return total, disc


def _evaluation(
    total: np.ndarray, disc: np.ndarray, blocks: list[slice], n_starts: int, T: float
) -> Evaluation:
    rate = [(total[sl] / T).reshape(-1, n_starts) for sl in blocks]
    dis = [disc[sl].reshape(-1, n_starts) for sl in blocks]
    return Evaluation(rate, dis)


def snapshot(policy: Any) -> Any:
    """A frozen copy of ``policy``'s greedy policies for scoring later: a learner with its current
    parameters copied (it shares everything else, so use it to score, not to learn); a
    :class:`~qlearn_edu.continuous.controllers.Controller` is fixed and returned as it is."""
    if not hasattr(policy, "raw_at"):
        return policy
    frozen = copy.copy(policy)
    for name in ("w", "v"):
        if hasattr(policy, name):
            setattr(frozen, name, getattr(policy, name).copy())
    return frozen


def evaluate_snapshots(
    system: ContinuousSystem,
    dt: float,
    snapshots: Sequence[Sequence[Any]],
    starts: Any,
    *,
    seconds: float,
    seed: int | np.random.Generator | None = None,
) -> list[Evaluation]:
    """``[evaluate(system, dt, policies, starts, seconds=seconds, seed=seed) for policies in
    snapshots]`` (e.g. the learners' :func:`snapshot` at each checkpoint of a training run), with
    the same numbers, bit for bit: each call would restart the same tie-breaking stream from
    ``seed`` (an int), so one stream serves every list.

    When every list holds learners of the same shapes on one feature map, all lists are stepped
    in one lockstep pass: one feature computation, one parameter gather and one tie-breaking draw
    per step for all of them, instead of one of each per list. Otherwise each list is evaluated
    on its own.
    """
    if isinstance(snapshots, str) or not isinstance(snapshots, Sequence):
        raise TypeError(
            f"snapshots must be a list of policy lists (one per checkpoint), got {type(snapshots).__name__}"
        )
    snapshots = [_check_policies(p, f"snapshots[{i}]") for i, p in enumerate(snapshots)]
    if not snapshots:
        return []
    if seed is None or isinstance(seed, np.random.Generator) or not _fusable(snapshots):
        # Without an int seed the calls draw different streams: evaluate the lists one by one.
        return [evaluate(system, dt, p, starts, seconds=seconds, seed=seed) for p in snapshots]
    dt = check_dt(dt)
    starts = system.check_state(np.atleast_2d(as_array("starts", starts)), "starts")
    steps = episode_steps(seconds, dt)
    blocks, stepping = _fused_greedy_steps(system, dt, snapshots, starts, steps, as_generator(seed))
    total, disc = _returns(system, dt, stepping, blocks[-1].stop)
    n = len(blocks) // len(snapshots)  # the blocks of one list, list-major
    return [
        _evaluation(total, disc, blocks[c * n : (c + 1) * n], starts.shape[0], steps * dt)
        for c in range(len(snapshots))
    ]


def _fusable(snapshots: list[list[Any]]) -> bool:
    """Whether every list holds learners on one feature map, with the first list's shapes."""
    first = snapshots[0]
    if not first or not all(hasattr(p, "raw_at") and hasattr(p, "w") for p in first):
        return False
    lead = first[0]
    feats, A, F, k = lead.features, lead.n_actions, lead.F, lead.k
    shapes = [(type(p), p.n_policies) for p in first]
    for policies in snapshots:
        if [(type(p), getattr(p, "n_policies", None)) for p in policies] != shapes:
            return False
        for p in policies:
            if p.features is not feats or (p.n_actions, p.F, p.k) != (A, F, k) or p.w.shape[1:] != (F, A):
                return False
            if type(p).raw_at is not type(lead).raw_at or type(p)._sum is not type(lead)._sum:
                return False
    return True


def _fused_greedy_steps(
    system: ContinuousSystem,
    dt: float,
    snapshots: list[list[Any]],
    starts: np.ndarray,
    steps: int,
    rng: np.random.Generator,
) -> tuple[list[slice], Iterator[tuple[np.ndarray, np.ndarray]]]:
    """:func:`greedy_steps` of every list of ``snapshots`` at once (lanes list-major, then as
    :func:`greedy_steps` orders them); the blocks of all lists in that order.

    The same numbers as one :func:`greedy_steps` per list: the states, features and rewards are
    elementwise in the lanes; the greedy preferences are the same sums of the same weights,
    gathered from all lists' parameters stacked into one table; and the tie-breaking keys of a
    step, which :func:`greedy_steps` draws policy by policy as ``rng.random(n_j)`` (the kernel
    of :func:`~qlearn_edu.exploration.greedy_action`: one uniform per lane), are one draw
    ``(sum_j n_j,)`` (the same doubles in the same order), shared by every list since each
    list's run would restart the stream from the same seed.
    """
    n_starts = starts.shape[0]
    first = snapshots[0]
    lead = first[0]
    A, F = lead.n_actions, lead.F
    n_lanes = sum(p.n_policies for p in first) * n_starts  # of one list
    blocks, row_parts, offset, base = [], [], 0, 0
    for policies in snapshots:
        for p in policies:
            n = p.n_policies * n_starts
            blocks.append(slice(offset, offset + n))
            row_parts.append((base + np.repeat(np.arange(p.n_policies), n_starts)) * F)
            offset += n
            base += p.n_policies
    table = np.concatenate([p.w.reshape(-1, A) for policies in snapshots for p in policies])
    row_offset = np.concatenate(row_parts)[:, None]  # (lanes, 1): (stacked run) * F
    n_lists = len(snapshots)

    def run() -> Iterator[tuple[np.ndarray, np.ndarray]]:
        s = np.tile(starts, (offset // n_starts, 1))
        alive = np.ones(offset, dtype=bool)
        all_alive = True
        for _ in range(steps):
            obs = system.wrap(s)
            q = lead._sum(table, row_offset + lead.features.indices(obs)).reshape(n_lists, n_lanes, A)
            _check_no_nan(q)  # as greedy_action
            u = rng.random(n_lanes)  # greedy_action's one uniform per lane, the same for each list
            a = _pick_greedy(q, np.broadcast_to(u, (n_lists, n_lanes))).reshape(-1)
            s_next, r = system.step_actions(s, a, dt, obs)
            s, r, all_alive = _end_terminated(system, s, s_next, r, alive, all_alive)
            yield s, r
            if not all_alive and not alive.any():
                return

    return blocks, run()
