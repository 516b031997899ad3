"""Steps/s of the Python vector env against the Rust vec env it wraps, side by side.

Two vector envs with the same arguments, seed and actions walk the same trajectories: one is
stepped through `sasavan.AudioGoalVectorEnv.step` (numpy batches, info dicts, the GIL released
while the Rust part runs), the other by `NativeVecEnv.time_native_steps`, which loops over
`VecEnv::step` in Rust and drops the results. Rounds alternate between the two so that the
machine's load hits both alike (which goes first alternates too); the figures are medians
over rounds, and the median of the rounds' paired ratios.

    python crate/py/bench.py --num-envs 16 --steps 200 --rounds 7
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time

import numpy as np

import sasavan


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--num-envs", type=int, default=16)
    parser.add_argument("--threads", type=int, default=None, help="worker threads (default: one per core)")
    parser.add_argument("--steps", type=int, default=200, help="vector steps per round")
    parser.add_argument("--rounds", type=int, default=7)
    parser.add_argument("--warmup", type=int, default=100, help="vector steps before timing")
    parser.add_argument("--family", default="apartment")
    parser.add_argument("--split", default="train")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--no-audio",
        action="store_true",
        help="silent spectrograms: env steps are then cheap and the Python layer's share is largest",
    )
    args = parser.parse_args()

    kwargs = dict(num_envs=args.num_envs, family=args.family, split=args.split, threads=args.threads)
    if args.no_audio:
        kwargs["env_config"] = {"audio": {"enabled": False}, "episode_order": "shuffled"}
    python_env = sasavan.AudioGoalVectorEnv(**kwargs)
    rust_env = sasavan.AudioGoalVectorEnv(**kwargs)._native
    rng = np.random.default_rng(args.seed)
    # Walking policy: mostly forward, some turns, a rare STOP (episodes end and auto-reset).
    total = args.warmup + args.rounds * args.steps
    actions = rng.choice(4, size=(total, args.num_envs), p=[0.02, 0.58, 0.2, 0.2]).astype(np.int64)

    python_env.reset(seed=args.seed)
    rust_env.reset(args.seed)
    for t in range(args.warmup):
        python_env.step(actions[t])
    rust_env.time_native_steps(actions[: args.warmup])

    load_before = os.getloadavg()
    python_rates, rust_rates = [], []
    env_steps = args.steps * args.num_envs
    for r in range(args.rounds):
        chunk = actions[args.warmup + r * args.steps : args.warmup + (r + 1) * args.steps]

        def time_python() -> float:
            start = time.perf_counter()
            for step_actions in chunk:
                python_env.step(step_actions)
            return time.perf_counter() - start

        # Which one goes first alternates, so that a trend in the machine's load evens out.
        if r % 2 == 0:
            python_s, rust_s = time_python(), rust_env.time_native_steps(chunk)
        else:
            rust_s, python_s = rust_env.time_native_steps(chunk), time_python()
        python_rates.append(env_steps / python_s)
        rust_rates.append(env_steps / rust_s)
        print(f"round {r}: python {python_rates[-1]:9.0f} env steps/s, rust {rust_rates[-1]:9.0f} env steps/s")
    load_after = os.getloadavg()
    python_env.close()
    rust_env.close()

    python_median, rust_median = statistics.median(python_rates), statistics.median(rust_rates)
    ratio = python_median / rust_median
    paired = statistics.median(p / q for p, q in zip(python_rates, rust_rates))
    print(f"median: python vector env {python_median:.0f} env steps/s, rust vec env {rust_median:.0f} env steps/s")
    print(f"ratio python / rust: {ratio:.3f} of the medians, {paired:.3f} median of the rounds' ratios (goal ≥ 0.80)")
    print(f"load average (1, 5, 15 min) before {load_before}, after {load_after}; {os.cpu_count()} cores")
    summary = {
        "num_envs": args.num_envs,
        "steps_per_round": args.steps,
        "rounds": args.rounds,
        "audio": not args.no_audio,
        "python_env_steps_per_s": round(python_median),
        "rust_env_steps_per_s": round(rust_median),
        "ratio": round(ratio, 3),
        "median_round_ratio": round(paired, 3),
        "load_before": load_before,
        "load_after": load_after,
    }
    print(json.dumps(summary))


if __name__ == "__main__":
    main()
