#!/usr/bin/env python3
"""A minimal recurrent PPO in PyTorch on sasavan's vector env, exported to the ONNX policy contract.

The network is AV-Nav's shape (spec §3), narrower by default: a CNN over the depth image, a CNN
over the binaural spectrogram, their features concatenated into a one-layer GRU, a linear actor
(4 logits) and a linear critic. PPO is the reference's (spec §5): GAE, advantages normalised over
the rollout, clipped policy and value losses, entropy bonus, global gradient clipping, Adam with a
linearly decayed learning rate, recurrent minibatches of whole env sequences.

    python crate/py/examples/torch_ppo.py train --out runs/torch_ppo --updates 200
    python crate/py/examples/torch_ppo.py train --out runs/torch_ppo --updates 200 --resume
    python crate/py/examples/torch_ppo.py export --checkpoint runs/torch_ppo/latest.pt \\
        --out models/examples/torch_ppo.onnx --index models/examples/index.json

`export` writes the contract file (inputs ``depth``, ``spectrogram``, ``gru_state_in``; outputs
``action_logits``, ``value``, ``gru_state_out``, ``location``, ``class_logits``) with its model
card embedded and its ``graph_sha256`` set (`sasavan.onnx_contract`), plus the card next to it;
``--index`` lists it in ``models/index.json`` for the viewer. The model has no SA² heads, so
``location`` and ``class_logits`` are zeros, as the Rust exporter writes them for AV-Nav.

Simplifications against the Rust trainer (``sasavan-train``): a truncated episode (the step
limit) is treated as ended, without bootstrapping; ``--resume`` restores the network, the
optimiser, the update counter and the random generators, but not the envs' episode positions
(the vec env is reset with a seed derived from the update), so a resumed run is not bit-exact.
The learning-rate and clip schedules run over ``--updates``: resuming with a larger value
continues training, but from a higher learning rate than the stopped run had reached.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch
from torch import nn

import sasavan
from sasavan import onnx_contract

REPO = Path(__file__).resolve().parents[3]

# --- the network -----------------------------------------------------------------------------


def conv_stack(in_channels: int, height: int, width: int, channels, kernels, strides, out_size: int) -> nn.Sequential:
    """Conv → ReLU → Conv → ReLU → Conv → Flatten → Linear → ReLU (AV-Nav's encoders)."""
    layers, c, h, w = [], in_channels, height, width
    for i, (oc, k, s) in enumerate(zip(channels, kernels, strides)):
        layers.append(nn.Conv2d(c, oc, k, s))
        if i < len(channels) - 1:
            layers.append(nn.ReLU())
        c, h, w = oc, (h - k) // s + 1, (w - k) // s + 1
        if h < 1 or w < 1:
            raise ValueError(f"input {height}×{width} is too small for kernels {kernels} / strides {strides}")
    layers += [nn.Flatten(), nn.Linear(c * h * w, out_size), nn.ReLU()]
    return nn.Sequential(*layers)


class AvNavPolicy(nn.Module):
    """One policy step: ``(depth [N,H,W,1], spectrogram [N,F,T,2], state [1,N,S])`` →
    ``(action_logits [N,4], value [N,1], state [1,N,S], location [N,3], class_logits [N,C])``,
    the contract's order. Depth and spectrogram come in the env's NHWC layout."""

    def __init__(self, dims: dict, channels=(16, 32, 32)):
        super().__init__()
        self.dims = dict(dims)
        self.channels = tuple(channels)
        h = dims["hidden_size"]
        self.depth_encoder = conv_stack(1, dims["depth_height"], dims["depth_width"], channels, (8, 4, 3), (4, 2, 2), h)
        f, t = dims["spectrogram_freq_bins"], dims["spectrogram_frames"]
        # AV-Nav's audio CNN: kernels 8, 4, 3 / strides 4, 2, 1 for big spectrograms, and 5, 3, 3 /
        # 2, 2, 1 when an axis is under 30 (65 × 26 at 16 kHz).
        big = min(f, t) >= 30
        kernels, strides = ((8, 4, 3), (4, 2, 1)) if big else ((5, 3, 3), (2, 2, 1))
        self.audio_encoder = conv_stack(2, f, t, channels, kernels, strides, h)
        self.gru = nn.GRU(2 * h, h)
        self.actor = nn.Linear(h, onnx_contract.NUM_ACTIONS)
        self.critic = nn.Linear(h, 1)
        # No SA² heads: zero weights that never train give the contract's zero outputs.
        self.no_location = nn.Linear(h, onnx_contract.LOCATION_DIMS)
        self.no_classes = nn.Linear(h, dims["num_classes"])
        for frozen in (self.no_location, self.no_classes):
            nn.init.zeros_(frozen.weight)
            nn.init.zeros_(frozen.bias)
            frozen.requires_grad_(False)
        self._init_weights()

    def _init_weights(self):
        # The reference's initialisation (spec §3): kaiming-normal encoders with a = √2 as the
        # "negative slope", orthogonal GRU, actor gain 0.01, critic gain 1, zero biases.
        for m in list(self.depth_encoder) + list(self.audio_encoder):
            if isinstance(m, (nn.Conv2d, nn.Linear)):
                nn.init.kaiming_normal_(m.weight, a=nn.init.calculate_gain("relu"))
                nn.init.zeros_(m.bias)
        for name, p in self.gru.named_parameters():
            (nn.init.orthogonal_ if "weight" in name else nn.init.zeros_)(p)
        nn.init.orthogonal_(self.actor.weight, gain=0.01)
        nn.init.zeros_(self.actor.bias)
        nn.init.orthogonal_(self.critic.weight, gain=1.0)
        nn.init.zeros_(self.critic.bias)

    def encode(self, depth: torch.Tensor, spectrogram: torch.Tensor) -> torch.Tensor:
        audio = self.audio_encoder(spectrogram.permute(0, 3, 1, 2))
        visual = self.depth_encoder(depth.permute(0, 3, 1, 2))
        return torch.cat([audio, visual], dim=1)  # the Rust model's order: audio, then depth

    def heads(self, features: torch.Tensor):
        return self.actor(features), self.critic(features)

    def forward(self, depth, spectrogram, gru_state_in):
        x = self.encode(depth, spectrogram)
        _, state = self.gru(x.unsqueeze(0), gru_state_in)
        features = state[0]
        logits, value = self.heads(features)
        return logits, value, state, self.no_location(features), self.no_classes(features)

    def sequence(self, depth, spectrogram, state0, masks):
        """Re-runs a rollout: ``depth`` ``[T, N, H, W, 1]``, ... , ``masks`` ``[T, N]`` (0 where a
        new episode starts, which zeroes the state first); returns logits and values ``[T, N, .]``."""
        t, n = masks.shape
        x = self.encode(depth.flatten(0, 1), spectrogram.flatten(0, 1)).view(t, n, -1)
        h, outs = state0, []
        for i in range(t):
            h = h * masks[i].view(1, n, 1)
            out, h = self.gru(x[i : i + 1], h)
            outs.append(out[0])
        logits, value = self.heads(torch.stack(outs))
        return logits, value


def parameter_count(model: nn.Module) -> int:
    return sum(p.numel() for p in model.parameters())


# --- training ----------------------------------------------------------------------------------


def default_env_config(family: str) -> dict:
    """The env settings of the lab's shipped models (their card's ``config.env``), so the
    example's policy sees what they see; the simulator's defaults when none is shipped."""
    card = REPO / "models" / family / "av_nav.model_card.json"
    if card.exists():
        return json.loads(card.read_text())["config"]["env"]
    return {}


def make_envs(args, env_config: dict):
    config = {**env_config, "episode_order": "shuffled"}
    return gym.make_vec(
        "sasavan/AudioGoal-v0",
        num_envs=args.num_envs,
        family=args.family,
        split="train",
        sounds="heard",
        env_config=config,
        threads=args.env_threads,
    )


def dims_of(envs, hidden_size: int) -> dict:
    depth = envs.single_observation_space["depth"].shape
    spec = envs.single_observation_space["spectrogram"].shape
    return {
        "depth_height": depth[0],
        "depth_width": depth[1],
        "spectrogram_freq_bins": spec[0],
        "spectrogram_frames": spec[1],
        "hidden_size": hidden_size,
        "num_classes": envs.num_sound_classes,
    }


def as_tensors(obs):
    return torch.from_numpy(obs["depth"]), torch.from_numpy(obs["spectrogram"])


class Progress:
    """tqdm when installed, else one plain line per update."""

    def __init__(self, total: int, initial: int):
        try:
            from tqdm import tqdm

            self.bar = tqdm(total=total, initial=initial, unit="update", dynamic_ncols=True)
        except ImportError:
            self.bar = None

    def update(self, update: int, total: int, stats: dict):
        text = " ".join(f"{k}={v}" for k, v in stats.items())
        if self.bar is not None:
            self.bar.set_postfix_str(text, refresh=False)
            self.bar.update(1)
        else:
            print(f"update {update}/{total} {text}", flush=True)

    def close(self):
        if self.bar is not None:
            self.bar.close()


def save_checkpoint(path: Path, model, optimizer, update: int, env_steps: int, wall: float, args, env_config, history):
    state = {
        "model": model.state_dict(),
        "dims": model.dims,
        "channels": model.channels,
        "optimizer": optimizer.state_dict(),
        "update": update,
        "env_steps": env_steps,
        "wall_clock_s": wall,
        "args": vars(args),
        "env_config": env_config,
        "history": history,
        "torch_rng": torch.get_rng_state(),
        "numpy_rng": np.random.get_state(),
    }
    tmp = path.with_suffix(".tmp")
    torch.save(state, tmp)
    os.replace(tmp, path)  # atomic: a killed run never leaves half a checkpoint


def train(args) -> None:
    torch.set_num_threads(args.torch_threads)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    latest = out / "latest.pt"
    resumed = None
    if args.resume:
        if not latest.exists():
            sys.exit(f"--resume: {latest} does not exist")
        resumed = torch.load(latest, weights_only=False)
        saved = resumed["args"]
        for key in ("family", "num_envs", "num_steps", "hidden_size", "channels", "seed"):
            setattr(args, key, saved[key])  # the run's shape is the checkpoint's
        env_config = resumed["env_config"]
    else:
        env_config = json.loads(Path(args.env_config).read_text()) if args.env_config else default_env_config(args.family)
    torch.manual_seed(args.seed)
    np.random.seed(args.seed)
    envs = make_envs(args, env_config)
    dims = dims_of(envs, args.hidden_size)
    model = AvNavPolicy(dims, channels=[int(c) for c in args.channels.split(",")])
    optimizer = torch.optim.Adam([p for p in model.parameters() if p.requires_grad], lr=args.lr, eps=1e-5)
    start, env_steps, wall_before, history = 0, 0, 0.0, []
    if resumed is not None:
        model.load_state_dict(resumed["model"])
        optimizer.load_state_dict(resumed["optimizer"])
        start, env_steps = resumed["update"], resumed["env_steps"]
        wall_before, history = resumed["wall_clock_s"], resumed["history"]
        torch.set_rng_state(resumed["torch_rng"])
        np.random.set_state(resumed["numpy_rng"])
    print(
        f"{args.family}: {args.num_envs} envs × {args.num_steps} steps per update, {parameter_count(model):,} "
        f"parameters, updates {start}..{args.updates}, checkpoints in {out}",
        file=sys.stderr,
    )
    n, t_len = args.num_envs, args.num_steps
    obs, _ = envs.reset(seed=args.seed + 1000 * start)
    state = torch.zeros(1, n, dims["hidden_size"])
    masks = torch.zeros(n)  # 0: the next step starts an episode
    window: list[dict] = []
    progress = Progress(args.updates, start)
    t0 = time.perf_counter()
    for update in range(start, args.updates):
        frac = 1.0 - update / args.updates
        for group in optimizer.param_groups:  # the reference's linear decay (spec §5)
            group["lr"] = args.lr * (1.0 - (update + 1) / args.updates) if args.lr_decay else args.lr
        clip = args.clip * frac if args.lr_decay else args.clip
        # Rollout.
        buf = {k: [] for k in ("depth", "spec", "masks", "actions", "logp", "values", "rewards")}
        state0 = state.clone()
        mask0 = masks.clone()
        t_rollout = time.perf_counter()
        with torch.no_grad():
            for _ in range(t_len):
                depth, spec = as_tensors(obs)
                state = state * masks.view(1, n, 1)
                logits, value, state, _, _ = model(depth, spec, state)
                dist = torch.distributions.Categorical(logits=logits)
                action = dist.sample()
                obs, reward, terminated, truncated, info = envs.step(action.numpy())
                done = torch.from_numpy(terminated | truncated)
                buf["depth"].append(depth)
                buf["spec"].append(spec)
                buf["masks"].append(masks)
                buf["actions"].append(action)
                buf["logp"].append(dist.log_prob(action))
                buf["values"].append(value[:, 0])
                buf["rewards"].append(torch.from_numpy(np.asarray(reward, dtype=np.float32)))
                masks = (~done).float()
                if "final_info" in info:
                    m = info["final_info"]["metrics"]
                    for i in info["_final_info"].nonzero()[0]:
                        window.append({k: float(m[k][i]) for k in ("success", "spl", "softspl", "distance_to_goal")})
            depth, spec = as_tensors(obs)
            _, last_value, _, _, _ = model(depth, spec, state * masks.view(1, n, 1))
            last_value = last_value[:, 0] * masks
        env_steps += n * t_len
        t_update = time.perf_counter()
        # GAE over the rollout; masks[t + 1] = 0 where step t ended an episode.
        values = torch.stack(buf["values"])
        rewards = torch.stack(buf["rewards"])
        step_masks = torch.stack(buf["masks"][1:] + [masks])
        advantages = torch.zeros(t_len, n)
        gae = torch.zeros(n)
        for t in reversed(range(t_len)):
            next_value = last_value if t == t_len - 1 else values[t + 1] * step_masks[t]
            delta = rewards[t] + args.gamma * next_value - values[t]
            gae = delta + args.gamma * args.gae_lambda * step_masks[t] * gae
            advantages[t] = gae
        returns = advantages + values
        norm_adv = (advantages - advantages.mean()) / (advantages.std() + 1e-5)
        depth_b, spec_b = torch.stack(buf["depth"]), torch.stack(buf["spec"])
        masks_b = torch.stack(buf["masks"])
        masks_b[0] = mask0
        actions_b, old_logp = torch.stack(buf["actions"]), torch.stack(buf["logp"])
        # PPO epochs over minibatches of whole env sequences.
        losses = {"policy": 0.0, "value": 0.0, "entropy": 0.0}
        per_batch = max(1, n // args.num_mini_batch)
        for _ in range(args.ppo_epochs):
            order = torch.randperm(n)
            for b in range(0, n, per_batch):
                idx = order[b : b + per_batch]
                logits, value = model.sequence(depth_b[:, idx], spec_b[:, idx], state0[:, idx], masks_b[:, idx])
                dist = torch.distributions.Categorical(logits=logits)
                logp = dist.log_prob(actions_b[:, idx])
                ratio = torch.exp(logp - old_logp[:, idx])
                adv = norm_adv[:, idx]
                policy_loss = -torch.min(ratio * adv, ratio.clamp(1 - clip, 1 + clip) * adv).mean()
                value = value[..., 0]
                clipped = values[:, idx] + (value - values[:, idx]).clamp(-clip, clip)
                ret = returns[:, idx]
                value_loss = 0.5 * torch.max((value - ret) ** 2, (clipped - ret) ** 2).mean()
                entropy = dist.entropy().mean()
                loss = args.value_coef * value_loss + policy_loss - args.entropy_coef * entropy
                optimizer.zero_grad()
                loss.backward()
                nn.utils.clip_grad_norm_(model.parameters(), args.max_grad_norm)
                optimizer.step()
                for k, v in (("policy", policy_loss), ("value", value_loss), ("entropy", entropy)):
                    losses[k] += v.item() / args.ppo_epochs
        state = state.detach()
        window = window[-args.metrics_window :]
        elapsed = time.perf_counter() - t0
        record = {
            "update": update + 1,
            "env_steps": env_steps,
            "steps_per_s": round((update + 1 - start) * n * t_len / elapsed, 1),
            "reward_per_step": round(float(rewards.mean()), 4),
            "rollout_s": round(t_update - t_rollout, 2),  # env steps and the policy's forward passes
            "update_s": round(time.perf_counter() - t_update, 2),  # GAE and the PPO epochs
            "episodes": len(window),
            **{k: round(float(np.mean([w[k] for w in window])), 3) for k in ("success", "spl", "softspl") if window},
            **{f"loss_{k}": round(v, 4) for k, v in losses.items()},
        }
        history.append(record)
        with open(out / "metrics.jsonl", "a") as f:
            f.write(json.dumps(record) + "\n")
        shown = {k: record[k] for k in ("steps_per_s", "reward_per_step", "success", "spl") if k in record}
        progress.update(update + 1, args.updates, shown)
        if (update + 1) % args.checkpoint_every == 0 or update + 1 == args.updates:
            wall = wall_before + elapsed
            save_checkpoint(latest, model, optimizer, update + 1, env_steps, wall, args, env_config, history)
    progress.close()
    envs.close()


# --- export ------------------------------------------------------------------------------------


def export_onnx(model: AvNavPolicy, card: dict | None, producer_version: str = "") -> bytes:
    """The contract file of ``model``: PyTorch's ONNX export (TorchScript exporter, opset 17,
    batch axis dynamic) finished by `sasavan.onnx_contract.finish_policy` (contract inputs and
    outputs, prost's encoding, the card with its ``graph_sha256``)."""
    import io

    model = model.eval()
    d = model.dims
    example = (
        torch.zeros(2, d["depth_height"], d["depth_width"], 1),
        torch.zeros(2, d["spectrogram_freq_bins"], d["spectrogram_frames"], 2),
        torch.zeros(1, 2, d["hidden_size"]),
    )
    batch = {"depth": {0: "N"}, "spectrogram": {0: "N"}, "gru_state_in": {1: "N"}}
    batch.update({name: {0: "N"} for name in onnx_contract.OUTPUT_NAMES})
    batch["gru_state_out"] = {1: "N"}
    buffer = io.BytesIO()
    with warnings.catch_warnings():
        # The TorchScript exporter is deprecated (torch >= 2.9) but exports nn.GRU as one ONNX
        # GRU node, as the Rust exporter writes it; its warning about GRUs and batch sizes is
        # for models without an h0 input (ours has one; tests/test_torch_example.py checks
        # batches other than the traced one), and the tracer's about nn.GRU's input checks.
        warnings.simplefilter("ignore", (DeprecationWarning, UserWarning, torch.jit.TracerWarning))
        torch.onnx.export(
            model,
            example,
            buffer,
            input_names=list(onnx_contract.INPUT_NAMES),
            output_names=list(onnx_contract.OUTPUT_NAMES),
            dynamic_axes=batch,
            opset_version=onnx_contract.OPSET,
            dynamo=False,
        )
    return onnx_contract.finish_policy(
        buffer.getvalue(),
        d,
        card,
        producer_name="sasavan torch_ppo.py",
        producer_version=producer_version or f"torch {torch.__version__}",
    )


def model_card(ckpt: dict, model: AvNavPolicy, notes: str) -> dict:
    """The card: a ``TrainConfig``-shaped ``config`` (env, data, model, ppo, run) so that
    ``sasavan-train eval --model`` and the viewer read it as they read the trainer's."""
    args = ckpt["args"]
    last = ckpt["history"][-1] if ckpt["history"] else {}
    metrics = {}
    if "success" in last:  # the last training episodes (`--metrics-window`), as the trainer's cards
        metrics["train_window"] = {k: last[k] for k in ("success", "spl", "softspl", "episodes")}
    return {
        "model": "av_nav",
        "config": {
            "env": ckpt["env_config"],
            "data": {"family": args["family"], "train_split": "train", "val_split": "val_unheard", "sounds": "embedded"},
            "model": {
                "depth_channels": list(model.channels),
                "audio_channels": list(model.channels),
                "hidden_size": model.dims["hidden_size"],
                "encoder_style": "av_nav",
                "num_classes": model.dims["num_classes"],
            },
            "ppo": {
                "lr": args["lr"],
                "clip_param": args["clip"],
                "ppo_epoch": args["ppo_epochs"],
                "num_mini_batch": args["num_mini_batch"],
                "num_steps": args["num_steps"],
                "entropy_coef": args["entropy_coef"],
                "value_loss_coef": args["value_coef"],
                "gamma": args["gamma"],
                "gae_lambda": args["gae_lambda"],
                "max_grad_norm": args["max_grad_norm"],
            },
            "run": {"name": Path(args["out"]).name, "seed": args["seed"], "num_envs": args["num_envs"], "num_updates": args["updates"]},
        },
        "seed": args["seed"],
        "env_steps": ckpt["env_steps"],
        "updates": ckpt["update"],
        "wall_clock_s": float(ckpt["wall_clock_s"]),
        "git_commit": None,
        "sound_split": sound_split(args["family"]),
        "parameters": parameter_count(model),
        "metrics": metrics,
        "notes": notes,
    }


def sound_split(family: str) -> dict:
    """The card's training and validation sound categories, read from the envs the run trained
    and validated on (the embedded bank), so the viewer marks each sound heard or unheard."""
    categories = lambda **task: sorted({s for s in sasavan.AudioGoalEnv(family=family, **task).episode_sounds if s})  # noqa: E731
    return {
        "train": categories(split="train"),
        "val": categories(split="val", sounds="unheard"),
        "episode_sources": [f"scenes/episodes/{family}/train.json.gz", f"scenes/episodes/{family}/val_unheard.json.gz"],
    }


def upsert_index(index_path: Path, onnx_path: Path, card_path: Path, card: dict, name: str) -> None:
    """Adds (or replaces, by ``id``) the model's entry in ``models/index.json``."""
    index = json.loads(index_path.read_text()) if index_path.exists() else {"format": 1, "models": []}
    base = index_path.parent.resolve()
    rel = lambda p: p.resolve().relative_to(base).as_posix()  # noqa: E731
    entry = {
        "id": rel(onnx_path)[: -len(".onnx")],
        "name": name,
        "family": card["config"]["data"]["family"],
        "method": card["model"],
        "onnx": rel(onnx_path),
        "card": rel(card_path),
        "bytes": onnx_path.stat().st_size,
        "env_steps": card["env_steps"],
        "notes": card["notes"],
        "val_unheard": {},
    }
    index["models"] = sorted([m for m in index["models"] if m["id"] != entry["id"]] + [entry], key=lambda m: m["id"])
    index_path.write_text(json.dumps(index, indent=2, ensure_ascii=False) + "\n")


def export(args) -> None:
    ckpt = torch.load(args.checkpoint, weights_only=False)
    model = AvNavPolicy(ckpt["dims"], channels=ckpt["channels"])
    model.load_state_dict(ckpt["model"])
    notes = args.notes or (
        f"example: torch_ppo.py (PyTorch PPO, not the Rust trainer), {ckpt['update']} updates, "
        f"{ckpt['env_steps']:,} env steps; not a trained result"
    )
    card = model_card(ckpt, model, notes)
    data = export_onnx(model, card)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_bytes(data)
    card_path = out.with_name(out.name[: -len(".onnx")] + ".model_card.json") if out.name.endswith(".onnx") else out.with_suffix(".model_card.json")
    embedded = onnx_contract.metadata(data)[onnx_contract.MODEL_CARD_METADATA_KEY]
    card_path.write_text(embedded)  # the same text as embedded, digest included
    policy = sasavan.Policy(out)  # the tract runner: contract, digest and finite weights checked
    print(f"wrote {out} ({len(data):,} bytes, graph_sha256 {policy.model_card['graph_sha256'][:12]}…) and {card_path}")
    if args.index:
        upsert_index(Path(args.index), out, card_path, card, args.name or f"PyTorch PPO ({card['config']['data']['family']})")
        print(f"listed it in {args.index}")


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    t = sub.add_parser("train", help="train (or --resume) a policy; checkpoints in --out")
    t.add_argument("--out", required=True, help="run folder: latest.pt, metrics.jsonl")
    t.add_argument("--resume", action="store_true", help="continue from --out/latest.pt")
    t.add_argument("--family", default="apartment", choices=["apartment", "house"])
    t.add_argument("--env-config", help="an EnvConfig JSON file (default: the shipped av_nav card's config.env)")
    t.add_argument("--seed", type=int, default=0)
    t.add_argument("--updates", type=int, default=100, help="train until this many PPO updates in all")
    t.add_argument("--num-envs", type=int, default=4)
    t.add_argument("--num-steps", type=int, default=64, help="rollout length per env (the reference: 150)")
    t.add_argument("--hidden-size", type=int, default=128, help="GRU and encoder width (the reference: 512)")
    t.add_argument("--channels", default="16,32,32", help="conv channels (the reference: 32,64,64)")
    t.add_argument("--lr", type=float, default=2.5e-4)
    t.add_argument("--no-lr-decay", dest="lr_decay", action="store_false", help="constant lr and clip")
    t.add_argument("--clip", type=float, default=0.1)
    t.add_argument("--ppo-epochs", type=int, default=4)
    t.add_argument("--num-mini-batch", type=int, default=1)
    t.add_argument("--entropy-coef", type=float, default=0.2, help="AV-Nav's 0.20")
    t.add_argument("--value-coef", type=float, default=0.5)
    t.add_argument("--gamma", type=float, default=0.99)
    t.add_argument("--gae-lambda", type=float, default=0.95)
    t.add_argument("--max-grad-norm", type=float, default=0.5)
    t.add_argument("--checkpoint-every", type=int, default=10, help="write latest.pt every N updates")
    t.add_argument("--metrics-window", type=int, default=50, help="episodes the success / SPL figures average")
    t.add_argument("--torch-threads", type=int, default=1)
    t.add_argument("--env-threads", type=int, default=None, help="vec env worker threads (default: one per core)")
    e = sub.add_parser("export", help="write a checkpoint as a contract ONNX file (+ card, + index entry)")
    e.add_argument("--checkpoint", required=True)
    e.add_argument("--out", required=True, help="the .onnx file; its card goes next to it")
    e.add_argument("--index", help="models/index.json to list it in")
    e.add_argument("--name", help="the viewer's label (default: 'PyTorch PPO (<family>)')")
    e.add_argument("--notes", help="the card's notes")
    args = parser.parse_args(argv)
    if args.command == "train":
        if args.updates < 1 or args.num_envs < 1 or args.num_steps < 1 or args.checkpoint_every < 1:
            parser.error("--updates, --num-envs, --num-steps and --checkpoint-every must be positive")
        train(args)
    else:
        export(args)


if __name__ == "__main__":
    main()
