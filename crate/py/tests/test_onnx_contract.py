"""`sasavan.onnx_contract` writes what the Rust side writes: the model card as
``ModelCard::to_json`` does, graphs as prost encodes them (so the runner's ``graph_sha256``
check passes), and the contract's inputs and outputs. No torch needed."""

import hashlib
import json

import numpy as np
import pytest

import sasavan
from conftest import MODELS, REPO
from sasavan import onnx_contract as oc

FIXTURE = REPO / "crate" / "web" / "tests" / "fixtures" / "tiny_av_nav.onnx"


def shipped_models():
    found = sorted(MODELS.glob("*/*.onnx"))
    if not found:
        pytest.skip("no shipped models")
    return found


def shipped_policies():
    """The shipped files with a policy model card (the Direction Follower's DoA files carry the
    DF card instead, under its own key)."""
    index = json.loads((MODELS / "index.json").read_text())
    found = sorted(MODELS / m["onnx"] for m in index["models"] if m["method"] != "direction_follower")
    if not found:
        pytest.skip("no shipped policies")
    return found


def test_cards_are_written_byte_for_byte_as_serde_json_writes_them():
    for onnx in shipped_policies():
        embedded = oc.metadata(onnx.read_bytes())[oc.MODEL_CARD_METADATA_KEY]
        assert oc.model_card_json(json.loads(embedded)) == embedded, onnx
        beside = onnx.with_name(onnx.name.replace(".onnx", ".model_card.json")).read_text()
        assert oc.model_card_json(json.loads(beside)) == beside, onnx


def test_floats_follow_ryu_not_python_repr():
    cases = {1e-5: "0.00001", 1e-6: "1e-6", 1.5e-7: "1.5e-7", 123.0: "123.0", 1e16: "1e16", 0.1: "0.1",
             -2.5: "-2.5", 1e15: "1000000000000000.0", 0.20000000298023224: "0.20000000298023224", 0.0: "0.0"}
    for value, text in cases.items():
        assert oc._ryu(value) == text, value


def test_the_rust_exporters_files_are_already_in_prosts_encoding():
    for onnx in shipped_models():
        data = onnx.read_bytes()
        assert oc.canonical(data, "ModelProto") == data, onnx


def test_canonical_encoding_is_proto3_as_prost_writes_it():
    key = lambda tag, wire: bytes([tag << 3 | wire])  # noqa: E731
    # proto2-style AttributeProto: name "pads", explicit i = 0, type INTS (7) written before the
    # ints, the ints unpacked, and an unknown field 30 (tag 30 needs a two-byte key: 0xf0 0x01).
    proto2 = (
        key(1, 2) + b"\x04pads" + key(3, 0) + b"\x00" + b"\xa0\x01\x07"
        + key(8, 0) + b"\x01" + key(8, 0) + b"\x02" + b"\xf0\x01\x05"
    )
    prost = key(1, 2) + b"\x04pads" + key(8, 2) + b"\x02\x01\x02" + b"\xa0\x01\x07"
    assert oc.canonical(proto2, "AttributeProto") == prost
    # A dimension of size 0 is a set oneof: written, unlike a plain zero.
    assert oc.canonical(key(1, 0) + b"\x00", "Dimension") == key(1, 0) + b"\x00"
    assert oc.canonical(key(2, 0) + b"\x00", "TensorProto") == b""
    # An int32 written as a 10-byte negative varint stays negative.
    minus_one = b"\xff" * 9 + b"\x01"
    assert oc.canonical(key(5, 0) + minus_one, "TensorProto") == key(5, 2) + b"\x0a" + minus_one


def card():
    return {
        "model": "av_nav",
        "config": {"env": {}, "data": {"family": "apartment"}},
        "seed": 3,
        "env_steps": 10,
        "updates": 1,
        "wall_clock_s": 1.5,
        "git_commit": None,
        "sound_split": {"train": [], "val": [], "episode_sources": []},
        "parameters": 0,
        "metrics": {},
        "notes": "test",
    }


def test_a_finished_file_passes_the_runners_digest_check_and_runs_as_before(tmp_path):
    original = sasavan.Policy(FIXTURE)
    data = oc.finish_policy(FIXTURE.read_bytes(), original.dims, card())
    path = tmp_path / "finished.onnx"
    path.write_bytes(data)
    finished = sasavan.Policy(path)  # the runner recomputes graph_sha256 and compares
    assert finished.model_card["graph_sha256"] == oc.graph_sha256(data)
    assert finished.model_card["notes"] == "test" and finished.dims == original.dims
    d = original.dims
    rng = np.random.default_rng(0)
    obs = {
        "depth": rng.random((2, d["depth_height"], d["depth_width"], 1), dtype=np.float32),
        "spectrogram": rng.random((2, d["spectrogram_freq_bins"], d["spectrogram_frames"], 2), dtype=np.float32),
    }
    state = rng.standard_normal((1, 2, d["hidden_size"])).astype(np.float32)
    a, b = original.step(obs, state), finished.step(obs, state)
    for name in a:
        np.testing.assert_array_equal(a[name], b[name])
    # A flipped weight bit is refused by the digest.
    damaged = bytearray(data)
    damaged[len(damaged) // 3] ^= 0x01
    (tmp_path / "damaged.onnx").write_bytes(bytes(damaged))
    with pytest.raises(ValueError, match="damaged: its graph's SHA-256"):
        sasavan.Policy(tmp_path / "damaged.onnx")


def test_the_contract_is_enforced_and_its_tensors_are_declared_as_the_rust_side_declares_them():
    dims = sasavan.Policy(FIXTURE).dims
    model = oc.fields(oc.graph_bytes(oc.finish_policy(FIXTURE.read_bytes(), dims, None)))
    outputs = [v for t, _, v in model if t == 12]
    assert [oc.fields(v)[0][2].decode() for v in outputs] == list(oc.OUTPUT_NAMES)
    assert outputs[0] == oc.value_info("action_logits", ["N", 4])
    graph = oc.graph_bytes(FIXTURE.read_bytes())
    renamed = graph.replace(b"\x0dgru_state_out", b"\x0dgru_state_xxx")
    broken = b"\x3a" + bytes(oc._varint(len(renamed))) + renamed
    with pytest.raises(ValueError, match="outputs"):
        oc.finish_policy(broken, dims, None)
    assert hashlib.sha256(oc.canonical(graph, "GraphProto")).hexdigest() == oc.graph_sha256(FIXTURE.read_bytes())
