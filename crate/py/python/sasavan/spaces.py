"""The observation and action spaces both envs share, from the native env's sizes."""

import numpy as np
from gymnasium import spaces


def observation_space(sizes: dict) -> spaces.Dict:
    """``depth`` H×W×1 in [0, 1] (metres up to the maximum when not normalised) and the binaural
    log1p ``spectrogram`` F×T×2 (65×26×2 at 16 kHz), SoundSpaces' names and layouts. The
    spectrogram has no tight upper bound; the largest float32 is SoundSpaces' own choice."""
    return spaces.Dict(
        {
            "depth": spaces.Box(0.0, float(sizes["depth_high"]), tuple(sizes["depth_shape"]), np.float32),
            "spectrogram": spaces.Box(0.0, np.finfo(np.float32).max, tuple(sizes["spectrogram_shape"]), np.float32),
        }
    )


def action_space() -> spaces.Discrete:
    """STOP, MOVE_FORWARD, TURN_LEFT, TURN_RIGHT: the SoundSpaces action ids 0–3."""
    return spaces.Discrete(4)
