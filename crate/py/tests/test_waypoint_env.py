"""AV-WaN's waypoint env under Gymnasium: check_env passes, the maps come in their reference
sizes, a waypoint runs at most 10 primitive steps whose rewards add up to the step's, STOP ends
the episode, and a seed gives the same episode."""

import math
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import sasavan

AHEAD_2 = 2 * 9 + 4  # two lattice steps straight ahead (row 2, column 4)


def make(**kwargs):
    return gym.make(sasavan.WAYPOINT_ENV_ID, family="apartment", split="val", **kwargs)


def test_check_env_passes_without_warnings():
    env = make(sounds="unheard")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped)
    env.close()


def test_observations_hold_the_maps_in_the_reference_sizes():
    env = make()
    obs, info = env.reset(seed=0)
    assert env.action_space == gym.spaces.Discrete(81)
    shapes = {k: v.shape for k, v in obs.items()}
    assert shapes == {"depth": (128, 128, 1), "spectrogram": (65, 26, 2), "gm": (200, 200, 2), "am": (20, 20, 1), "action_map": (9, 9, 1)}
    assert env.observation_space.contains(obs)
    assert obs["gm"][..., 1].sum() > 0, "the first depth frame already explored some cells"
    assert "execution" not in info and len(info["map_cell"]) == 2


def test_a_waypoint_is_up_to_ten_primitive_steps_whose_rewards_sum_to_the_step():
    env = make()
    env.reset(seed=1)
    for _ in range(6):
        obs, reward, terminated, truncated, info = env.step(AHEAD_2)
        x = info["execution"]
        assert x["waypoint"] == AHEAD_2 and 1 <= len(x["primitive_actions"]) <= 10
        assert len(x["primitive_rewards"]) == len(x["primitive_actions"])
        assert math.isclose(reward, sum(x["primitive_rewards"]), rel_tol=1e-5, abs_tol=1e-6)
        assert x["end"] in {"reached", "unreachable", "step_budget", "episode_ended"}
        assert sasavan.STOP_WAYPOINT not in x["primitive_actions"] or x["primitive_actions"] == [0]
        if terminated or truncated:
            break


def test_the_centre_waypoint_stops_the_episode_with_its_metrics():
    env = make()
    env.reset(seed=2)
    obs, reward, terminated, truncated, info = env.step(sasavan.STOP_WAYPOINT)
    assert terminated and not truncated
    assert info["execution"]["primitive_actions"] == [0] and info["execution"]["end"] == "episode_ended"
    assert set(info["metrics"]) >= {"success", "spl", "softspl", "sna", "distance_to_goal"}


def test_the_same_seed_gives_the_same_episode():
    def run(seed):
        env = make()
        obs, _ = env.reset(seed=seed)
        out = [obs["gm"].copy()]
        for w in [AHEAD_2, 30, 50, AHEAD_2]:
            obs, reward, *_ = env.step(w)
            out += [obs["gm"].copy(), obs["spectrogram"].copy(), np.float32(reward)]
        return out

    a, b = run(7), run(7)
    assert all(np.array_equal(x, y) for x, y in zip(a, b))


def test_bad_waypoints_and_configs_name_the_argument():
    env = make()
    env.reset(seed=0)
    with pytest.raises(ValueError, match="^waypoint: waypoint index 81"):
        env.step(81)
    with pytest.raises(ValueError, match="^waypoint: -1"):
        env.step(-1)
    with pytest.raises(ValueError, match="^env_config: maps"):
        make(env_config={"env": {}, "maps": {"cell_m": 0.1}})
