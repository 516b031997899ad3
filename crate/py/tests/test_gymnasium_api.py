"""The envs follow the Gymnasium 1.x API: check_env passes, make and make_vec build them, and
the vector env declares and implements same-step auto-reset."""

import warnings

import gymnasium as gym
import numpy as np
from gymnasium.utils.env_checker import check_env
from gymnasium.vector import AutoresetMode

import sasavan


def test_check_env_passes_without_warnings():
    env = gym.make("sasavan/AudioGoal-v0", family="apartment", split="val", sounds="unheard")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped)
    env.close()


def test_make_returns_observations_in_the_soundspaces_layout():
    env = gym.make("sasavan/AudioGoal-v0", family="apartment", split="test", sounds="heard")
    obs, info = env.reset(seed=3)
    assert obs["depth"].shape == (64, 64, 1) and obs["depth"].dtype == np.float32
    assert obs["spectrogram"].shape == (65, 26, 2) and obs["spectrogram"].dtype == np.float32
    assert env.observation_space.contains(obs)
    assert info["location_target"].shape == (3,)
    assert info["sound_class_id"] >= 0  # heard sounds are training classes
    env.close()


def test_observations_are_fresh_arrays_by_default_and_read_only_views_with_zero_copy():
    env = sasavan.AudioGoalEnv(family="apartment", split="val")
    first, _ = env.reset(seed=0)
    again, _ = env.reset(seed=0)  # the same pose: the simulator's caches answer
    assert first["depth"].flags.writeable and not np.shares_memory(first["depth"], again["depth"])
    viewing = sasavan.AudioGoalEnv(family="apartment", split="val", zero_copy=True)
    first, _ = viewing.reset(seed=0)
    again, _ = viewing.reset(seed=0)
    assert not first["depth"].flags.writeable and not first["depth"].flags.owndata
    assert np.shares_memory(first["depth"], again["depth"])  # one cached buffer, no copies
    np.testing.assert_array_equal(first["spectrogram"], env.reset(seed=0)[0]["spectrogram"])


def test_unheard_sounds_have_no_classifier_target():
    env = sasavan.AudioGoalEnv(family="apartment", split="val", sounds="unheard")
    _, info = env.reset(seed=0)
    assert info["sound_class_id"] == -1


def test_following_the_shortest_path_succeeds_and_reports_metrics_at_the_end():
    env = gym.make("sasavan/AudioGoal-v0", family="apartment", split="val")
    _, info = env.reset(seed=0)
    for _ in range(500):
        obs, reward, terminated, truncated, info = env.step(info["shortest_path_action"])
        if terminated or truncated:
            break
    assert terminated and not truncated
    metrics = info["metrics"]
    assert metrics["success"] == 1.0 and metrics["spl"] > 0.99 and metrics["sna"] == 1.0
    env.close()


def test_make_vec_uses_the_rust_vector_env_with_same_step_autoreset():
    envs = gym.make_vec("sasavan/AudioGoal-v0", num_envs=3, family="apartment", split="val", max_episode_steps=5)
    assert isinstance(envs.unwrapped, sasavan.AudioGoalVectorEnv)
    assert envs.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    obs, info = envs.reset(seed=1)
    assert envs.observation_space.contains(obs)
    assert obs["depth"].shape == (3, 64, 64, 1) and obs["spectrogram"].shape == (3, 65, 26, 2)
    assert info["_sound_class_id"].all()
    ended = np.zeros(3, dtype=bool)
    for step in range(5):
        obs, rewards, terminated, truncated, info = envs.step(np.full(3, 2))  # turn left: never STOP
        assert envs.observation_space.contains(obs)
        assert rewards.shape == (3,) and rewards.dtype == np.float64
        ended |= terminated | truncated
    # The fifth step hits the step limit everywhere: the infos of the ended episodes come back
    # with their metrics and last observation, the new episodes' first step count is 0.
    assert truncated.all() and not terminated.any()
    assert info["_final_info"].all() and info["_final_obs"].all()
    assert (info["final_info"]["step"] == 5).all()
    assert (info["final_info"]["metrics"]["success"] == 0.0).all()
    assert info["final_obs"][0]["depth"].shape == (64, 64, 1)
    assert (info["step"] == 0).all()
    envs.close()
