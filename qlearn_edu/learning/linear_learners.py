"""Batched learners for near-continuous worlds: Q-learning and advantage updating, linear in sparse
index features (tile coding, or state aggregation = tabular), many seeds and parallel envs at once.

A learner holds ``runs`` independent parameter sets (seeds, or settings of a sweep) and drives
``runs * n_envs`` *lanes*: lane ``l`` is parallel env ``l % n_envs`` of run ``l // n_envs``; the
``n_envs`` lanes of a run share its parameters. Features are a map ``phi(s)`` to ``k`` active
indices (:class:`~qlearn_edu.continuous.features.TileCoding`, or
:class:`~qlearn_edu.continuous.features.StateAggregation` with ``k = 1``, which makes the
learner tabular on the grid's vertices); values are sums of the active weights.

Both learners see the world sampled every ``dt`` seconds with per-step reward ``r dt`` (the env's
reward) and per-step discount ``gamma**dt`` (``gamma`` per second):

* :class:`QLearner` — Q-learning (Watkins 1989; Sutton & Barto 2018 eq. 6.8, with linear
  semi-gradients, section 10.1), a *per-step* step size ``alpha``::

      Q(s, a) <- Q(s, a) + alpha [r dt + gamma**dt max_b Q(s', b) - Q(s, a)]

* :class:`AdvantageLearner` — advantage updating (Baird 1994; Tallec, Blier & Ollivier 2019,
  Algorithm 2): ``V(s)`` and ``A(s, a) = Abar(s, a) - max_b Abar(s, b)`` (so ``A(s, pi(s)) = 0``
  for the greedy ``pi(s) = argmax_b Abar(s, b)``), step sizes ``alpha_V dt`` and ``alpha_A dt``::

      delta  = r + (gamma**dt V(s') - V(s)) / dt - A(s, a)        (r the reward density)
      V(s)       <- V(s)       + alpha_V dt delta
      Abar(s, a) <- Abar(s, a) + alpha_A dt delta

  In a table this is exactly :func:`~qlearn_edu.learning.advantage.advantage_update` (which keeps
  the centred ``A`` itself; re-centring a row by its max is what ``A = Abar - max Abar`` does).
  With features, ``max_b Abar(s, b)`` is held fixed in the semi-gradient, and
  ``(gamma**dt V' - V)/dt`` is computed in the ``expm1`` form that stays accurate at tiny ``dt``.

**Parallel envs: added, up to a ceiling.** The ``n_envs`` lanes of a run add their updates, as if
their transitions came one after another, so up to ``LANE_CEILING`` = 64 parallel envs a second
of *experience* teaches the same whatever its batching (16 envs x 4 s = 64 envs x 1 s). Beyond
the ceiling each lane's step is scaled by ``lane_scale = LANE_CEILING / n_envs``: the run's
combined step per second of *physical time* stays that of 64 envs, however many more there are.
Plain adding made the effective step grow with the number of envs without bound and broke
advantage updating at 128 envs (measured: 3 of 5 seeds at dt = 0.05); scaled, 128 envs learn
what 64 do in the same physical time, and the same total experience from 32 or 128 envs gives
the same result once learned (tested). A single lane moves as the one-lane rule says.

Terminal vs truncation: ``update(..., terminated)`` gives ``s'`` no future value when it is
terminal; a time-limit truncation is not terminal (the trainer passes the episode's last state as
``s'``). Exploration: ``explorer`` is an explorer of :mod:`qlearn_edu.exploration` for the
lanes, or a number epsilon (epsilon-greedy).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .._checks import as_array, check_fraction, check_int, check_real
from .._fast import row_max
from ..continuous.features import StateAggregation, TileCoding
from ..continuous.grid import StateGrid
from ..continuous.system import check_dt
from ..continuous.timescale import discretized_gamma
from ..exploration import as_explorer, greedy_action

__all__ = ["LANE_CEILING", "AdvantageLearner", "QLearner"]

#: Parallel envs of a run whose updates are added in full; more share the same combined step.
LANE_CEILING = 64


def _per_run(name: str, value: Any, runs: int, *, low: float = 0.0, high: float | None = None) -> np.ndarray:
    """A step size: a number or one per run, as an array (runs,)."""
    arr = np.broadcast_to(np.asarray(value, dtype=float), (runs,)) if np.ndim(value) == 0 else value
    arr = as_array(name, arr, shape=(runs,))
    bad = (arr <= low) | ((arr > high) if high is not None else False)
    if np.any(bad):
        allowed = f"({low:g}, {high:g}]" if high is not None else f"({low:g}, inf)"
        raise ValueError(f"{name} must be in {allowed} (a number or one per run), got {value!r}")
    return arr.astype(float)


class _LinearLearner:
    """What both learners share: features, lanes, discount, exploration, sparse sums."""

    def __init__(
        self,
        features: TileCoding | StateAggregation | StateGrid,
        n_actions: int,
        *,
        dt: float,
        gamma: float,
        runs: int,
        n_envs: int,
        explorer: Any,
    ) -> None:
        if isinstance(features, StateGrid):
            features = StateAggregation(features)
        if not hasattr(features, "indices") or not hasattr(features, "n_features"):
            raise TypeError(f"features must be a TileCoding, StateAggregation or StateGrid, got {features!r}")
        self.features = features
        self.n_actions = check_int("n_actions", n_actions, low=1)
        self.dt = check_dt(dt)
        self.gamma = check_fraction("gamma", gamma, zero_ok=False, one_ok=False)  # per second
        self.gamma_dt = discretized_gamma(self.gamma, self.dt)
        self.runs = check_int("runs", runs, low=1)
        self.n_envs = check_int("n_envs", n_envs, low=1)
        self.n_lanes = self.runs * self.n_envs
        self.lane_run = np.repeat(np.arange(self.runs), self.n_envs)
        self.explorer = as_explorer(explorer, self.n_lanes)
        self.F = features.n_features
        self.k = features.n_active
        self._lane_offset = (self.lane_run * self.F)[:, None]
        self._ones = np.ones(self.k)
        self._sum_actions = np.tile(np.eye(self.n_actions), (self.k, 1))  # (k A, A): sums over k
        self._lanes = np.arange(self.n_lanes)
        self._lane_cells = self._lanes * self.n_actions  # flat index of (lane, 0) in an (n_lanes, A) array
        # Each lane's step is scaled by lane_scale = min(1, LANE_CEILING / n_envs) (module docstring).
        self.lane_scale = min(1.0, LANE_CEILING / self.n_envs)

    @property
    def tabular(self) -> bool:
        """True when each state activates one feature (state aggregation: a table on the grid)."""
        return self.k == 1

    @property
    def n_policies(self) -> int:
        """One greedy policy per run (for :func:`~qlearn_edu.learning.continuous_evaluation.evaluate`)."""
        return self.runs

    def phi(self, x: Any) -> np.ndarray:
        """Active feature indices (n, k) of states ``x`` (n, d)."""
        return self.features.indices(x)

    def _rows(self, phi: np.ndarray, run: Any) -> np.ndarray:
        """Row indices ``run * F + phi`` (n, k) into the parameter tables viewed as (runs * F, ...)."""
        if run is None:
            if phi.shape != (self.n_lanes, self.k):
                raise ValueError(f"phi must have shape ({self.n_lanes}, {self.k}), got {phi.shape}")
            return self._lane_offset + phi
        run = np.asarray(run)
        if run.ndim != 1 or run.dtype.kind not in "iu" or np.any((run < 0) | (run >= self.runs)):
            raise ValueError(f"run must be a 1-d array of integers in [0, {self.runs - 1}], got {run!r}")
        if phi.shape != (run.shape[0], self.k):
            raise ValueError(f"phi must have shape ({run.shape[0]}, {self.k}) to match run, got {phi.shape}")
        return run[:, None] * self.F + phi

    def lane_rows(self, phi: np.ndarray) -> np.ndarray:
        """Row indices ``run * F + phi`` (n_lanes, k) of the lanes' features, without checks."""
        return self._lane_offset + phi

    def _sum(self, table: np.ndarray, rows: np.ndarray) -> np.ndarray:
        """``sum_j table[rows[:, j]]``: (n,) for a table (R F,), (n, A) for a table (R F, A).
        (``np.take`` and a matrix product: many times faster than fancy indexing followed by a
        reduction over the short feature axis.)"""
        g = table.take(rows, axis=0)
        if table.ndim == 1:
            return g @ self._ones
        return g.reshape(rows.shape[0], -1) @ self._sum_actions

    def _at_actions(self, values: np.ndarray, a: np.ndarray) -> np.ndarray:
        """``values[l, a[l]]`` of every lane ``l`` (values (n_lanes, A)): one flat ``take``, the
        same numbers as the fancy index ``values[lanes, a]`` at a fraction of its cost."""
        return values.reshape(-1).take(self._lane_cells + a)

    def _add(self, table: np.ndarray, idx: np.ndarray, step: np.ndarray) -> None:
        """``table.flat[idx[l, j]] += step[l]`` for every lane ``l`` and active feature ``j``."""
        np.add.at(table.reshape(-1), idx.ravel(), step.repeat(idx.shape[1]))  # (the method: no dispatch)

    def preferences(self, phi: np.ndarray, run: Any = None) -> np.ndarray:
        """What the greedy action maximizes (Q or A), shape (n, A)."""
        return self._preferences(self.raw(phi, run))

    def _preferences(self, raw: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def raw(self, phi: np.ndarray, run: Any = None) -> np.ndarray:
        """The per-action sums ``sum_i w[i, .]`` (n, A) at features ``phi`` (Q, or Abar): their
        argmax is the greedy action."""
        return self._sum(self.w.reshape(-1, self.n_actions), self._rows(phi, run))

    def raw_at(self, rows: np.ndarray) -> np.ndarray:
        """:meth:`raw` at precomputed row indices ``run * F + phi`` (n, k), without their checks."""
        return self._sum(self.w.reshape(-1, self.n_actions), rows)

    def act(self, phi: np.ndarray, rng: np.random.Generator, raw: np.ndarray | None = None) -> np.ndarray:
        """Actions of every lane (n_lanes,) at states with features ``phi`` (n_lanes, k), by the
        explorer; ``raw`` is :meth:`raw` at ``phi`` when the caller has it already."""
        return self.explorer.act(self._preferences(self.raw(phi) if raw is None else raw), rng)

    def greedy(self, obs: Any, run: Any, rng: np.random.Generator) -> np.ndarray:
        """Greedy actions (n,) at states ``obs`` (n, d) with the parameters of runs ``run`` (n,);
        ties are broken uniformly at random."""
        return greedy_action(self.raw(self.phi(obs), np.asarray(run)), rng)

    def reset_exploration(self, rng: np.random.Generator, mask: Any = None) -> None:
        """Restart the explorer's state (all lanes, or those in ``mask``), at episode starts."""
        self.explorer.reset(rng, mask)

    def _check_transition(self, a: Any, r: Any, terminated: Any) -> tuple[np.ndarray, ...]:
        a = np.asarray(a)
        if a.shape != (self.n_lanes,) or a.dtype.kind not in "iu":
            raise ValueError(f"a must be {self.n_lanes} action indices (one per lane), got shape {a.shape}")
        r = np.asarray(r, dtype=float)
        terminated = np.asarray(terminated, dtype=bool)
        if r.shape != (self.n_lanes,) or terminated.shape != (self.n_lanes,):
            raise ValueError(
                f"r and terminated must have shape ({self.n_lanes},), got {r.shape} and {terminated.shape}"
            )
        return a, r, terminated


class QLearner(_LinearLearner):
    """Q-learning, linear in sparse features, batched over ``runs`` and ``n_envs`` parallel envs.

    ``Q(s, a) = sum_{i in phi(s)} w[i, a]``; per transition, with a *per-step* step size::

        delta = r dt + gamma**dt max_b Q(s', b) - Q(s, a)       (gamma**dt max Q(s') = 0 if terminal)
        w[i, a] <- w[i, a] + (alpha / k) delta   for the k features i in phi(s)

    so ``Q(s, a)`` itself moves by ``alpha delta`` (Watkins 1989; Sutton & Barto 2018 eq. 6.8,
    section 9.5.4); the lanes of a run add their updates (scaled beyond ``LANE_CEILING`` envs).
    ``alpha`` is a number or one per run; ``w`` (runs, F, A) starts at ``Q0 / k``, so that
    ``Q(s, a) = Q0`` everywhere (0 is optimistic when rewards are negative).
    """

    def __init__(
        self,
        features: TileCoding | StateAggregation | StateGrid,
        n_actions: int,
        *,
        dt: float,
        gamma: float,
        alpha: Any,
        runs: int = 1,
        n_envs: int = 1,
        explorer: Any = 0.1,
        Q0: float = 0.0,
    ) -> None:
        super().__init__(features, n_actions, dt=dt, gamma=gamma, runs=runs, n_envs=n_envs, explorer=explorer)
        self.alpha = _per_run("alpha", alpha, self.runs, high=1.0)
        self.w = np.full((self.runs, self.F, self.n_actions), check_real("Q0", Q0) / self.k)
        self._step = (self.alpha * self.lane_scale / self.k)[self.lane_run]

    def q_values(self, phi: np.ndarray, run: Any = None) -> np.ndarray:
        """``Q(s, .)`` (n, A) at features ``phi`` (n, k) with the parameters of ``run`` (default: the lanes)."""
        return self.raw(phi, run)

    def _preferences(self, raw: np.ndarray) -> np.ndarray:
        return raw

    def update(
        self,
        phi: np.ndarray,
        a: Any,
        r: Any,
        phi_next: np.ndarray,
        terminated: Any,
        raw: np.ndarray | None = None,
    ) -> np.ndarray:
        """One Q-learning step of every lane (``r`` the env's per-step reward); returns ``delta``
        (n_lanes,). ``raw``: ``Q(s, .)`` at ``phi`` if the caller computed it already (in :meth:`act`)."""
        a, r, terminated = self._check_transition(a, r, terminated)
        return self.update_at(self._rows(phi, None), a, r, self._rows(phi_next, None), terminated, raw)

    def update_at(
        self,
        rows: np.ndarray,
        a: np.ndarray,
        r: np.ndarray,
        rows_next: np.ndarray,
        terminated: np.ndarray,
        raw: np.ndarray | None = None,
    ) -> np.ndarray:
        """:meth:`update` at precomputed row indices ``run * F + phi`` of the lanes (n_lanes, k),
        without its checks (the trainer's hot loop computes each state's rows once)."""
        A = self.n_actions
        table = self.w.reshape(-1, A)
        q_sa = self._at_actions(self._sum(table, rows) if raw is None else raw, a)
        q_next = row_max(self._sum(table, rows_next))
        if terminated.any():  # (no where() when nothing ends: the same numbers)
            q_next = np.where(terminated, 0.0, q_next)
        delta = r + self.gamma_dt * q_next - q_sa
        self._add(self.w, rows * A + a[:, None], self._step * delta)
        return delta


class AdvantageLearner(_LinearLearner):
    """Advantage updating (Baird 1994; Tallec, Blier & Ollivier 2019, Algorithm 2), linear in
    sparse features, batched over ``runs`` and ``n_envs`` parallel envs.

    ``V(s) = sum_{i in phi(s)} v[i]``, ``Abar(s, a) = sum_{i in phi(s)} w[i, a]`` and the
    normalized advantage ``A(s, a) = Abar(s, a) - max_b Abar(s, b)``, zero at the greedy action.
    With the reward density ``r = (per-step reward) / dt``::

        delta = r + (gamma**dt V(s') - V(s)) / dt - A(s, a)      (V(s') = 0 if terminal)
        v[i]    <- v[i]    + (alpha_V dt / k) delta     for the k features i in phi(s)
        w[i, a] <- w[i, a] + (alpha_A dt / k) delta

    (the lanes of a run add their updates, scaled beyond ``LANE_CEILING`` envs).
    ``alpha_V`` and ``alpha_A`` are rates per second (numbers or one per run): the step sizes
    ``alpha dt`` shrink with ``dt`` so that a second of experience changes the estimates by the
    same amount at every ``dt``. ``v`` (runs, F) starts at ``V0 / k`` (so ``V(s) = V0``), ``w``
    (runs, F, A) at 0 (``A = 0``: no action preferred).
    """

    def __init__(
        self,
        features: TileCoding | StateAggregation | StateGrid,
        n_actions: int,
        *,
        dt: float,
        gamma: float,
        alpha_v: Any,
        alpha_a: Any,
        runs: int = 1,
        n_envs: int = 1,
        explorer: Any = 0.1,
        V0: float = 0.0,
    ) -> None:
        super().__init__(features, n_actions, dt=dt, gamma=gamma, runs=runs, n_envs=n_envs, explorer=explorer)
        # The steps alpha dt must stay in (0, 1]: a larger step overshoots its target.
        self.alpha_v = _per_run("alpha_v", alpha_v, self.runs, high=1.0 / self.dt)
        self.alpha_a = _per_run("alpha_a", alpha_a, self.runs, high=1.0 / self.dt)
        self.v = np.full((self.runs, self.F), check_real("V0", V0) / self.k)
        self.w = np.zeros((self.runs, self.F, self.n_actions))
        # (gamma**dt - 1) / dt without cancellation: -rho + O(dt), rho = -log(gamma) per second.
        self.decay_rate = float(np.expm1(self.dt * np.log(self.gamma)) / self.dt)
        self._step_v = (self.alpha_v * self.dt * self.lane_scale / self.k)[self.lane_run]
        self._step_a = (self.alpha_a * self.dt * self.lane_scale / self.k)[self.lane_run]
        self._raw_max: tuple[Any, Any] = (None, None)

    def state_values(self, phi: np.ndarray, run: Any = None) -> np.ndarray:
        """``V(s)`` (n,) at features ``phi`` (n, k) with the parameters of ``run`` (default: the lanes)."""
        return self._sum(self.v.reshape(-1), self._rows(phi, run))

    def advantages(self, phi: np.ndarray, run: Any = None) -> np.ndarray:
        """The normalized advantages ``A(s, .) = Abar(s, .) - max_b Abar(s, b)`` (n, A): 0 at the greedy action."""
        return self._preferences(self.raw(phi, run))

    def _preferences(self, raw: np.ndarray) -> np.ndarray:
        m = row_max(raw)
        self._raw_max = (raw, m)  # update_at from the same raw (the trainer's next call) reuses m
        return raw - m[:, None]

    def q_values(self, phi: np.ndarray, run: Any = None) -> np.ndarray:
        """``Q(s, a) = V(s) + dt A(s, a)`` (n, A) (Tallec et al. 2019, eq. 9)."""
        return self.state_values(phi, run)[:, None] + self.dt * self.advantages(phi, run)

    def update(
        self,
        phi: np.ndarray,
        a: Any,
        r: Any,
        phi_next: np.ndarray,
        terminated: Any,
        raw: np.ndarray | None = None,
    ) -> np.ndarray:
        """One advantage-updating step of every lane; ``r`` is the env's per-step reward
        (``r dt``). Returns ``delta`` (n_lanes,), in reward per second. ``raw``: ``Abar(s, .)`` at
        ``phi`` if the caller computed it already (in :meth:`act`)."""
        a, r, terminated = self._check_transition(a, r, terminated)
        return self.update_at(self._rows(phi, None), a, r, self._rows(phi_next, None), terminated, raw)

    def update_at(
        self,
        rows: np.ndarray,
        a: np.ndarray,
        r: np.ndarray,
        rows_next: np.ndarray,
        terminated: np.ndarray,
        raw: np.ndarray | None = None,
    ) -> np.ndarray:
        """:meth:`update` at precomputed row indices ``run * F + phi`` of the lanes (n_lanes, k),
        without its checks (the trainer's hot loop computes each state's rows once)."""
        A, dt = self.n_actions, self.dt
        v = self.v.reshape(-1)
        abar = self._sum(self.w.reshape(-1, A), rows) if raw is None else raw
        cached = self._raw_max
        adv = self._at_actions(abar, a) - (cached[1] if cached[0] is abar else row_max(abar))  # A(s, a)
        v_s = self._sum(v, rows)
        v_next = self._sum(v, rows_next)
        if terminated.any():  # (no where() when nothing ends: the same numbers)
            v_next = np.where(terminated, 0.0, v_next)
        drift = (v_next - v_s) / dt + v_next * self.decay_rate  # (gamma**dt V' - V) / dt
        delta = r / dt + drift - adv
        self._add(self.v, rows, self._step_v * delta)
        self._add(self.w, rows * A + a[:, None], self._step_a * delta)
        return delta
