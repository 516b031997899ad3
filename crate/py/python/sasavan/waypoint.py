"""AV-WaN's waypoint env (``sasavan/AudioGoalWaypoint-v0``) under the Gymnasium API."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from sasavan import _native
from sasavan.env import env_config_json
from sasavan.spaces import observation_space

STOP_WAYPOINT = 40
"""The centre of the 9 × 9 lattice: the agent's own cell, which means STOP."""


def waypoint_observation_space(sizes: dict) -> spaces.Dict:
    """The primitive observation (``depth``, ``spectrogram``) plus AV-WaN's maps, by their
    SoundSpaces names: ``gm`` the egocentric geometric map S×S×2 (obstacle, explored; 200² in the
    apartment family, 400² in the house), ``am`` the egocentric acoustic map 20×20×1 (the sound's
    intensity where the agent has been) and ``action_map`` 9×9×1 (1 where a waypoint's cell is
    not a known obstacle: the policy's mask over waypoints)."""
    primitive = observation_space(sizes)
    f32max = np.finfo(np.float32).max
    return spaces.Dict(
        {
            **primitive.spaces,
            "gm": spaces.Box(0.0, 1.0, tuple(sizes["gm_shape"]), np.float32),
            "am": spaces.Box(0.0, f32max, tuple(sizes["am_shape"]), np.float32),
            "action_map": spaces.Box(0.0, 1.0, tuple(sizes["action_map_shape"]), np.float32),
        }
    )


class AudioGoalWaypointEnv(gym.Env):
    """The AudioGoal task with AV-WaN's action space: one step is one of 81 waypoints on a 9 × 9
    lattice around the agent (0.5 m apart in the apartment family, 1 m in the house; row-major
    with the agent facing up, 40 = STOP), walked by the simulator's shortest-path planner in at
    most 10 primitive steps. The reward is the waypoint's primitive rewards summed (AV-WaN's
    distance scale 0.25).

    Takes the keyword arguments of `sasavan.env.AudioGoalEnv` (family, split, sounds, the sound
    bank, scenes_root, ...) except ``zero_copy`` and ``shard``; ``env_config`` is a
    ``WaypointEnvConfig`` here (``{"env": {...}, "maps": {...}}``), by default the reference's
    setup for the family (128×128 depth, the family's maps). ``info`` is the primitive env's
    after the waypoint's last step (the SA² targets, ``metrics`` at the end) plus ``map_cell``,
    ``map_heading`` and ``execution``: the ``waypoint``, its ``target_cell``, the
    ``primitive_actions`` and ``primitive_rewards`` it took and why it ended (``end``:
    ``reached``, ``unreachable``, ``step_budget`` or ``episode_ended``).
    """

    metadata = {"render_modes": []}

    def __init__(
        self,
        family: str = "apartment",
        split: str = "train",
        sounds: str = "heard",
        env_config: dict | str | None = None,
        episode_order: str | None = None,
        max_episode_steps: int | None = None,
        scenes_root: str | None = None,
        render_mode: str | None = None,
        sound_bank: str = "embedded",
        held_out_families: list[str] | None = None,
        sound_seed: int = 0,
    ):
        if render_mode is not None:
            raise ValueError(f"render_mode: {render_mode!r} is not supported (none are)")
        self._native = _native.NativeWaypointEnv(
            family,
            split,
            sounds,
            env_config_json(env_config),
            episode_order,
            max_episode_steps,
            None if scenes_root is None else str(scenes_root),
            sound_bank,
            None if held_out_families is None else [str(f) for f in held_out_families],
            int(sound_seed),
        )
        sizes = self._native.spaces
        self.observation_space = waypoint_observation_space(sizes)
        self.action_space = spaces.Discrete(int(sizes["waypoints"]))
        self.num_episodes = self._native.num_episodes
        self.num_sound_classes = self._native.train_class_count

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """Starts the next episode; a seed re-seeds the simulator and the planner."""
        super().reset(seed=seed)
        return self._native.reset(seed)

    def step(self, action):
        return self._native.step(int(action))
