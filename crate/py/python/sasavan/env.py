"""One AudioGoal environment under the Gymnasium API."""

from __future__ import annotations

import json
from typing import Any

import gymnasium as gym

from sasavan import _native
from sasavan.spaces import action_space, observation_space

ACTIONS = ("STOP", "MOVE_FORWARD", "TURN_LEFT", "TURN_RIGHT")


def env_config_json(env_config: dict | str | None) -> str | None:
    """The simulator's ``EnvConfig`` as JSON text (a dict such as a model card's
    ``config["env"]``, or JSON text already); missing fields keep their defaults."""
    if env_config is None or isinstance(env_config, str):
        return env_config
    if not isinstance(env_config, dict):
        raise TypeError(f"env_config: expected a dict or JSON text, got {type(env_config).__name__}")
    return json.dumps(env_config)


class AudioGoalEnv(gym.Env):
    """SoundSpaces' AudioGoal task on the committed scenes and episodes.

    Args:
        family: ``"apartment"`` (Replica-scale) or ``"house"`` (Matterport3D-scale).
        split: ``"train"``, ``"val"`` or ``"test"``.
        sounds: ``"heard"`` (training sound categories), ``"unheard"`` (the split's held-out
            ones; val and test only) or ``"unheard_family"`` (the unheard tasks with sounds of
            the families in ``held_out_families``, kinds of sound never trained on).
        sound_bank: where the sounds come from, as a training config's ``data.sounds``:
            ``"embedded"`` (the procedural bank, no files; default), ``"real"`` (the recorded
            pack, fetched by ``sasavan sounds fetch`` into ``$SASAVAN_SOUND_CACHE`` or
            ``.cache/sound-pack``) or ``"both"`` (what the shipped recipe-v2 models train on).
            Other than the embedded bank, each episode's sound is re-drawn from the bank's
            categories of the split, seeded by ``sound_seed``.
        held_out_families: sound families moved out of training (a config's
            ``data.held_out_families``, e.g. ``["voice", "water", "nature_crowd"]``); their
            sounds leave the training set and make up ``sounds="unheard_family"``.
        sound_seed: the seed of the re-drawn sounds; the trainer uses the run's seed for the
            train split and the seed + 1 for validation, so ``sound_seed=0`` on the train split
            gives a seed-0 run's training sounds.
        env_config: the simulator's ``EnvConfig`` as a dict (e.g. a model card's
            ``config["env"]``); depth and audio settings, reward, success distance.
        episode_order: ``"shuffled"`` (default for train) or ``"sequential"`` (default for val
            and test: the dataset's order).
        max_episode_steps: the step limit (default 500, SoundSpaces').
        scenes_root: the ``scenes/`` folder (default ``$SASAVAN_SCENES``, ``./scenes``, or the
            checkout the package was built from).
        zero_copy: return read-only views of the simulator's own buffers instead of fresh
            arrays. Saves one copy per step, but the env's caches hand the same buffer to later
            steps, so observations may share memory, which Gymnasium's contract (and
            ``check_env``) forbids. Off by default.
        shard: ``(index, count)``: only episodes ``index, index + count, ...`` (``count``
            disjoint shards hold every episode once; for sharded evaluation).

    ``info`` holds the
    SA² targets ``sound_class_id`` (−1 for a sound outside the training classes) and
    ``location_target`` (``[sin yaw, cos yaw, sin pitch]`` of the source in the agent's
    frame), the privileged ``distance_to_goal``, ``shortest_path_action``, ``node``,
    ``rotation`` and ``goal_node`` (for oracles and metrics, never policy inputs) and, on the
    step that ends an episode, ``metrics`` (``success``, ``spl``, ``softspl``, ``sna``,
    ``distance_to_goal``, ...). ``terminated`` means the agent called STOP, ``truncated`` that
    the step limit cut the episode.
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
        zero_copy: bool = False,
        shard: tuple[int, int] | None = None,
        render_mode: str | None = None,
        sound_bank: str = "embedded",
        held_out_families: list[str] | None = None,
        sound_seed: int = 0,
    ):
        if render_mode is not None:
            raise ValueError(f"render_mode: {render_mode!r} is not supported (none are)")
        self._native = _native.NativeEnv(
            family,
            split,
            sounds,
            env_config_json(env_config),
            episode_order,
            max_episode_steps,
            None if scenes_root is None else str(scenes_root),
            bool(zero_copy),
            None if shard is None else (int(shard[0]), int(shard[1])),
            sound_bank,
            None if held_out_families is None else [str(f) for f in held_out_families],
            int(sound_seed),
        )
        sizes = self._native.spaces
        self.observation_space = observation_space(sizes)
        self.action_space = action_space()
        self.num_episodes = self._native.num_episodes
        self.num_sound_classes = self._native.train_class_count

    @property
    def episode_sounds(self) -> list[str | None]:
        """Each episode's sound category (e.g. ``"real/dog_bark"``), in the env's episode
        order (the dataset's, or the shard's)."""
        return self._native.episode_sounds

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """Starts the next episode; a seed re-seeds the simulator and rewinds the episode order
        (the same seed gives the same episodes and observations)."""
        super().reset(seed=seed)
        return self._native.reset(seed)

    def step(self, action):
        return self._native.step(int(action))
