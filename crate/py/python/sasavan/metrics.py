"""Navigation metrics, computed by the simulator's own ``metrics`` module (the numbers the
trainer, the CLI evaluator and the viewer report): success rate (SR), SPL, SoftSPL, SNA and the
distance to the goal, with the SoundSpaces names."""

from __future__ import annotations

from collections.abc import Iterable

from sasavan import _native

#: One episode's metrics from its outcome (keyword arguments: ``success``,
#: ``start_distance_m``, ``final_distance_m``, ``dataset_geodesic_m``, ``path_length_m``,
#: ``min_actions``, ``actions_taken``), as the env computes them at the episode's end.
episode_metrics = _native.episode_metrics


def summarize(episodes: Iterable[dict]) -> dict:
    """The mean of every metric over episodes given as ``info["metrics"]`` dicts, and their
    count under ``episodes``."""
    return _native.summarize(list(episodes))


def success_rate(episodes: Iterable[dict]) -> float:
    """SR: the fraction of episodes that ended with STOP on the goal."""
    return summarize(episodes)["success"]


def spl(episodes: Iterable[dict]) -> float:
    """SPL: success weighted by the shortest path over the path walked."""
    return summarize(episodes)["spl"]


def sna(episodes: Iterable[dict]) -> float:
    """SNA: success weighted by the fewest actions over the actions taken."""
    return summarize(episodes)["sna"]
