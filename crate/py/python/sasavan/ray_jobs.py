"""Scale-out on Ray (``pip install "ray[tune]"``; not a dependency of the package).

* `sweep`: a seed × config sweep of trainer runs as Ray Tune trials. Each trial runs the
  ``sasavan-train`` binary into its own run folder and reports every line of its
  ``metrics.jsonl`` (one per PPO update) to Tune as it is written. Started again with the same
  ``runs_dir``, a trial resumes from the trainer's own ``latest.ckpt`` (exact resume) and reports
  only the updates it had not reported before, so an interrupted sweep picks up where it stopped.
* `evaluate_sharded`: one policy on one split, the episodes dealt out round-robin to
  ``shards`` Ray tasks (``AudioGoalEnv(shard=(i, n))``), merged with the simulator's metrics.
  Actions are sampled from a generator seeded per episode, so the result does not depend on the
  number of shards.

Both run on whatever cluster ``ray.init`` connects to: a local one by default, a real one with
``ray.init(address="ray://head:10001")`` (or ``RAY_ADDRESS``) before the call.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import time
from pathlib import Path
from typing import Any, Iterable


def seeded_config(config_text: str, seed: int) -> str:
    """The TOML config with ``[run] seed`` set to ``seed``."""
    run = re.search(r"(?ms)^\[run\]\n(.*?)(?=^\[|\Z)", config_text)
    if run is None:
        raise ValueError("config: no [run] table")
    body = run.group(1)
    if re.search(r"(?m)^seed\s*=", body):
        body = re.sub(r"(?m)^seed\s*=.*$", f"seed = {seed}", body, count=1)
    else:
        body = f"seed = {seed}\n" + body
    return config_text[: run.start(1)] + body + config_text[run.end(1) :]


def flatten(metrics: dict, prefix: str = "") -> dict:
    """Nested metrics as flat ``a/b`` keys with numbers only, as Tune stores them."""
    flat = {}
    for key, value in metrics.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            flat.update(flatten(value, f"{name}/"))
        elif isinstance(value, (int, float)) and not isinstance(value, bool):
            flat[name] = value
    return flat


def _run_trial(trial: dict) -> None:
    """One Tune trial: train (or resume) one config with one seed, report every update."""
    from ray import tune

    config_path = Path(trial["config"])
    seed = int(trial["seed"])
    out = Path(trial["runs_dir"]) / f"{config_path.stem}-seed{seed}"
    out.mkdir(parents=True, exist_ok=True)
    seeded = out / "sweep-config.toml"
    seeded.write_text(seeded_config(config_path.read_text(), seed))
    metrics_path = out / "metrics.jsonl"
    reported = 0
    if metrics_path.exists():
        lines = metrics_path.read_text().splitlines()
        reported = max((json.loads(line).get("update", 0) for line in lines if line.strip()), default=0)
    command = [trial["sasavan_train"], "train", "--out", str(out)]
    command += ["--resume"] if (out / "latest.ckpt").exists() else ["--config", str(seeded)]
    if trial.get("updates"):
        command += ["--updates", str(trial["updates"])]
    if trial.get("stop_after"):
        command += ["--stop-after", str(trial["stop_after"])]
    log = open(out / "sweep-train.log", "a")
    process = subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT, cwd=trial.get("cwd"))
    seen = None
    while True:
        finished = process.poll() is not None
        stat = metrics_path.stat() if metrics_path.exists() else None
        # The trainer may rewrite the file (a resume truncates it to the checkpoint's update),
        # so it is read whole whenever it changed, not followed by offset.
        if stat is not None and (stat.st_size, stat.st_mtime_ns) != seen:
            seen = (stat.st_size, stat.st_mtime_ns)
            text = metrics_path.read_bytes()
            for line in text[: text.rfind(b"\n") + 1].decode().splitlines():  # a line being written waits
                if not line.strip():
                    continue
                record = json.loads(line)
                update = record.get("update", 0)
                if update <= reported:
                    continue  # reported already, by this run or an earlier run of this trial
                reported = update
                row = flatten(record)
                row.update(seed=seed, run_dir=str(out))
                tune.report(row)
        if finished:
            break
        time.sleep(0.5)
    log.close()
    if process.returncode != 0:
        tail = (out / "sweep-train.log").read_text()[-2000:]
        raise RuntimeError(f"sasavan-train exited with {process.returncode} for {out}:\n{tail}")


def sweep(
    configs: Iterable[str | os.PathLike],
    seeds: Iterable[int],
    runs_dir: str | os.PathLike,
    sasavan_train: str | os.PathLike = "sasavan-train",
    updates: int | None = None,
    stop_after: int | None = None,
    cpus_per_trial: float = 1.0,
    max_concurrent_trials: int | None = None,
    storage_path: str | os.PathLike | None = None,
    name: str = "sasavan-sweep",
):
    """Trains every config with every seed as Ray Tune trials; returns Tune's `ResultGrid`.

    ``runs_dir/<config stem>-seed<seed>`` holds each run (the trainer's checkpoints and
    ``metrics.jsonl``), ``storage_path`` Tune's own records (default: ``runs_dir/tune``).
    ``updates`` overrides ``run.num_updates`` when a run starts (a resumed run keeps the config
    stored in its checkpoint); ``stop_after`` stops each run after that many updates with a
    checkpoint, as an interrupted sweep would, and the next call resumes it.
    """
    from ray import tune

    runs_dir = Path(runs_dir).resolve()
    param_space: dict[str, Any] = {
        "config": tune.grid_search([str(Path(c).resolve()) for c in configs]),
        "seed": tune.grid_search([int(s) for s in seeds]),
        "runs_dir": str(runs_dir),
        "sasavan_train": str(sasavan_train),
        "updates": updates,
        "stop_after": stop_after,
        "cwd": os.getcwd(),
    }
    tuner = tune.Tuner(
        tune.with_resources(_run_trial, {"cpu": cpus_per_trial}),
        param_space=param_space,
        tune_config=tune.TuneConfig(max_concurrent_trials=max_concurrent_trials),
        run_config=tune.RunConfig(name=name, storage_path=str(Path(storage_path or runs_dir / "tune").resolve())),
    )
    return tuner.fit()


def _evaluate_shard(model: str, task: dict, shard: tuple[int, int], seed: int, limit: int | None) -> list[dict]:
    """The metrics of the shard's episodes among the split's first ``limit``, in order."""
    import numpy as np

    from sasavan.env import AudioGoalEnv
    from sasavan.policy import Policy

    policy = Policy(model)
    task = {**policy.sound_options, **task}
    env = AudioGoalEnv(**task, env_config=policy.env_config, episode_order="sequential", shard=shard)
    index, count = shard
    episodes = []
    obs, info = env.reset(seed=seed)
    for local in range(env.num_episodes):
        if limit is not None and index + local * count >= limit:
            break
        # One generator per episode of the split, whichever shard runs it.
        rng = np.random.default_rng([seed, index + local * count])
        state = policy.initial_state(1)
        while True:
            batch = {k: v[None] for k, v in obs.items()}
            action, state = policy.act(batch, state, rng)
            obs, _, terminated, truncated, info = env.step(int(action[0]))
            if terminated or truncated:
                episodes.append({"episode": index + local * count, **info["metrics"]})
                obs, info = env.reset()
                break
    env.close()
    return episodes


def evaluate_sharded(
    model: str | os.PathLike,
    family: str,
    split: str,
    sounds: str = "heard",
    shards: int = 2,
    seed: int = 0,
    scenes_root: str | os.PathLike | None = None,
    limit: int | None = None,
    max_episode_steps: int | None = None,
    cpus_per_shard: float = 1.0,
    sound_bank: str | None = None,
    held_out_families: list[str] | None = None,
) -> dict:
    """Evaluates ``model`` on the split's episodes (the first ``limit``, default all) in
    ``shards`` Ray tasks; returns the mean metrics (`sasavan.metrics.summarize`) and every
    episode's, in split order. ``max_episode_steps`` overrides the model card's step limit.
    The sounds are the model's (`sasavan.policy.Policy.sound_options`: its card's sound bank
    and held-out families, as ``sasavan-train eval`` uses them) unless ``sound_bank`` or
    ``held_out_families`` say otherwise; ``sounds="unheard_family"`` runs the held-out
    families."""
    import ray

    from sasavan.metrics import summarize

    task: dict[str, Any] = {"family": family, "split": split, "sounds": sounds}
    if max_episode_steps is not None:
        task["max_episode_steps"] = max_episode_steps
    if scenes_root is not None:
        task["scenes_root"] = str(scenes_root)
    if sound_bank is not None:
        task["sound_bank"] = sound_bank
    if held_out_families is not None:
        task["held_out_families"] = list(held_out_families)
    remote = ray.remote(num_cpus=cpus_per_shard)(_evaluate_shard)
    parts = ray.get([remote.remote(str(Path(model).resolve()), task, (i, shards), seed, limit) for i in range(shards)])
    episodes = sorted((e for part in parts for e in part), key=lambda e: e["episode"])
    summary = summarize([{k: v for k, v in e.items() if k != "episode"} for e in episodes])
    return {"summary": summary, "episodes": episodes}


__all__ = ["evaluate_sharded", "flatten", "seeded_config", "sweep"]
