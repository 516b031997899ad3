"""An exported sasavan policy (``models/*.onnx``), run by the same tract runner as the CLI
evaluator and the browser viewer."""

from __future__ import annotations

import json
import os

import numpy as np

from sasavan import _native


class Policy:
    """A loaded, contract-checked ONNX policy.

    ``step`` takes a batch of observations (``depth`` ``[N, H, W, 1]``, ``spectrogram``
    ``[N, F, T, 2]``, exactly as the vector env returns them) and the recurrent ``state``
    ``[1, N, S]`` (`initial_state` at an episode's start) and returns ``action_logits``,
    ``value``, the next ``state``, the SA² ``location`` prediction and ``class_logits``.
    Build the env with ``env_config=policy.env_config`` so that the observations match
    the ones it was trained on.
    """

    def __init__(self, path: str | os.PathLike):
        self._native = _native.Policy(os.fspath(path))
        card = self._native.model_card_json
        self.model_card: dict | None = None if card is None else json.loads(card)
        self.dims: dict = self._native.dims

    @property
    def env_config(self) -> dict | None:
        """The env settings the policy was trained with (its model card's ``config.env``)."""
        if self.model_card is None:
            return None
        return self.model_card.get("config", {}).get("env")

    @property
    def sound_options(self) -> dict:
        """The env arguments that give the sounds ``sasavan-train eval`` evaluates this policy on:
        its card's ``config.data.sounds`` as ``sound_bank``, ``config.data.held_out_families``,
        and ``config.run.seed + 1`` as ``sound_seed`` (the validation seed). Pass them to
        `sasavan.env.AudioGoalEnv` (``AudioGoalEnv(..., **policy.sound_options)``). Without a
        card: the embedded bank, nothing held out."""
        config = (self.model_card or {}).get("config", {})
        data, run = config.get("data", {}), config.get("run", {})
        return {
            "sound_bank": data.get("sounds", "embedded"),
            "held_out_families": list(data.get("held_out_families", [])),
            "sound_seed": (int(run.get("seed", 0)) + 1) % 2**64,
        }

    def initial_state(self, batch: int) -> np.ndarray:
        return self._native.initial_state(batch)

    def step(self, obs: dict, state: np.ndarray) -> dict:
        as_input = lambda a: np.ascontiguousarray(a, dtype=np.float32)  # noqa: E731
        return self._native.step(as_input(obs["depth"]), as_input(obs["spectrogram"]), as_input(state))

    def act(self, obs: dict, state: np.ndarray, rng: np.random.Generator | None = None):
        """Actions and the next state. With ``rng`` the actions are sampled from the policy, as
        the AV-Nav reference (and ``sasavan eval --model``) evaluates; without, they are greedy
        (ties to the lower id)."""
        out = self.step(obs, state)
        logits = out["action_logits"]
        if rng is None:
            return np.argmax(logits, axis=1), out["state"]
        probabilities = np.exp(logits - logits.max(axis=1, keepdims=True))
        probabilities /= probabilities.sum(axis=1, keepdims=True)
        draws = rng.random((len(logits), 1))
        actions = (probabilities.cumsum(axis=1) < draws).sum(axis=1).clip(0, logits.shape[1] - 1)
        return actions, out["state"]
