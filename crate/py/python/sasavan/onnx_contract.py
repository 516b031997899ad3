"""Writing a policy from a Python framework (PyTorch, ...) in the ONNX I/O contract of
``crate/policy/src/contract.rs``, with its model card embedded as the Rust exporter embeds it.

Pure Python and numpy-free: the ONNX file is read and written at the protobuf wire level, so no
``onnx`` package is needed. `finish_policy` takes the bytes a framework exported (any graph whose
inputs are named ``depth``, ``spectrogram``, ``gru_state_in`` and whose outputs are named
``action_logits``, ``value``, ``gru_state_out``, ``location``, ``class_logits``) and returns the
file the runner (`sasavan.Policy`, the CLI evaluator, the viewer) accepts:

- the graph's inputs and outputs are rewritten as the contract declares them (float32, the batch
  axis symbolic ``"N"``, every other axis fixed), exactly as ``contract::value_info`` writes them;
  the exporter's ``value_info`` hints and doc strings are dropped;
- the model card (`model_card_json`: ``serde_json::to_string_pretty`` of ``ModelCard``, byte for
  byte) is stored under ``sasavan.model_card`` with ``graph_sha256`` set;
- the whole file is encoded as the Rust side's prost encodes a decoded model, so the digest the
  runner recomputes (`graph_sha256`) is the one in the card.

**What the digest hashes.** ``integrity::graph_sha256`` is SHA-256 of the ``GraphProto`` that
tract decoded, re-encoded by prost with tract's schema (``onnx.proto3``): fields in tag order,
unknown fields dropped, scalars equal to zero and empty strings left out, repeated numbers packed.
A file written by the ``onnx`` Python package (proto2: explicit zeros kept, ``ints`` attributes
and ``dims`` unpacked) therefore hashes differently from its own bytes; `canonical` reproduces
prost's encoding of any graph, whoever wrote it.
"""

from __future__ import annotations

import hashlib
import json
import math
import struct
from collections.abc import Sequence

MODEL_CARD_METADATA_KEY = "sasavan.model_card"
INPUT_NAMES = ("depth", "spectrogram", "gru_state_in")
OUTPUT_NAMES = ("action_logits", "value", "gru_state_out", "location", "class_logits")
BATCH_DIM_NAME = "N"
NUM_ACTIONS = 4
LOCATION_DIMS = 3
#: The opset the Rust exporter writes (``onnx_export::OPSET``), and the one the PyTorch example
#: exports with. Others are kept as exported; whether tract runs them is for the runner to say
#: when it loads the file.
OPSET = 17
IR_VERSION = 8

# --- protobuf wire format -------------------------------------------------------------------

_MASK64 = (1 << 64) - 1


def _varint(value: int) -> bytes:
    value &= _MASK64
    out = bytearray()
    while True:
        byte = value & 0x7F
        value >>= 7
        if value:
            out.append(byte | 0x80)
        else:
            out.append(byte)
            return bytes(out)


def _read_varint(data: bytes, pos: int) -> tuple[int, int]:
    result = shift = 0
    while True:
        if pos >= len(data):
            raise ValueError("truncated varint")
        byte = data[pos]
        pos += 1
        result |= (byte & 0x7F) << shift
        if not byte & 0x80:
            return result & _MASK64, pos
        shift += 7
        if shift >= 70:
            raise ValueError("varint longer than 10 bytes")


def fields(data: bytes) -> list[tuple[int, int, object]]:
    """The fields of one message in file order: ``(tag, wire_type, value)``, the value an int
    (varint), ``bytes`` (length-delimited) or the raw 4 / 8 bytes (fixed32 / fixed64)."""
    out, pos = [], 0
    while pos < len(data):
        key, pos = _read_varint(data, pos)
        tag, wire = key >> 3, key & 7
        if wire == 0:
            value, pos = _read_varint(data, pos)
        elif wire == 1:
            value, pos = data[pos : pos + 8], pos + 8
        elif wire == 2:
            n, pos = _read_varint(data, pos)
            value, pos = data[pos : pos + n], pos + n
        elif wire == 5:
            value, pos = data[pos : pos + 4], pos + 4
        else:
            raise ValueError(f"unsupported wire type {wire} (field {tag})")
        if pos > len(data):
            raise ValueError(f"field {tag} runs past the end of its message")
        out.append((tag, wire, value))
    return out


def _key(tag: int, wire: int) -> bytes:
    return _varint(tag << 3 | wire)


def _len_field(tag: int, payload: bytes) -> bytes:
    return _key(tag, 2) + _varint(len(payload)) + payload


# --- tract's ONNX schema (tract-onnx 0.23, protos/onnx/onnx.proto3, as prost generates it) ----
#
# kind: "int64" / "int32" / "uint64" / "enum" (varints), "float", "double", "string", "bytes", or a
# message name; label: "plain" (proto3 implicit presence: zero / empty is not written), "optional"
# (explicit presence), "repeated", "oneof" (written whenever set).

_SCHEMA: dict[str, dict[int, tuple[str, str]]] = {
    "ModelProto": {
        1: ("int64", "plain"),  # ir_version
        2: ("string", "plain"),  # producer_name
        3: ("string", "plain"),  # producer_version
        4: ("string", "plain"),  # domain
        5: ("int64", "plain"),  # model_version
        6: ("string", "plain"),  # doc_string
        7: ("GraphProto", "optional"),
        8: ("OperatorSetIdProto", "repeated"),
        14: ("StringStringEntryProto", "repeated"),  # metadata_props
        20: ("TrainingInfoProto", "repeated"),
        25: ("FunctionProto", "repeated"),
    },
    "OperatorSetIdProto": {1: ("string", "plain"), 2: ("int64", "plain")},
    "StringStringEntryProto": {1: ("string", "plain"), 2: ("string", "plain")},
    "GraphProto": {
        1: ("NodeProto", "repeated"),
        2: ("string", "plain"),  # name
        5: ("TensorProto", "repeated"),  # initializer
        10: ("string", "plain"),  # doc_string
        11: ("ValueInfoProto", "repeated"),  # input
        12: ("ValueInfoProto", "repeated"),  # output
        13: ("ValueInfoProto", "repeated"),  # value_info
        14: ("TensorAnnotation", "repeated"),
        15: ("SparseTensorProto", "repeated"),
    },
    "NodeProto": {
        1: ("string", "repeated"),
        2: ("string", "repeated"),
        3: ("string", "plain"),
        4: ("string", "plain"),
        5: ("AttributeProto", "repeated"),
        6: ("string", "plain"),
        7: ("string", "plain"),
    },
    "AttributeProto": {
        1: ("string", "plain"),
        2: ("float", "plain"),
        3: ("int64", "plain"),
        4: ("bytes", "plain"),
        5: ("TensorProto", "optional"),
        6: ("GraphProto", "optional"),
        7: ("float", "repeated"),
        8: ("int64", "repeated"),
        9: ("bytes", "repeated"),
        10: ("TensorProto", "repeated"),
        11: ("GraphProto", "repeated"),
        13: ("string", "plain"),
        15: ("TypeProto", "repeated"),
        20: ("enum", "plain"),
        21: ("string", "plain"),
        22: ("SparseTensorProto", "optional"),
        23: ("SparseTensorProto", "repeated"),
    },
    "ValueInfoProto": {1: ("string", "plain"), 2: ("TypeProto", "optional"), 3: ("string", "plain")},
    "TypeProto": {1: ("TypeProto.Tensor", "oneof"), 6: ("string", "plain")},
    "TypeProto.Tensor": {1: ("enum", "plain"), 2: ("TensorShapeProto", "optional")},
    "TensorShapeProto": {1: ("Dimension", "repeated")},
    "Dimension": {1: ("int64", "oneof"), 2: ("string", "oneof"), 3: ("string", "plain")},
    "TensorProto": {
        1: ("int64", "repeated"),  # dims
        2: ("enum", "plain"),  # data_type
        3: ("Segment", "optional"),
        4: ("float", "repeated"),
        5: ("int32", "repeated"),
        6: ("bytes", "repeated"),
        7: ("int64", "repeated"),
        8: ("string", "plain"),  # name
        9: ("bytes", "plain"),  # raw_data
        10: ("double", "repeated"),
        11: ("uint64", "repeated"),
        12: ("string", "plain"),
        13: ("StringStringEntryProto", "repeated"),
        14: ("enum", "optional"),  # data_location
    },
    "Segment": {1: ("int64", "plain"), 2: ("int64", "plain")},
    "SparseTensorProto": {1: ("TensorProto", "optional"), 2: ("TensorProto", "optional"), 3: ("int64", "repeated")},
    "TensorAnnotation": {1: ("string", "optional"), 2: ("StringStringEntryProto", "repeated")},
}
_ONEOF_GROUPS = {"TypeProto": (1,), "Dimension": (1, 2)}
_VARINTS = ("int64", "int32", "uint64", "enum")


def _scalar_values(kind: str, wire: int, value) -> list:
    """The values of one occurrence of a scalar field (a packed run holds several)."""
    if kind in _VARINTS:
        if wire == 0:
            return [value]
        data, pos, out = value, 0, []
        while pos < len(data):
            v, pos = _read_varint(data, pos)
            out.append(v)
        return out
    size = 4 if kind == "float" else 8
    if wire == 2:
        return [value[i : i + size] for i in range(0, len(value), size)]
    return [value]


def _normalise_varint(kind: str, v: int) -> int:
    # prost truncates int32 and enum varints to 32 bits and writes them back sign-extended.
    if kind in ("int32", "enum"):
        v &= 0xFFFFFFFF
        if v >= 1 << 31:
            v -= 1 << 32
    return v & _MASK64


def _is_zero(kind: str, raw) -> bool:
    if kind in _VARINTS:
        return raw == 0
    if kind == "float":
        return struct.unpack("<f", raw)[0] == 0.0  # -0.0 too, as prost's `!= 0.0`
    return struct.unpack("<d", raw)[0] == 0.0


def canonical(data: bytes, message: str) -> bytes:
    """``data`` (one ``message`` of tract's ONNX schema) as prost writes the decoded value."""
    schema = _SCHEMA[message]
    if message in ("TrainingInfoProto", "FunctionProto"):
        raise ValueError(f"{message} is not supported here")
    by_tag: dict[int, list] = {}
    for tag, wire, value in fields(data):
        if tag in schema:
            by_tag.setdefault(tag, []).append((wire, value))
    if message in _ONEOF_GROUPS:  # only the last variant set survives decoding
        present = [t for t, _, _ in fields(data) if t in _ONEOF_GROUPS[message]]
        for t in _ONEOF_GROUPS[message]:
            if present and t != present[-1]:
                by_tag.pop(t, None)
    out = bytearray()
    for tag in sorted(by_tag):
        kind, label = schema[tag]
        occurrences = by_tag[tag]
        if kind in _SCHEMA or kind in ("TrainingInfoProto", "FunctionProto"):
            if kind in ("TrainingInfoProto", "FunctionProto"):
                raise ValueError(f"the model holds a {kind} (field {tag}); not supported")
            if label == "repeated":
                for _, payload in occurrences:
                    out += _len_field(tag, canonical(payload, kind))
            else:  # a singular message seen twice is the merge of both, i.e. their concatenation
                out += _len_field(tag, canonical(b"".join(p for _, p in occurrences), kind))
        elif kind in ("string", "bytes"):
            if label == "repeated":
                for _, payload in occurrences:
                    out += _len_field(tag, payload)
            else:
                payload = occurrences[-1][1]
                if payload or label in ("optional", "oneof"):
                    out += _len_field(tag, payload)
        else:
            values = [v for wire, value in occurrences for v in _scalar_values(kind, wire, value)]
            if label == "repeated":
                if values:
                    if kind in _VARINTS:
                        packed = b"".join(_varint(_normalise_varint(kind, v)) for v in values)
                    else:
                        packed = b"".join(values)
                    out += _len_field(tag, packed)
                continue
            v = values[-1]
            if label == "plain" and _is_zero(kind, v):
                continue
            if kind in _VARINTS:
                out += _key(tag, 0) + _varint(_normalise_varint(kind, v))
            else:
                out += _key(tag, 5 if kind == "float" else 1) + v
    return bytes(out)


def graph_bytes(model: bytes) -> bytes:
    """The serialized ``GraphProto`` of an ONNX file (field 7 of ``ModelProto``)."""
    return b"".join(v for tag, wire, v in fields(model) if tag == 7 and wire == 2)


def graph_sha256(model: bytes) -> str:
    """What ``sasavan_policy::integrity::graph_sha256`` computes for the graph of ``model`` (the
    ONNX file's bytes), and so what the runner compares with the card's ``graph_sha256``."""
    return hashlib.sha256(canonical(graph_bytes(model), "GraphProto")).hexdigest()


def metadata(model: bytes) -> dict[str, str]:
    """The file's ``metadata_props`` (the model card is under ``sasavan.model_card``)."""
    out = {}
    for tag, wire, v in fields(model):
        if tag == 14 and wire == 2:
            entry = {t: val for t, _, val in fields(v)}
            out[entry.get(1, b"").decode()] = entry.get(2, b"").decode()
    return out


# --- the model card as serde_json writes it ----------------------------------------------------


def _ryu(x: float) -> str:
    """A finite float as serde_json writes an f64 (ryu's shortest digits and its layout)."""
    if x == 0.0:
        return "-0.0" if math.copysign(1.0, x) < 0 else "0.0"
    sign = "-" if x < 0 else ""
    mantissa, _, exponent = repr(abs(x)).partition("e")  # Python's repr: the shortest digits too
    whole, _, frac = mantissa.partition(".")
    digits = (whole + frac).lstrip("0")
    k = int(exponent or 0) - len(frac)  # value = int(digits) * 10**k
    stripped = digits.rstrip("0")
    k += len(digits) - len(stripped)
    digits = stripped
    length = len(digits)
    kk = length + k  # 10**(kk-1) <= value < 10**kk
    if 0 <= k and kk <= 16:
        text = digits + "0" * k + ".0"
    elif 0 < kk <= 16:
        text = digits[:kk] + "." + digits[kk:]
    elif -5 < kk <= 0:
        text = "0." + "0" * (-kk) + digits
    elif length == 1:
        text = f"{digits}e{kk - 1}"
    else:
        text = f"{digits[0]}.{digits[1:]}e{kk - 1}"
    return sign + text


def _json_string(s: str) -> str:
    return json.dumps(s, ensure_ascii=False)


def _pretty(value, indent: int) -> str:
    pad, inner = "  " * indent, "  " * (indent + 1)
    if value is None:
        return "null"
    if value is True:
        return "true"
    if value is False:
        return "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return _ryu(value) if math.isfinite(value) else "null"
    if isinstance(value, str):
        return _json_string(value)
    if isinstance(value, dict):
        if not value:
            return "{}"
        items = [f"{inner}{_json_string(k)}: {_pretty(v, indent + 1)}" for k, v in value.items()]
        return "{\n" + ",\n".join(items) + "\n" + pad + "}"
    if isinstance(value, (list, tuple)):
        if not value:
            return "[]"
        return "[\n" + ",\n".join(inner + _pretty(v, indent + 1) for v in value) + "\n" + pad + "]"
    raise TypeError(f"model card: cannot write a {type(value).__name__}")


def _sorted_maps(value):
    """serde_json's ``Value`` keeps objects in a ``BTreeMap``: keys in byte order."""
    if isinstance(value, dict):
        return {k: _sorted_maps(value[k]) for k in sorted(value, key=lambda k: k.encode())}
    if isinstance(value, (list, tuple)):
        return [_sorted_maps(v) for v in value]
    return value


#: ``ModelCard``'s fields in declaration order (``crate/policy/src/model_card.rs``).
CARD_FIELDS = (
    "model",
    "config",
    "seed",
    "env_steps",
    "updates",
    "wall_clock_s",
    "git_commit",
    "sound_split",
    "parameters",
    "metrics",
    "notes",
    "graph_sha256",
)


def model_card_json(card: dict) -> str:
    """``ModelCard::to_json`` (``serde_json::to_string_pretty``) of ``card``, byte for byte:
    struct fields in declaration order, ``config`` and ``metrics`` with sorted keys, floats in
    ryu's notation, ``graph_sha256`` left out when ``None``."""
    unknown = set(card) - set(CARD_FIELDS)
    if unknown:
        raise ValueError(f"model card: unknown fields {sorted(unknown)} (the fields are {CARD_FIELDS})")
    split = card.get("sound_split") or {}
    ordered = {
        "model": str(card.get("model", "")),
        "config": _sorted_maps(card.get("config")),
        "seed": int(card.get("seed", 0)),
        "env_steps": int(card.get("env_steps", 0)),
        "updates": int(card.get("updates", 0)),
        "wall_clock_s": float(card.get("wall_clock_s", 0.0)),
        "git_commit": card.get("git_commit"),
        "sound_split": {
            "train": list(split.get("train", [])),
            "val": list(split.get("val", [])),
            "episode_sources": list(split.get("episode_sources", [])),
        },
        "parameters": int(card.get("parameters", 0)),
        "metrics": _sorted_maps({g: {k: float(v) for k, v in m.items()} for g, m in (card.get("metrics") or {}).items()}),
        "notes": str(card.get("notes", "")),
    }
    if card.get("graph_sha256") is not None:
        ordered["graph_sha256"] = str(card["graph_sha256"])
    return _pretty(ordered, 0)


# --- the contract's tensors and the finished file ----------------------------------------------


def _dim(axis) -> bytes:
    if axis == BATCH_DIM_NAME:
        return _len_field(2, BATCH_DIM_NAME.encode())
    return _key(1, 0) + _varint(int(axis))  # a oneof: written even when 0


def value_info(name: str, axes: Sequence) -> bytes:
    """``contract::value_info``: a float32 tensor named ``name``, ``"N"`` for the batch axis."""
    shape = b"".join(_len_field(1, _dim(a)) for a in axes)
    tensor = _key(1, 0) + _varint(1) + _len_field(2, shape)
    return _len_field(1, name.encode()) + _len_field(2, _len_field(1, tensor))


def contract_tensors(dims: dict) -> tuple[list, list]:
    """The contract's inputs and outputs for ``dims`` (``PolicyDims``: ``depth_height``,
    ``depth_width``, ``spectrogram_freq_bins``, ``spectrogram_frames``, ``hidden_size``,
    ``num_classes``), as ``(name, axes)`` in the runner's order."""
    n, s = BATCH_DIM_NAME, dims["hidden_size"]
    inputs = [
        ("depth", [n, dims["depth_height"], dims["depth_width"], 1]),
        ("spectrogram", [n, dims["spectrogram_freq_bins"], dims["spectrogram_frames"], 2]),
        ("gru_state_in", [1, n, s]),
    ]
    outputs = [
        ("action_logits", [n, NUM_ACTIONS]),
        ("value", [n, 1]),
        ("gru_state_out", [1, n, s]),
        ("location", [n, LOCATION_DIMS]),
        ("class_logits", [n, dims["num_classes"]]),
    ]
    return inputs, outputs


def _string_field(message: bytes, tag: int) -> str:
    values = [v for t, w, v in fields(message) if t == tag and w == 2]
    return values[-1].decode() if values else ""


def finish_policy(
    exported: bytes,
    dims: dict,
    card: dict | None,
    producer_name: str = "sasavan-python",
    producer_version: str = "",
    graph_name: str = "sasavan_policy_step",
) -> bytes:
    """The contract file for a framework's ONNX export (see the module's doc). ``card`` is the
    model card as a dict (`CARD_FIELDS`; ``graph_sha256`` is filled in); ``None`` writes no card,
    and so no digest, as the Rust exporter does without one."""
    model = fields(exported)
    opsets = [canonical(v, "OperatorSetIdProto") for t, w, v in model if t == 8 and w == 2]
    for raw in opsets:
        entry = {t: v for t, _, v in fields(raw)}
        domain = entry.get(1, b"").decode()
        if domain not in ("", "ai.onnx"):
            raise ValueError(f"the export imports the operator set {domain!r}; only the standard one is expected")
    if any(t in (20, 25) for t, _, _ in model):
        raise ValueError("the export holds training info or local functions; export them inlined")
    graph = fields(graph_bytes(exported))
    names_in = [_string_field(v, 1) for t, _, v in graph if t == 11]
    names_out = [_string_field(v, 1) for t, _, v in graph if t == 12]
    initializers = {_string_field(v, 8) for t, _, v in graph if t == 5}
    missing = [n for n in INPUT_NAMES if n not in names_in]
    extra = [n for n in names_in if n not in INPUT_NAMES and n not in initializers]
    if missing or extra:
        raise ValueError(f"graph inputs {names_in}: the contract's are {list(INPUT_NAMES)} (missing {missing}, unexpected {extra})")
    if sorted(names_out) != sorted(OUTPUT_NAMES):
        raise ValueError(f"graph outputs {names_out}: the contract's are {list(OUTPUT_NAMES)}")
    inputs, outputs = contract_tensors(dims)
    body = bytearray()
    for tag, wire, value in graph:  # nodes and initializers as exported, in their order
        if tag in (1, 5, 15):
            body += _len_field(tag, value)
    body += _len_field(2, graph_name.encode())
    for name, axes in inputs:
        body += _len_field(11, value_info(name, axes))
    for name, axes in outputs:
        body += _len_field(12, value_info(name, axes))
    graph_canonical = canonical(bytes(body), "GraphProto")
    out = bytearray(_key(1, 0) + _varint(IR_VERSION))
    out += _len_field(2, producer_name.encode())
    if producer_version:
        out += _len_field(3, producer_version.encode())
    out += _len_field(7, graph_canonical)
    for raw in opsets:
        out += _len_field(8, raw)
    if card is not None:
        digest = hashlib.sha256(graph_canonical).hexdigest()
        text = model_card_json({**card, "graph_sha256": digest})
        entry = _len_field(1, MODEL_CARD_METADATA_KEY.encode()) + _len_field(2, text.encode())
        out += _len_field(14, entry)
    return canonical(bytes(out), "ModelProto")
