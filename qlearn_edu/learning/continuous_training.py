"""Training batched linear learners on a vector env in lockstep, in physical time.

:func:`train` drives one or more learners of :mod:`qlearn_edu.learning.linear_learners` side by
side on one :class:`~qlearn_edu.continuous.vector.ContinuousVectorEnv`: every step each learner
acts on its lanes, the env steps them all, and each learner updates on its transitions.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from itertools import pairwise
from typing import Any

import numpy as np
from tqdm.auto import tqdm

from .._checks import as_generator, check_real
from ..continuous.envs import episode_steps
from .linear_learners import AdvantageLearner, QLearner

__all__ = ["train"]

_STOCK_UPDATES = (QLearner.update, AdvantageLearner.update)
_STOCK_LANE_ROWS = QLearner.lane_rows


def train(
    env: Any,
    learners: Sequence[Any],
    *,
    seconds: float,
    seed: int | np.random.Generator | None = None,
    checkpoints: Sequence[float] = (),
    on_checkpoint: Callable[[float], None] | None = None,
    reset: bool = True,
    progress: bool = False,
    desc: str = "training",
) -> dict[str, Any]:
    """Train ``learners`` side by side on one vector env for ``seconds`` of physical time per lane.

    ``env`` is a :class:`~qlearn_edu.continuous.vector.ContinuousVectorEnv` (``"same_step"``
    autoreset) with ``num_envs = sum(learner.n_lanes)``; learner ``j`` drives the next
    ``n_lanes`` copies. Every step: each learner acts on its lanes, the env steps them all, and
    each learner updates on its transitions — bootstrapping through time-limit truncations from
    ``infos["final_obs"]`` and never through terminations; exploration restarts with each
    episode. ``on_checkpoint(t)`` is called when the lanes' experience reaches each time ``t``
    (seconds) of ``checkpoints``. Returns ``{"steps", "seconds", "episodes"}`` (the number of
    episodes each lane finished, summed over lanes per learner).
    """
    rng = as_generator(seed)
    learners = list(learners)
    sizes = [lr.n_lanes for lr in learners]
    if sum(sizes) != env.num_envs:
        raise ValueError(f"the learners drive {sum(sizes)} lanes but the env has {env.num_envs} copies")
    if any(lr.dt != env.dt for lr in learners):
        raise ValueError(f"every learner must use the env's dt = {env.dt:g} s")
    seconds = check_real("seconds", seconds, low=0.0, low_open=True)
    steps = episode_steps(seconds, env.dt)
    marks = sorted(
        {min(steps, max(1, round(check_real("checkpoint", t, low=0.0) / env.dt))) for t in checkpoints}
    )
    bounds = np.concatenate([[0], np.cumsum(sizes)]).astype(int)
    slices = [slice(int(a), int(b)) for a, b in pairwise(bounds)]
    # Consecutive learners with the same feature map share one feature computation per step.
    groups: list[list[int]] = []
    for j, lr in enumerate(learners):
        if groups and learners[groups[-1][0]].features is lr.features:
            groups[-1].append(j)
        else:
            groups.append([j])
    spans = [slice(slices[g[0]].start, slices[g[-1]].stop) for g in groups]
    # Learner j's lanes in its group's block: (group, slice of the block), in learner order.
    place = [(0, slice(0, 0))] * len(learners)
    for i, (g, sp) in enumerate(zip(groups, spans, strict=True)):
        for j in g:
            place[j] = (i, slice(slices[j].start - sp.start, slices[j].stop - sp.start))
    # With the stock lane_rows (run * F + phi), a group's rows are one addition of its learners'
    # offsets side by side to its features (the same integers, split like the features).
    fold = all(type(lr).lane_rows is _STOCK_LANE_ROWS for lr in learners)
    offsets = [
        np.concatenate([learners[j].lane_rows(np.zeros((learners[j].n_lanes, 1), np.int64)) for j in g])
        for g in groups
    ]

    def features_of(x: np.ndarray) -> list[np.ndarray]:
        return [learners[g[0]].phi(x[sp]) for g, sp in zip(groups, spans, strict=True)]

    def split(blocks: list[np.ndarray]) -> list[np.ndarray]:
        return [blocks[i][part] for i, part in place]

    def rows_of(blocks: list[np.ndarray], phis: list[np.ndarray]) -> list[np.ndarray]:
        if fold:
            return split([off + b for off, b in zip(offsets, blocks, strict=True)])
        return [lr.lane_rows(phi) for lr, phi in zip(learners, phis, strict=True)]

    if reset:
        obs, _ = env.reset(seed=int(rng.integers(2**63 - 1)))
    else:
        obs = env.system.wrap(env.state)
    blocks = features_of(obs)
    phis = split(blocks)
    for lr in learners:
        lr.reset_exploration(rng)
    actions = np.zeros(env.num_envs, dtype=np.int64)
    episodes = np.zeros(len(learners), dtype=np.int64)
    marks_left = list(marks)
    # Each state's parameter rows (run * F + phi) are computed once and serve the action, the
    # update from it and, one step later, the update into it. A learner whose class overrides
    # update() (a subclass) is updated through it instead.
    stock = [type(lr).update in _STOCK_UPDATES for lr in learners]
    rows = rows_of(blocks, phis)
    lanes = list(zip(learners, slices, stock, strict=True))
    for t in tqdm(range(1, steps + 1), desc=desc, disable=not progress, leave=False, mininterval=0.5):
        raws = [lr.raw_at(rw) for lr, rw in zip(learners, rows, strict=True)]
        for (lr, sl, _), phi, raw in zip(lanes, phis, raws, strict=True):
            actions[sl] = lr.act(phi, rng, raw)
        obs, r, terminated, truncated, infos = env.step(actions)
        done = terminated | truncated
        any_done = bool(done.any())
        # Bootstrap through truncation from the episode's last observation, not the reset state.
        s_next = np.where(done[:, None], infos["final_obs"], obs) if any_done else obs
        blocks = features_of(s_next)
        phis_next = split(blocks)
        rows_next = rows_of(blocks, phis_next)
        for j, (lr, sl, is_stock) in enumerate(lanes):
            if is_stock:
                lr.update_at(rows[j], actions[sl], r[sl], rows_next[j], terminated[sl], raws[j])
            else:
                lr.update(phis[j], actions[sl], r[sl], phis_next[j], terminated[sl], raws[j])
        if any_done:
            # Lanes that finished continue from their new start state with fresh exploration.
            for i, sp in enumerate(spans):
                d = done[sp]
                if d.any():
                    blocks[i] = blocks[i].copy()
                    blocks[i][d] = learners[groups[i][0]].phi(obs[sp][d])
            phis_next = split(blocks)
            rows_next = rows_of(blocks, phis_next)
            for j, (lr, sl) in enumerate(zip(learners, slices, strict=True)):
                d = done[sl]
                if d.any():
                    lr.reset_exploration(rng, d)
                    episodes[j] += int(d.sum())
        rows = rows_next
        phis = phis_next
        if marks_left and t == marks_left[0]:
            marks_left.pop(0)
            if on_checkpoint is not None:
                on_checkpoint(t * env.dt)
    return {"steps": steps, "seconds": steps * env.dt, "episodes": episodes}
