"""The PyTorch example (``crate/py/examples/torch_ppo.py``) exports policies that run where ours
run: the package's tract runner loads them (contract, ``graph_sha256``, finite weights) and
computes what PyTorch computes. Skipped where torch is not installed (CI installs no torch)."""

import importlib.util
import json

import gymnasium as gym
import numpy as np
import pytest

torch = pytest.importorskip("torch", exc_type=ImportError)
pytest.importorskip("onnx", exc_type=ImportError)  # torch.onnx.export needs it

import sasavan  # noqa: E402
from conftest import REPO  # noqa: E402
from sasavan import onnx_contract  # noqa: E402

EXAMPLE = REPO / "crate" / "py" / "examples" / "torch_ppo.py"


@pytest.fixture(scope="module")
def example():
    spec = importlib.util.spec_from_file_location("torch_ppo", EXAMPLE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    torch.set_num_threads(1)
    return module


def tiny_policy(example, envs):
    torch.manual_seed(0)
    return example.AvNavPolicy(example.dims_of(envs, hidden_size=16), channels=(4, 8, 8))


def test_an_untrained_policy_runs_in_tract_as_in_pytorch_within_1e_4(example, tmp_path):
    envs = gym.make_vec("sasavan/AudioGoal-v0", num_envs=3, family="apartment", split="val")
    model = tiny_policy(example, envs)
    card = {"model": "av_nav", "config": {"env": {}}, "notes": "untrained test policy"}
    path = tmp_path / "tiny.onnx"
    path.write_bytes(example.export_onnx(model, card))
    policy = sasavan.Policy(path)  # refuses a wrong contract or digest
    assert policy.dims == model.dims
    assert policy.model_card["notes"] == "untrained test policy"
    assert policy.model_card["graph_sha256"] == onnx_contract.graph_sha256(path.read_bytes())
    obs, _ = envs.reset(seed=0)
    state, ref_state = policy.initial_state(3), torch.zeros(1, 3, 16)
    worst = 0.0
    for _ in range(4):  # the state is fed back, so the GRU's recurrence is compared too
        out = policy.step(obs, state)
        with torch.no_grad():
            ref = model(torch.from_numpy(obs["depth"]), torch.from_numpy(obs["spectrogram"]), ref_state)
        for name, r in zip(["action_logits", "value", "state", "location", "class_logits"], ref):
            assert out[name].shape == tuple(r.shape), name
            np.testing.assert_allclose(out[name], r.numpy(), rtol=0, atol=1e-4, err_msg=name)
            worst = max(worst, float(np.abs(out[name] - r.numpy()).max()))
        actions = np.argmax(out["action_logits"], axis=1)
        obs, _, terminated, truncated, _ = envs.step(actions)
        state, ref_state = out["state"], ref[2]
        state[:, terminated | truncated] = 0.0
        ref_state[:, torch.from_numpy(terminated | truncated)] = 0.0
    envs.close()
    print(f"largest |tract - torch| over 4 steps: {worst:.2e}")


def test_a_short_run_checkpoints_resumes_and_exports_into_an_index(example, tmp_path):
    run = tmp_path / "run"
    common = ["--out", str(run), "--num-envs", "2", "--num-steps", "4", "--hidden-size", "16", "--channels", "4,8,8"]
    example.main(["train", *common, "--updates", "2", "--checkpoint-every", "1"])
    example.main(["train", *common, "--updates", "3", "--resume"])
    lines = [json.loads(line) for line in (run / "metrics.jsonl").read_text().splitlines()]
    assert [r["update"] for r in lines] == [1, 2, 3]
    assert lines[-1]["env_steps"] == 3 * 2 * 4
    index = tmp_path / "models" / "index.json"
    onnx = tmp_path / "models" / "apartment" / "torch_ppo.onnx"
    example.main(["export", "--checkpoint", str(run / "latest.pt"), "--out", str(onnx), "--index", str(index)])
    entry = json.loads(index.read_text())["models"][0]
    assert (entry["id"], entry["onnx"], entry["card"]) == (
        "apartment/torch_ppo",
        "apartment/torch_ppo.onnx",
        "apartment/torch_ppo.model_card.json",
    )
    card_text = (index.parent / entry["card"]).read_text()
    policy = sasavan.Policy(onnx)
    assert policy._native.model_card_json == card_text == onnx_contract.model_card_json(json.loads(card_text))
    assert policy.model_card["updates"] == 3 and policy.model_card["env_steps"] == 24
    assert policy.env_config == example.default_env_config("apartment")
