"""Scale-out on a local Ray cluster: a seed × config sweep of trainer runs as Tune trials that
report every update and resume from the trainer's checkpoints, and sharded evaluation that
gives the unsharded result. Skipped where ray is not installed (it is not in
requirements-test.txt: `pip install "ray[tune]"` to run these)."""

import json
import os
import shutil
from pathlib import Path

import pytest

ray = pytest.importorskip("ray")
pytest.importorskip("ray.tune")

from conftest import MODELS, REPO  # noqa: E402

from sasavan import ray_jobs  # noqa: E402


def sasavan_train() -> str:
    built = REPO / "target" / "release" / "sasavan-train"
    found = os.environ.get("SASAVAN_TRAIN") or (str(built) if built.is_file() else shutil.which("sasavan-train"))
    if not found:
        pytest.skip("no sasavan-train binary (cargo build --release -p sasavan-trainer)")
    return found


@pytest.fixture(scope="module")
def local_cluster():
    ray.init(num_cpus=2, include_dashboard=False, ignore_reinit_error=True, log_to_driver=False)
    yield
    ray.shutdown()


def test_seeded_config_sets_the_run_seed_only():
    text = "[run]\nname = \"x\"\nseed = 1\n\n[data]\nseed = 9\n"
    assert ray_jobs.seeded_config(text, 7) == "[run]\nname = \"x\"\nseed = 7\n\n[data]\nseed = 9\n"


def test_a_sweep_reports_every_update_and_a_second_call_resumes_from_the_checkpoints(local_cluster, tmp_path):
    config = REPO / "configs" / "learn_tiny.toml"
    binary = sasavan_train()
    # The first call stops every run after 2 of its 4 updates, as an interrupted sweep would.
    first = ray_jobs.sweep([config], [0, 1], runs_dir=tmp_path, sasavan_train=binary, updates=4, stop_after=2)
    assert not first.errors
    for result in first:
        assert list(result.metrics_dataframe["update"]) == [1, 2]  # one report per PPO update
    runs = sorted(p.name for p in tmp_path.iterdir() if p.name != "tune")
    assert runs == ["learn_tiny-seed0", "learn_tiny-seed1"]
    # The second resumes each run from its latest.ckpt and reports only the new updates.
    second = ray_jobs.sweep([config], [0, 1], runs_dir=tmp_path, sasavan_train=binary, updates=4, name="resumed")
    assert not second.errors
    for result in second:
        assert list(result.metrics_dataframe["update"]) == [3, 4]
    for run in runs:
        log = (tmp_path / run / "metrics.jsonl").read_text().splitlines()
        assert [json.loads(line)["update"] for line in log] == [1, 2, 3, 4]
    seeds = {json.loads((tmp_path / r / "policy.model_card.json").read_text())["seed"] for r in runs}
    assert seeds == {0, 1}


def test_sharded_evaluation_equals_the_unsharded_one(local_cluster):
    model = MODELS / "apartment" / "sa2_av_nav.onnx"
    if not model.is_file():
        pytest.skip("no shipped apartment SA² model")
    kwargs = dict(family="apartment", split="val", sounds="unheard", limit=6, max_episode_steps=30, seed=3)
    one = ray_jobs.evaluate_sharded(model, shards=1, **kwargs)
    three = ray_jobs.evaluate_sharded(model, shards=3, **kwargs)
    assert [e["episode"] for e in three["episodes"]] == list(range(6))
    assert three == one
