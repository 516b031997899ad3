"""The Rust vector env (``sasavan-vec-env``) as a Gymnasium ``VectorEnv``."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from sasavan import _native
from sasavan.env import env_config_json
from sasavan.spaces import action_space, observation_space


class AudioGoalVectorEnv(VectorEnv):
    """``num_envs`` AudioGoal envs stepped in parallel on Rust worker threads, the GIL released
    while they step. ``gymnasium.make_vec("sasavan/AudioGoal-v0", num_envs=...)`` builds it.

    Takes the keyword arguments of `sasavan.env.AudioGoalEnv`, plus ``threads`` (default: one
    per core). With the shuffled order (train) every env draws from all episodes, env ``i``
    seeded ``seed + i``; with the sequential order (val, test) env ``i`` runs episodes ``i, i
    + n, ...``, so the envs together run the split once.

    Auto-reset is same-step (``metadata["autoreset_mode"]``): when an episode ends, the step
    returns the next episode's first observation and info, while ``info["final_obs"]`` and
    ``info["final_info"]`` (with ``metrics``) hold the ended episode's last, masked by
    ``info["_final_obs"]`` / ``info["_final_info"]``, as Gymnasium's own vector envs do.
    """

    metadata = {"autoreset_mode": AutoresetMode.SAME_STEP, "render_modes": []}

    def __init__(
        self,
        num_envs: int = 1,
        family: str = "apartment",
        split: str = "train",
        sounds: str = "heard",
        env_config: dict | str | None = None,
        episode_order: str | None = None,
        max_episode_steps: int | None = None,
        scenes_root: str | None = None,
        threads: int | None = None,
        render_mode: str | None = None,
        sound_bank: str = "embedded",
        held_out_families: list[str] | None = None,
        sound_seed: int = 0,
    ):
        if render_mode is not None:
            raise ValueError(f"render_mode: {render_mode!r} is not supported (none are)")
        if not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"num_envs: must be a positive integer, got {num_envs!r}")
        self._native = _native.NativeVecEnv(
            int(num_envs),
            family,
            split,
            sounds,
            env_config_json(env_config),
            episode_order,
            max_episode_steps,
            None if scenes_root is None else str(scenes_root),
            threads,
            sound_bank,
            None if held_out_families is None else [str(f) for f in held_out_families],
            int(sound_seed),
        )
        self.num_envs = int(num_envs)
        self.single_observation_space = observation_space(self._native.spaces)
        self.single_action_space = action_space()
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.num_sound_classes = self._native.train_class_count

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """Resets every env; env ``i`` gets seed ``seed + i``. Only one integer seed (or none)."""
        if seed is not None and not isinstance(seed, (int, np.integer)):
            raise ValueError(f"seed: one integer (env i gets seed + i) or None, got {seed!r}")
        super().reset(seed=seed)
        return self._native.reset(None if seed is None else int(seed))

    def step(self, actions):
        actions = np.ascontiguousarray(actions, dtype=np.int64).reshape(-1)
        obs, rewards, terminated, truncated, info, final_obs = self._native.step(actions)
        if final_obs:
            batched = np.full(self.num_envs, None, dtype=object)
            for i, last in final_obs:
                batched[i] = last
            info["final_obs"] = batched
            info["_final_obs"] = info["_final_info"]
        return obs, rewards, terminated, truncated, info

    def close_extras(self, **kwargs: Any):
        self._native.close()
