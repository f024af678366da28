"""metadata.yaml, property-based: any content is read or refused with one BagError, and what
the recorder writes reads back field for field."""

from __future__ import annotations

import string
import tempfile
from pathlib import Path

import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from audio_vla_core.cli.main import main
from audio_vla_core.recording.errors import BagError
from audio_vla_core.recording.inspect import read_metadata
from audio_vla_core.recording.metadata import BagSummary, FileRecord, TopicRecord

scalars = st.one_of(st.none(), st.booleans(), st.integers(), st.floats(), st.text(max_size=20))
documents = st.recursive(
    scalars,
    lambda inner: st.lists(inner, max_size=4)
    | st.dictionaries(st.text(max_size=12), inner, max_size=4),
    max_leaves=20,
)
names = st.text(string.ascii_lowercase + "/_", min_size=1, max_size=20)


def valid_document() -> dict:
    topics = [TopicRecord("/a", "std_msgs/msg/String", [], "", 3)]
    summary = BagSummary([FileRecord("x_0.mcap", 5, 9, 3)], topics, 5, 9, {"k": "v"}, "zstd")
    return summary.document()


def paths(doc, prefix=()):
    """Every (path, value) of a nested document."""
    yield prefix, doc
    if isinstance(doc, dict):
        for key, value in doc.items():
            yield from paths(value, (*prefix, key))
    elif isinstance(doc, list):
        for i, value in enumerate(doc):
            yield from paths(value, (*prefix, i))


def replaced(doc, path, value):
    if not path:
        return value
    copy = dict(doc) if isinstance(doc, dict) else list(doc)
    copy[path[0]] = replaced(doc[path[0]], path[1:], value)
    return copy


def read_or_refuse(content: bytes) -> dict | None:
    with tempfile.TemporaryDirectory() as folder:
        (Path(folder) / "metadata.yaml").write_bytes(content)
        try:
            return read_metadata(Path(folder))
        except BagError as e:
            assert "\n" not in str(e)
            return None


@settings(max_examples=100)
@given(st.binary(max_size=200))
def test_any_bytes_are_read_or_refused(content):
    read_or_refuse(content)


@settings(max_examples=60)
@given(documents)
def test_any_document_is_read_or_refused(doc):
    read_or_refuse(yaml.safe_dump(doc).encode())


@settings(max_examples=60)
@given(st.data())
def test_a_valid_document_with_one_field_replaced_is_read_or_refused(data):
    doc = valid_document()
    path, _ = data.draw(st.sampled_from(list(paths(doc))[1:]))
    read_or_refuse(yaml.safe_dump(replaced(doc, path, data.draw(documents))).encode())


@settings(max_examples=30)
@given(st.data())
def test_bag_info_never_raises_on_a_mutated_document(data):
    doc = valid_document()
    path, _ = data.draw(st.sampled_from(list(paths(doc))[1:]))
    with tempfile.TemporaryDirectory() as folder:
        (Path(folder) / "metadata.yaml").write_text(
            yaml.safe_dump(replaced(doc, path, data.draw(documents))))
        assert main(["bag", "info", folder]) in (0, 2)


@settings(max_examples=40)
@given(st.lists(st.tuples(names, names, st.integers(0, 2**40)), min_size=1, max_size=5,
                unique_by=lambda t: t[0]),
       st.integers(0, 2**62), st.integers(0, 2**40),
       st.dictionaries(names, st.text(max_size=30), max_size=5))
def test_written_metadata_reads_back(topics, start, duration, custom):
    records = [TopicRecord(name, kind, [], "", count) for name, kind, count in topics]
    summary = BagSummary([FileRecord("x_0.mcap", start, start + duration, 1)], records, start,
                         start + duration, custom, "zstd")
    with tempfile.TemporaryDirectory() as folder:
        summary.write(Path(folder))
        meta = read_metadata(Path(folder))
    assert meta["starting_time"]["nanoseconds_since_epoch"] == start
    assert meta["duration"]["nanoseconds"] == duration
    assert meta["message_count"] == sum(t[2] for t in topics)
    assert [(e["topic_metadata"]["name"], e["topic_metadata"]["type"], e["message_count"])
            for e in meta["topics_with_message_count"]] == topics
    assert (meta["custom_data"] or {}) == custom
