"""The metric helpers are the simulator's metrics, and the shipped ONNX models run on the
vector env's observations."""

import json

import gymnasium as gym
import numpy as np
import pytest

import sasavan
from conftest import MODELS


def test_episode_metrics_penalise_a_detour_and_extra_actions_by_hand_computed_amounts():
    # Walked 8 m for a 5 m geodesic and took 20 actions where 12 suffice (the sim's own test).
    m = sasavan.metrics.episode_metrics(
        success=True,
        start_distance_m=5.0,
        final_distance_m=0.0,
        dataset_geodesic_m=5.0,
        path_length_m=8.0,
        min_actions=12,
        actions_taken=20,
    )
    assert m["success"] == 1.0
    assert m["spl"] == pytest.approx(5 / 8)
    assert m["sna"] == pytest.approx(12 / 20)


def test_summaries_are_means_of_the_episodes_the_env_reports():
    env = sasavan.AudioGoalEnv(family="apartment", split="val")
    episodes = []
    _, info = env.reset(seed=0)
    for stop_at_once in [False, True]:
        while True:
            action = 0 if stop_at_once else info["shortest_path_action"]
            _, _, terminated, truncated, info = env.step(action)
            if terminated or truncated:
                episodes.append(info["metrics"])
                _, info = env.reset()
                break
    summary = sasavan.metrics.summarize(episodes)
    assert summary["episodes"] == 2
    assert sasavan.metrics.success_rate(episodes) == 0.5
    assert sasavan.metrics.spl(episodes) == pytest.approx((episodes[0]["spl"] + episodes[1]["spl"]) / 2)
    assert sasavan.metrics.sna(episodes) == pytest.approx(0.5)
    with pytest.raises(ValueError, match=r"episodes\[0\]"):
        sasavan.metrics.summarize([{"success": 1.0}])


def shipped_model():
    index = json.loads((MODELS / "index.json").read_text())
    sa2 = [m for m in index["models"] if m["family"] == "apartment" and m["method"] == "sa2_av_nav"]
    if not sa2:
        pytest.skip("models/index.json ships no apartment SA² model")
    return MODELS / sa2[0]["onnx"]


def test_a_shipped_policy_runs_on_vector_env_observations_in_its_own_env_config():
    policy = sasavan.Policy(shipped_model())
    assert policy.model_card["model"] == "sa2_av_nav"
    envs = gym.make_vec(
        "sasavan/AudioGoal-v0", num_envs=2, family="apartment", split="val", env_config=policy.env_config
    )
    obs, _ = envs.reset(seed=0)
    state = policy.initial_state(2)
    out = policy.step(obs, state)
    assert out["action_logits"].shape == (2, 4)
    assert out["location"].shape == (2, 3)
    assert out["class_logits"].shape == (2, policy.dims["num_classes"])
    assert out["state"].shape == state.shape and np.isfinite(out["state"]).all()
    sampled, _ = policy.act(obs, out["state"], np.random.default_rng(0))
    assert sampled.shape == (2,) and ((0 <= sampled) & (sampled < 4)).all()
    actions, state = policy.act(obs, out["state"])
    obs, *_ = envs.step(actions)
    assert envs.observation_space.contains(obs)
    envs.close()
