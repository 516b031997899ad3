"""The sound bank and held-out families: the Python env loads a task's sounds through the loader
the trainer uses, so ``sound_bank="both"`` with a config's held-out families gives the sounds a
recipe-v2 run trains and is evaluated on. The recorded pack's tests skip where it is not fetched
(`sasavan sounds fetch`; CI fetches it where apt is present)."""

import os
from pathlib import Path

import pytest

import sasavan
from conftest import MODELS, REPO

HELD_OUT = ["voice", "water", "nature_crowd"]
PACK = Path(os.environ.get("SASAVAN_SOUND_CACHE", REPO / ".cache" / "sound-pack"))
needs_pack = pytest.mark.skipif(not (PACK / "pack.json").is_file(), reason=f"the real sound pack is not fetched into {PACK}")


def sounds(**kwargs) -> list:
    return sasavan.AudioGoalEnv(family="apartment", **kwargs).episode_sounds


def test_the_embedded_bank_keeps_the_committed_sounds():
    env = sasavan.AudioGoalEnv(family="apartment", split="val", sounds="unheard")
    assert len(env.episode_sounds) == env.num_episodes
    assert all(s and not s.startswith("real/") for s in env.episode_sounds)


def test_bad_sound_arguments_name_the_argument(tmp_path, monkeypatch):
    with pytest.raises(ValueError, match="^sound_bank: unknown sound selection"):
        sounds(split="val", sounds="heard", sound_bank="recorded")
    with pytest.raises(ValueError, match="^held_out_families:"):
        sounds(split="test", sounds="unheard_family")
    with pytest.raises(ValueError, match="^sounds: .*unheard_family"):
        sounds(split="test", sounds="unhearde")
    # The recorded pack missing: the error names the argument and says how to fetch it.
    monkeypatch.setenv("SASAVAN_SOUND_CACHE", str(tmp_path))
    with pytest.raises(ValueError, match=r"^sound_bank: .*sasavan sounds fetch"):
        sounds(split="val", sounds="heard", sound_bank="real")


@needs_pack
def test_both_banks_with_held_out_families_split_the_sounds_as_training_does():
    train = set(sounds(split="train", sound_bank="both", held_out_families=HELD_OUT, sound_seed=0))
    family = set(sounds(split="test", sounds="unheard_family", sound_bank="both", held_out_families=HELD_OUT, sound_seed=1))
    unheard = set(sounds(split="test", sounds="unheard", sound_bank="both", held_out_families=HELD_OUT, sound_seed=1))
    heard = set(sounds(split="val", sounds="heard", sound_bank="both", held_out_families=HELD_OUT, sound_seed=1))
    assert any(s.startswith("real/") for s in train) and any(not s.startswith("real/") for s in train)
    assert family and not family & train, "the held-out families are never trained on"
    assert not unheard & train and heard <= train
    # Holding the families out moves their sounds out of training, and only theirs.
    everything = set(sounds(split="train", sound_bank="both", sound_seed=0))
    assert train < everything and everything - train <= family


@needs_pack
def test_redrawn_sounds_follow_the_seed():
    a = sounds(split="val", sounds="unheard", sound_bank="real", sound_seed=1)
    assert a == sounds(split="val", sounds="unheard", sound_bank="real", sound_seed=1)
    assert a != sounds(split="val", sounds="unheard", sound_bank="real", sound_seed=2)
    assert all(s.startswith("real/") for s in a)


@needs_pack
def test_a_shipped_models_card_gives_its_sound_options():
    policy = sasavan.Policy(MODELS / "apartment" / "sa2_av_nav.onnx")
    options = policy.sound_options
    card = policy.model_card["config"]
    assert options == {
        "sound_bank": card["data"]["sounds"],
        "held_out_families": card["data"].get("held_out_families", []),
        "sound_seed": card["run"]["seed"] + 1,
    }
    env = sasavan.AudioGoalEnv(family="apartment", split="val", sounds="unheard", env_config=policy.env_config, **options)
    obs, info = env.reset(seed=0)
    assert obs["spectrogram"].shape == env.observation_space["spectrogram"].shape
