"""MCAP recordings written by the Rust side, read back with the Python ``mcap`` package.

What is checked, for every recording that can be had on this machine:

- the channels and their schemas: ``/tf`` ``foxglove.FrameTransforms`` and ``/scene*``
  ``foxglove.SceneUpdate`` (protobuf, the schema data a FileDescriptorSet naming the message),
  ``/signals`` ``lwa4.Signals`` (jsonschema, JSON messages);
- message counts (one per sample on ``/tf``, ``/scene``, ``/signals``; the static scene once)
  against the file's own statistics and, for the fixture, against what the Rust side wrote;
- log times non-decreasing, equal to the signals' simulation time;
- decoding: every ``/signals`` message is JSON with the expected keys; ``/tf`` and ``/scene``
  messages are decoded with a small protobuf wire-format reader (frame ids of the chain
  ``world → base → link1 … → tool``, entity ids and frames), and, when ``google.protobuf`` is
  installed, also through the schema's own FileDescriptorSet.

Where the recordings come from (each source skips with its reason when unavailable):

- ``fixture``: ``target/tmp/lwa4-record/fixture.mcap`` (+ ``fixture.json``), written by
  ``cargo test -p lwa4-sim --test record_mcap``;
- ``cli``: the ``lwa4`` binary (``$LWA4_BIN`` or ``target/{release,debug}/lwa4``), running
  ``lwa4 run free_motion --duration 2 --no-plots --out DIR``;
- ``python``: ``lwa4.run("obstacle_two", duration=2).save_mcap(path)`` (never skips), its
  returned message counts the expectation.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from pathlib import Path

import pytest

mcap_reader = pytest.importorskip("mcap.reader", reason="the Python `mcap` package is not installed")

ROOT = Path(__file__).resolve().parents[3]
TARGET = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
TOPICS = {
    "/tf": ("foxglove.FrameTransforms", "protobuf", "protobuf"),
    "/scene": ("foxglove.SceneUpdate", "protobuf", "protobuf"),
    "/scene/path": ("foxglove.SceneUpdate", "protobuf", "protobuf"),
    "/scene/trace": ("foxglove.SceneUpdate", "protobuf", "protobuf"),
    "/signals": ("lwa4.Signals", "jsonschema", "json"),
}
SIGNAL_KEYS = {"t", "q", "qd", "qd_norm", "tau", "x", "x_d", "e", "e_mm", "e_norm_mm", "e_n", "e_n_norm", "manipulability"}


# --- a minimal protobuf wire-format reader (varint and length-delimited fields suffice) ---


def _varint(buf: bytes, i: int) -> tuple[int, int]:
    value, shift = 0, 0
    while True:
        b = buf[i]
        i += 1
        value |= (b & 0x7F) << shift
        if not b & 0x80:
            return value, i
        shift += 7


def fields(buf: bytes) -> list[tuple[int, object]]:
    """(field number, value) pairs of one message: ints for varints, bytes otherwise."""
    out, i = [], 0
    while i < len(buf):
        key, i = _varint(buf, i)
        number, wire = key >> 3, key & 7
        if wire == 0:
            value, i = _varint(buf, i)
        elif wire == 1:
            value, i = buf[i : i + 8], i + 8
        elif wire == 2:
            n, i = _varint(buf, i)
            value, i = buf[i : i + n], i + n
        elif wire == 5:
            value, i = buf[i : i + 4], i + 4
        else:
            raise ValueError(f"unexpected wire type {wire}")
        out.append((number, value))
    return out


def field(buf: bytes, number: int) -> list:
    return [v for n, v in fields(buf) if n == number]


def frame_transforms(data: bytes) -> list[tuple[str, str]]:
    """(parent, child) of every transform: FrameTransforms.transforms = 1; parent = 2, child = 3."""
    return [(field(t, 2)[0].decode(), field(t, 3)[0].decode()) for t in field(data, 1)]


def scene_entities(data: bytes) -> list[tuple[str, str]]:
    """(id, frame_id) of every entity: SceneUpdate.entities = 2; frame_id = 2, id = 3."""
    return [(field(e, 3)[0].decode(), field(e, 2)[0].decode()) for e in field(data, 2)]


# --- the recordings ---


def _fixture() -> tuple[Path, dict]:
    path = TARGET / "tmp" / "lwa4-record" / "fixture.mcap"
    meta = path.with_suffix(".json")
    if not (path.exists() and meta.exists()):
        pytest.skip(f"{path} not found: run `cargo test -p lwa4-sim --test record_mcap` first")
    return path, json.loads(meta.read_text())


def _cli(tmp_path: Path) -> tuple[Path, dict]:
    candidates = [os.environ.get("LWA4_BIN"), TARGET / "release" / "lwa4", TARGET / "debug" / "lwa4", shutil.which("lwa4")]
    binary = next((Path(c) for c in candidates if c and Path(c).is_file()), None)
    if binary is None:
        pytest.skip("no `lwa4` binary (set LWA4_BIN or `cargo build --bin lwa4`)")
    out = tmp_path / "out"
    cmd = [str(binary), "run", "free_motion", "--duration", "2", "--no-plots", "--out", str(out)]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, f"{cmd} failed: {done.stderr}"
    found = sorted(out.rglob("*.mcap"))
    assert found, f"{cmd} wrote no .mcap under {out}"
    return found[0], {}


def _python(tmp_path: Path) -> tuple[Path, dict]:
    import lwa4

    run = lwa4.run("obstacle_two", duration=2.0)
    path = tmp_path / "python.mcap"
    c = run.save_mcap(path)
    counts = {"/tf": c["tf"], "/scene": c["scene"], "/scene/path": c["path"], "/scene/trace": c["trace"]}
    counts["/signals"] = c["signals"]
    return path, {"samples": len(run), "counts": counts, "joints": run.q.shape[1], "frames": run.frames.shape[1]}


@pytest.fixture(params=["fixture", "cli", "python"])
def recording(request, tmp_path) -> tuple[Path, dict]:
    if request.param == "fixture":
        return _fixture()
    return _cli(tmp_path) if request.param == "cli" else _python(tmp_path)


def read(path: Path):
    with open(path, "rb") as f:
        reader = mcap_reader.make_reader(f)
        summary = reader.get_summary()
        messages = [(channel.topic, message) for _, channel, message in reader.iter_messages(log_time_order=False)]
    return summary, messages


def test_channels_schemas_and_counts(recording):
    path, expected = recording
    summary, messages = read(path)
    assert summary is not None, "no summary section: the file is not indexed"
    channels = {c.topic: c for c in summary.channels.values()}
    assert set(channels) == set(TOPICS)
    for topic, (name, schema_encoding, encoding) in TOPICS.items():
        channel = channels[topic]
        schema = summary.schemas[channel.schema_id]
        assert (schema.name, schema.encoding, channel.message_encoding) == (name, schema_encoding, encoding)
        if schema_encoding == "protobuf":
            # A FileDescriptorSet: holds the .proto file name and the message name.
            short = name.split(".")[1]
            assert f"foxglove/{short}.proto".encode() in schema.data and short.encode() in schema.data
        else:
            js = json.loads(schema.data)
            assert js["type"] == "object" and SIGNAL_KEYS <= set(js["properties"])

    counts = {topic: sum(1 for t, _ in messages if t == topic) for topic in TOPICS}
    stats = summary.statistics
    assert stats.message_count == len(messages)
    by_id = {c.id: c.topic for c in summary.channels.values()}
    assert {by_id[k]: v for k, v in stats.channel_message_counts.items()} == counts
    samples = counts["/signals"]
    assert samples > 0
    assert counts["/tf"] == counts["/scene"] == samples
    assert counts["/scene/path"] == 1
    assert 1 <= counts["/scene/trace"] <= 101
    if expected:
        assert samples == expected["samples"]
        assert counts == expected["counts"]


def test_log_times_and_signals_decode(recording):
    path, expected = recording
    _, messages = read(path)
    per_topic: dict[str, list[int]] = {}
    for topic, m in messages:
        per_topic.setdefault(topic, []).append(m.log_time)
        assert m.publish_time == m.log_time
    for topic, times in per_topic.items():
        assert times == sorted(times), f"{topic}: log times go backwards"
    signals = [(m.log_time, json.loads(m.data)) for t, m in messages if t == "/signals"]
    joints = len(signals[0][1]["q"])
    if expected:
        assert joints == expected["joints"]
    for log_time, s in signals:
        assert SIGNAL_KEYS <= set(s), set(s) ^ SIGNAL_KEYS
        assert log_time == round(s["t"] * 1e9)
        assert len(s["q"]) == len(s["qd"]) == len(s["tau"]) == len(s["e_n"]) == joints
        assert len(s["x"]) == len(s["x_d"]) == len(s["e"]) == 3
        if all(v is not None for v in s["e"]):
            assert s["e_mm"] == pytest.approx([1e3 * v for v in s["e"]], rel=1e-12, abs=1e-15)
    assert per_topic["/tf"] == [lt for lt, _ in signals] == per_topic["/scene"]


def test_transforms_and_scene_decode(recording):
    path, expected = recording
    _, messages = read(path)
    tf = [m.data for t, m in messages if t == "/tf"]
    for data in (tf[0], tf[-1]):
        pairs = frame_transforms(data)
        frames = len(pairs) - 1
        chain = ["world", "base"] + [f"link{k}" for k in range(1, frames)] + ["tool"]
        assert pairs == list(zip(chain[:-1], chain[1:]))
        if expected:
            assert frames == expected["frames"]
    scene = [m.data for t, m in messages if t == "/scene"]
    entities = scene_entities(scene[-1])
    assert entities[0] == ("arm", "world")
    assert all(frame == "world" for _, frame in entities)
    assert all(i.startswith("obstacle/") for i, _ in entities[1:])
    path_scene = next(m.data for t, m in messages if t == "/scene/path")
    assert ("desired_path", "world") in scene_entities(path_scene)


def test_protobuf_schemas_decode_with_google_protobuf(recording):
    pytest.importorskip("google.protobuf", reason="google.protobuf not installed (optional)")
    from google.protobuf import descriptor_pb2, descriptor_pool, message_factory

    path, _ = recording
    with open(path, "rb") as f:
        reader = mcap_reader.make_reader(f)
        seen = set()
        for schema, channel, message in reader.iter_messages(topics=["/tf", "/scene"]):
            if channel.topic in seen:
                continue
            seen.add(channel.topic)
            fds = descriptor_pb2.FileDescriptorSet.FromString(schema.data)
            pool = descriptor_pool.DescriptorPool()
            for fd in fds.file:
                pool.Add(fd)
            cls = message_factory.GetMessageClass(pool.FindMessageTypeByName(schema.name))
            decoded = cls.FromString(message.data)
            if channel.topic == "/tf":
                assert decoded.transforms[0].parent_frame_id == "world"
                assert decoded.transforms[-1].child_frame_id == "tool"
            else:
                assert decoded.entities[0].id == "arm"
    assert seen == {"/tf", "/scene"}
