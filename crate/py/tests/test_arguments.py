"""Bad arguments raise a Python exception that names the argument; nothing panics across the
FFI."""

import gymnasium as gym
import numpy as np
import pytest

import sasavan


@pytest.mark.parametrize(
    "kwargs, argument, detail",
    [
        ({"family": "castle"}, "family", "castle"),
        ({"split": "holdout"}, "split", "holdout"),
        ({"sounds": "loud"}, "sounds", "loud"),
        ({"split": "train", "sounds": "unheard"}, "sounds", "train"),
        ({"episode_order": "backwards"}, "episode_order", "backwards"),
        ({"env_config": {"depth": {"width": "wide"}}}, "env_config", "width"),
    ],
)
def test_a_bad_argument_is_a_value_error_naming_it(kwargs, argument, detail):
    with pytest.raises(ValueError) as raised:
        gym.make("sasavan/AudioGoal-v0", **{"family": "apartment", "split": "val", **kwargs})
    message = str(raised.value)
    assert message.startswith(f"{argument}:") and detail in message


def test_a_zero_step_limit_is_a_value_error_naming_it():
    # Through gym.make, `max_episode_steps` is Gymnasium's own TimeLimit argument; the env's
    # (which ends episodes with their metrics) is set on the class or in make_vec.
    with pytest.raises(ValueError, match="^max_episode_steps: must be at least 1"):
        sasavan.AudioGoalEnv(family="apartment", split="val", max_episode_steps=0)


def test_a_shard_outside_the_split_is_a_value_error_naming_it():
    with pytest.raises(ValueError, match=r"^shard: \(3, 3\)"):
        sasavan.AudioGoalEnv(family="apartment", split="val", shard=(3, 3))


def test_the_vector_env_checks_the_same_arguments():
    with pytest.raises(ValueError, match="^family:"):
        gym.make_vec("sasavan/AudioGoal-v0", num_envs=2, family="castle", split="val")
    with pytest.raises(ValueError, match="^num_envs:"):
        sasavan.AudioGoalVectorEnv(num_envs=600, family="apartment", split="val")


def test_a_missing_scenes_folder_is_file_not_found_naming_the_path(tmp_path):
    with pytest.raises(FileNotFoundError, match=str(tmp_path)):
        sasavan.AudioGoalEnv(family="apartment", split="val", scenes_root=str(tmp_path))


def test_an_invalid_action_is_a_value_error_not_a_crash():
    env = sasavan.AudioGoalEnv(family="apartment", split="val")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="^action: 7"):
        env.step(7)
    envs = sasavan.AudioGoalVectorEnv(num_envs=2, family="apartment", split="val")
    envs.reset(seed=0)
    with pytest.raises(ValueError, match=r"^actions\[1\]: -1"):
        envs.step(np.array([0, -1]))
    with pytest.raises(ValueError, match="^actions: expected 2"):
        envs.step(np.array([0, 1, 2]))
    envs.close()
    with pytest.raises(RuntimeError, match="closed"):
        envs.step(np.array([0, 1]))


def test_a_broken_policy_file_is_a_value_error_naming_the_file(tmp_path):
    broken = tmp_path / "broken.onnx"
    broken.write_bytes(b"not an onnx model")
    with pytest.raises(ValueError, match="broken.onnx"):
        sasavan.Policy(broken)
    with pytest.raises(FileNotFoundError, match="missing.onnx"):
        sasavan.Policy(tmp_path / "missing.onnx")
