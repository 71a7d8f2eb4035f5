"""Many copies of a continuous system stepped at once with NumPy (gymnasium's ``VectorEnv`` API).

::

    import gymnasium as gym, qlearn_edu
    envs = gym.make_vec("qlearn_edu/Pendulum-v0", num_envs=256, dt=0.01)   # vector entry point
    obs, infos = envs.reset(seed=0)                 # obs (256, 2)
    obs, r, terminated, truncated, infos = envs.step(actions)   # actions (256,) ints

Copy ``i`` follows exactly the single env :class:`~qlearn_edu.continuous.envs.ContinuousEnv`
(same integrator, reward ``r dt``, termination, truncation after ``episode_seconds``).

Autoreset: ``"same_step"`` (default) resets a finished copy inside the step that ended it: the
returned observation is the new start, and the last observation of the episode is in
``infos["final_obs"]`` (an (n, d) array, valid where ``infos["_final_obs"]`` is True) — what a
TD learner needs to bootstrap through a truncation. ``"next_step"`` is gymnasium's default: the
step after an episode's end only resets that copy (its reward is 0 and its flags are False).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from .._checks import as_array, check_int
from .continuous_grid import ContinuousGrid
from .drift1d import Drift1D
from .envs import episode_steps
from .pendulum import Pendulum
from .system import ContinuousSystem, check_dt, make_system
from .timescale import discretized_gamma

__all__ = ["ContinuousGridVectorEnv", "ContinuousVectorEnv", "Drift1DVectorEnv", "PendulumVectorEnv"]

_MODES = {"same_step": AutoresetMode.SAME_STEP, "next_step": AutoresetMode.NEXT_STEP}


class ContinuousVectorEnv(VectorEnv):
    """``num_envs`` copies of a continuous system sampled every ``dt`` seconds, stepped together.

    Attributes ``state`` (num_envs, d) (the integrators' states; assign a new array to move the
    copies, do not edit it in place), ``steps`` (num_envs,) and ``time`` (num_envs,) seconds since
    each copy's reset; ``gamma = gamma_per_second**dt``.
    ``infos["time"]`` after a step holds each copy's physical time at the end of that step.
    """

    def __init__(
        self,
        system: ContinuousSystem | str,
        *,
        num_envs: int,
        dt: float,
        episode_seconds: float,
        continuous_actions: bool = False,
        autoreset_mode: str | AutoresetMode = "same_step",
        render_mode: str | None = None,
        **system_kwargs: Any,
    ) -> None:
        if render_mode is not None:  # gymnasium's make_vec passes it on
            raise ValueError(
                f"render_mode must be None for the NumPy vector env (it does not render), got {render_mode!r}; "
                f"use gym.make_vec(..., vectorization_mode='sync') to render each copy"
            )
        self.system = make_system(system, **system_kwargs)
        self.num_envs = check_int("num_envs", num_envs, low=1)
        self.dt = check_dt(dt)
        self.episode_seconds = float(episode_seconds)
        self.max_steps = episode_steps(episode_seconds, self.dt)
        self.gamma_per_second = self.system.gamma
        self.gamma = discretized_gamma(self.system.gamma, self.dt)
        if isinstance(autoreset_mode, AutoresetMode):
            mode = autoreset_mode
        elif autoreset_mode in _MODES:
            mode = _MODES[autoreset_mode]
        else:
            raise ValueError(
                f"autoreset_mode must be one of {', '.join(map(repr, _MODES))}; got {autoreset_mode!r}"
            )
        if mode not in _MODES.values():
            raise ValueError(f"autoreset_mode {mode} is not supported; use 'same_step' or 'next_step'")
        self.autoreset_mode = mode
        self.metadata = {"autoreset_mode": mode, "render_modes": []}
        self.continuous_actions = bool(continuous_actions)
        sys_ = self.system
        self.single_observation_space = spaces.Box(sys_.low, sys_.high, dtype=np.float64)
        if self.continuous_actions:
            self.single_action_space = spaces.Box(
                sys_.action_low.astype(np.float32), sys_.action_high.astype(np.float32), dtype=np.float32
            )
        else:
            self.single_action_space = spaces.Discrete(sys_.n_actions)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.state: np.ndarray | None = None
        self.steps = np.zeros(self.num_envs, dtype=np.int64)
        self._done = np.zeros(self.num_envs, dtype=bool)
        # (state, wrap(state)) of the last observation: the next step's reward reuses the wrap.
        self._wrapped: tuple[np.ndarray, np.ndarray] | None = None

    @property
    def time(self) -> np.ndarray:
        """Seconds since each copy's reset, ``steps * dt``."""
        return self.steps * self.dt

    def controls(self, actions: Any) -> np.ndarray:
        """Control values (num_envs, m) of a batch of actions (indices, or control vectors)."""
        n, sys_ = self.num_envs, self.system
        if not self.continuous_actions:
            return sys_.actions[self._action_indices(actions)]
        u = as_array("actions", actions)
        if u.shape == (n,) and sys_.action_dim == 1:
            u = u[:, None]
        if u.shape != (n, sys_.action_dim):
            raise ValueError(f"actions must have shape ({n}, {sys_.action_dim}), got {u.shape}")
        return np.clip(u, sys_.action_low, sys_.action_high)

    def _action_indices(self, actions: Any) -> np.ndarray:
        """``actions`` checked as ``num_envs`` discrete action indices."""
        n, n_actions = self.num_envs, self.system.n_actions
        a = np.asarray(actions)
        if a.shape != (n,) or a.dtype.kind not in "iu":
            raise ValueError(f"actions must be {n} integers in [0, {n_actions - 1}], got {actions!r}")
        # One reduction: as unsigned 64-bit integers, negative indices are huge.
        top = a.view(np.uint64).max() if a.dtype == np.int64 else (a.max() if a.min() >= 0 else n_actions)
        if top >= n_actions:
            raise ValueError(f"actions must be {n} integers in [0, {n_actions - 1}], got {actions!r}")
        return a

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """Reset every copy; ``options={"state": s0}`` starts them all at ``s0`` (d,) or (num_envs, d)."""
        super().reset(seed=seed)
        options = options or {}
        if "state" in options:
            s0 = self.system.check_state(np.asarray(options["state"], dtype=float), "options['state']")
            self.state = np.broadcast_to(s0, (self.num_envs, self.system.state_dim)).copy()
        else:
            self.state = self.system.sample_start(self.np_random, self.num_envs)
        self.steps = np.zeros(self.num_envs, dtype=np.int64)
        self._done = np.zeros(self.num_envs, dtype=bool)
        obs = self.system.wrap(self.state)
        self._wrapped = (self.state, obs.copy())
        return obs, {"time": self.time.astype(float)}

    def step(self, actions: Any):
        if self.state is None:
            raise RuntimeError("call reset() before step()")
        sys_, dt = self.system, self.dt
        s = self.state
        if self.continuous_actions:
            u = self.controls(actions)
            s_next = sys_.step(s, u, dt)
            reward = sys_.reward_density(s, u) * dt
        else:
            # The observation of s returned by the last step is wrap(s): step_actions may use it.
            cached = self._wrapped
            wrapped = cached[1] if cached is not None and cached[0] is s else None
            s_next, reward = sys_.step_actions(s, self._action_indices(actions), dt, wrapped)
        self.steps = self.steps + 1
        if type(sys_).terminal is ContinuousSystem.terminal:  # no terminal region (the pendulum)
            terminated = np.zeros(self.num_envs, dtype=bool)
            truncated = self.steps >= self.max_steps
        else:
            terminated = sys_.terminal(s_next)
            if terminated.any():
                reward = reward + np.where(terminated, sys_.terminal_reward(s_next), 0.0)
            truncated = ~terminated & (self.steps >= self.max_steps)
        infos: dict[str, Any] = {}
        if self.autoreset_mode is AutoresetMode.NEXT_STEP:
            # Copies that ended at the previous step only reset now.
            was_done = self._done
            if was_done.any():
                s_next[was_done] = sys_.sample_start(self.np_random, int(was_done.sum()))
                self.steps[was_done] = 0
                reward[was_done] = 0.0
                terminated[was_done] = False
                truncated[was_done] = False
            self._done = terminated | truncated
            self.state, self._wrapped = s_next, None
            infos["time"] = self.time.astype(float)
            return sys_.wrap(s_next), reward, terminated, truncated, infos
        done = terminated | truncated
        infos["time"] = self.steps * self.dt
        obs = sys_.wrap(s_next)
        if done.any():
            infos["final_obs"] = obs
            infos["_final_obs"] = done.copy()
            s_next = s_next.copy()
            s_next[done] = sys_.sample_start(self.np_random, int(done.sum()))
            self.steps[done] = 0
            obs = obs.copy()
            obs[done] = sys_.wrap(s_next[done])
        self.state = s_next
        self._wrapped = (s_next, obs.copy())  # a copy: the caller may change the obs it gets
        return obs, reward, terminated, truncated, infos


class Drift1DVectorEnv(ContinuousVectorEnv):
    """Vector entry point of ``qlearn_edu/Drift1D-v0`` (defaults as :class:`~.envs.Drift1DEnv`)."""

    def __init__(
        self, *, num_envs: int = 1, dt: float = 0.01, episode_seconds: float = 5.0, **kw: Any
    ) -> None:
        opts = {k: kw.pop(k) for k in ("continuous_actions", "autoreset_mode", "render_mode") if k in kw}
        super().__init__(Drift1D(**kw), num_envs=num_envs, dt=dt, episode_seconds=episode_seconds, **opts)


class ContinuousGridVectorEnv(ContinuousVectorEnv):
    """Vector entry point of ``qlearn_edu/ContinuousGrid-v0`` (defaults as :class:`~.envs.ContinuousGridEnv`)."""

    def __init__(
        self, *, num_envs: int = 1, dt: float = 0.05, episode_seconds: float = 20.0, **kw: Any
    ) -> None:
        opts = {k: kw.pop(k) for k in ("continuous_actions", "autoreset_mode", "render_mode") if k in kw}
        super().__init__(
            ContinuousGrid(**kw), num_envs=num_envs, dt=dt, episode_seconds=episode_seconds, **opts
        )


class PendulumVectorEnv(ContinuousVectorEnv):
    """Vector entry point of ``qlearn_edu/Pendulum-v0`` (defaults as :class:`~.envs.PendulumEnv`)."""

    def __init__(
        self, *, num_envs: int = 1, dt: float = 0.05, episode_seconds: float = 10.0, **kw: Any
    ) -> None:
        opts = {k: kw.pop(k) for k in ("continuous_actions", "autoreset_mode", "render_mode") if k in kw}
        super().__init__(Pendulum(**kw), num_envs=num_envs, dt=dt, episode_seconds=episode_seconds, **opts)
