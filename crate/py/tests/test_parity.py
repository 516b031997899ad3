"""Same seed, same actions: the Python envs give exactly the observations, rewards and ends of
the plain Rust env (`_native.reference_rollout`, which steps `AudioGoalEnv` with no Python env
class or numpy views in between), and each env of the vector env matches it too."""

import numpy as np

import sasavan
from sasavan import _native


def random_actions(count, seed):
    rng = np.random.default_rng(seed)
    # Mostly moves and turns, with a STOP now and then so that episodes end and reset.
    actions = rng.choice(4, size=count, p=[0.08, 0.52, 0.2, 0.2])
    return [int(a) for a in actions]


def gym_rollout(env, seed, actions):
    """The single env's observations in `reference_rollout`'s order (reset, steps, reset, ...)."""
    observations, rewards, terminated, truncated = [], [], [], []
    obs, _ = env.reset(seed=seed)
    observations.append(obs)
    for a in actions:
        obs, r, term, trunc, _ = env.step(a)
        observations.append(obs)
        rewards.append(r)
        terminated.append(term)
        truncated.append(trunc)
        if term or trunc:
            obs, _ = env.reset()
            observations.append(obs)
    return observations, rewards, terminated, truncated


def assert_same_rollout(observations, rewards, terminated, truncated, reference):
    assert len(observations) == len(reference["depth"])
    np.testing.assert_array_equal(np.stack([o["depth"] for o in observations]), reference["depth"])
    np.testing.assert_array_equal(np.stack([o["spectrogram"] for o in observations]), reference["spectrogram"])
    np.testing.assert_array_equal(np.asarray(rewards, dtype=np.float32), reference["rewards"])
    np.testing.assert_array_equal(terminated, reference["terminated"])
    np.testing.assert_array_equal(truncated, reference["truncated"])


def test_gym_env_matches_the_rust_env_step_for_step():
    actions = random_actions(120, seed=4)
    env = sasavan.AudioGoalEnv(family="apartment", split="val", sounds="unheard", episode_order="shuffled")
    rollout = gym_rollout(env, 11, actions)
    reference = _native.reference_rollout("apartment", "val", "unheard", 11, actions, episode_order="shuffled")
    assert reference["terminated"].sum() >= 3  # several episodes, so resets are covered
    assert_same_rollout(*rollout, reference)


def test_same_seed_gives_identical_observations_and_another_seed_does_not():
    actions = random_actions(40, seed=5)
    env = sasavan.AudioGoalEnv(family="apartment", split="train")
    first = gym_rollout(env, 7, actions)[0]
    again = gym_rollout(env, 7, actions)[0]
    other = gym_rollout(env, 8, actions)[0]
    assert all(np.array_equal(a["spectrogram"], b["spectrogram"]) for a, b in zip(first, again))
    assert not np.array_equal(first[0]["spectrogram"], other[0]["spectrogram"])


def test_each_vector_env_matches_the_rust_env_seeded_seed_plus_its_index():
    num_envs, steps, seed = 3, 60, 20
    actions = np.stack([random_actions(steps, seed=100 + i) for i in range(num_envs)], axis=1)
    envs = sasavan.AudioGoalVectorEnv(num_envs=num_envs, family="apartment", split="train", threads=2)
    obs, _ = envs.reset(seed=seed)
    per_env = [[{k: v[i] for k, v in obs.items()}] for i in range(num_envs)]
    rewards = [[] for _ in range(num_envs)]
    ends = [([], []) for _ in range(num_envs)]
    for t in range(steps):
        obs, r, term, trunc, info = envs.step(actions[t])
        for i in range(num_envs):
            rewards[i].append(r[i])
            ends[i][0].append(term[i])
            ends[i][1].append(trunc[i])
            if term[i] or trunc[i]:
                per_env[i].append(info["final_obs"][i])  # the ended episode's last
            per_env[i].append({k: v[i] for k, v in obs.items()})  # same-step auto-reset
    envs.close()
    for i in range(num_envs):
        reference = _native.reference_rollout("apartment", "train", "heard", seed + i, [int(a) for a in actions[:, i]])
        assert_same_rollout(per_env[i], rewards[i], ends[i][0], ends[i][1], reference)


def test_vector_env_sequential_order_deals_the_split_out_round_robin():
    env = sasavan.AudioGoalEnv(family="apartment", split="val")
    first_of_each = [env.reset(seed=0)[0]] + [env.reset()[0] for _ in range(3)]
    envs = sasavan.AudioGoalVectorEnv(num_envs=4, family="apartment", split="val")
    obs, _ = envs.reset(seed=0)
    for i in range(4):
        np.testing.assert_array_equal(obs["depth"][i], first_of_each[i]["depth"])
        np.testing.assert_array_equal(obs["spectrogram"][i], first_of_each[i]["spectrogram"])
    envs.close()


def test_shards_deal_the_split_out_round_robin():
    whole = sasavan.AudioGoalEnv(family="apartment", split="val")
    third = sasavan.AudioGoalEnv(family="apartment", split="val", shard=(1, 3))
    assert third.num_episodes == len(range(1, whole.num_episodes, 3))
    whole.reset(seed=0)
    second_episode = whole.reset()[0]  # episode 1 of the split
    np.testing.assert_array_equal(third.reset(seed=0)[0]["spectrogram"], second_episode["spectrogram"])
