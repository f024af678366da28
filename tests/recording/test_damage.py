"""Damaged bags: `bag check` names the damaged chunks, `bag recover` keeps every intact one,
the dataset leaves damaged chunks out; read back by rosbags, an independent reader."""

from __future__ import annotations

import logging
import struct
from pathlib import Path

import pytest
import yaml
from mcap.reader import make_reader
from rclpy.qos import QoSProfile
from rosbags.highlevel import AnyReader

from audio_vla_core.cli.main import main
from audio_vla_core.data.bagfile import BagFile
from audio_vla_core.recording import types
from audio_vla_core.recording.chunks import walk_file
from audio_vla_core.recording.inspect import check
from audio_vla_core.recording.metadata import qos_dicts
from audio_vla_core.recording.recover import recover
from audio_vla_core.recording.writer import EpisodeWriter, WriterOptions

T0 = 1_800_000_000_000_000_000
STEP = 10_000_000  # 100 Hz
COUNT = 400
QOS = qos_dicts([QoSProfile(depth=10)])


def write(folder: Path, compression: str = "zstd") -> Path:
    """4 s of two string topics in chunks of about 25 messages."""
    store = types.typestore()
    String = store.types["std_msgs/msg/String"]
    options = WriterOptions(compression, chunk_size=1500)
    with EpisodeWriter(folder, {"audio_vla.task": "EAWM"}, options) as writer:
        writer.add_topic("/a", "std_msgs/msg/String", QOS)
        writer.add_topic("/b", "std_msgs/msg/String", QOS)
        for i in range(COUNT):
            topic = "/a" if i % 2 else "/b"
            text = f"message {i} " + "x" * (i % 7) * 5
            writer.write(topic, T0 + i * STEP, store.serialize_cdr(String(data=text),
                                                                    "std_msgs/msg/String"))
    return folder / f"{folder.name}_0.mcap"


def chunk_index(path: Path):
    with path.open("rb") as f:
        return sorted(make_reader(f).get_summary().chunk_indexes,
                      key=lambda c: c.chunk_start_offset)


def patch(path: Path, offset: int, new: bytes) -> None:
    data = bytearray(path.read_bytes())
    data[offset : offset + len(new)] = new
    path.write_bytes(bytes(data))


def flip(path: Path, offset: int) -> None:
    patch(path, offset, bytes([path.read_bytes()[offset] ^ 0x5A]))


def messages_of(folder: Path) -> list[str]:
    with AnyReader([folder], default_typestore=types.typestore()) as reader:
        return [reader.deserialize(raw, c.msgtype).data for c, _, raw in reader.messages()]


def test_an_intact_bag_walks_whole_and_has_crcs(tmp_path):
    path = write(tmp_path / "ep")
    walk = walk_file(path)
    assert walk.intact and len(walk.chunks) == len(chunk_index(path)) > 10
    assert sum(c.messages for c in walk.chunks) == COUNT
    with path.open("rb") as f:
        summary = make_reader(f).get_summary()
    assert summary.chunk_indexes  # and the chunks carry CRCs, so damage is detectable:
    flip(path, chunk_index(path)[3].chunk_start_offset + 120)
    assert [c.number for c in walk_file(path).damaged] == [3]


def test_check_names_the_damaged_chunk_and_reads_the_rest(tmp_path, capsys):
    """Uncompressed, so that only the chunk's CRC can tell."""
    path = write(tmp_path / "ep", compression="none")
    index = chunk_index(path)
    target = index[4]
    flip(path, target.chunk_start_offset + target.chunk_length - 40)
    result = check(tmp_path / "ep")
    assert len(result.damage) == 1
    line = result.damage[0]
    start = (target.message_start_time - T0) / 1e9
    end = (target.message_end_time - T0) / 1e9
    assert f"chunk 4 at byte {target.chunk_start_offset} ({start:.2f}-{end:.2f} s" in line
    assert "is damaged: CRC mismatch" in line
    lost = int(line.split(" s, ")[1].split(" messages")[0])
    assert 10 < lost < 40
    assert sum(t.count for t in result.topics.values()) == COUNT - lost
    assert main(["bag", "check", str(tmp_path / "ep")]) == 1
    assert "is damaged: CRC mismatch" in " ".join(capsys.readouterr().out.split())


@pytest.mark.parametrize("damage", ["zeroed", "length", "end magic", "outside chunks"])
def test_recover_keeps_every_intact_chunk_and_never_says_complete(tmp_path, damage, capsys):
    folder = tmp_path / "ep"
    path = write(folder)
    index = chunk_index(path)
    target = index[5]
    lost_chunks = 1
    if damage == "zeroed":
        patch(path, target.chunk_start_offset + 60, bytes(200))
    elif damage == "length":  # the chunk record's own length: the framing after it is broken
        (length,) = struct.unpack_from("<Q", path.read_bytes(), target.chunk_start_offset + 1)
        patch(path, target.chunk_start_offset + 1, struct.pack("<Q", length + 777))
    elif damage == "end magic":
        patch(path, path.stat().st_size - 8, bytes(8))
        lost_chunks = 0
    else:  # a message index record between chunks 5 and 6
        flip(path, target.chunk_start_offset + target.chunk_length + 12)
        lost_chunks = 0
    found = check(folder)
    assert found.damage, "every damaged bag is reported"
    assert len([d for d in found.damage if ": chunk " in d]) == lost_chunks
    kept = sum(t.count for t in found.topics.values())

    code = main(["bag", "recover", str(folder)])
    out = capsys.readouterr().out
    assert "was complete" not in out and code == (1 if lost_chunks else 0)
    assert (folder / "ep_0.mcap.orig").is_file()
    texts = messages_of(folder)
    assert len(texts) == kept == COUNT - sum(
        c.messages for c in walk_file(folder / "ep_0.mcap.orig").damaged)
    assert texts == sorted(texts, key=lambda t: int(t.split()[1]))
    meta = yaml.safe_load((folder / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["message_count"] == kept
    assert meta["custom_data"]["audio_vla.recovered"] == "true"
    assert not check(folder).damage and walk_file(path).intact
    assert main(["bag", "recover", str(folder)]) == 0  # now whole
    assert "was complete" in capsys.readouterr().out


def test_without_a_summary_the_walk_finds_the_next_chunk_itself(tmp_path):
    """A killed recorder's file (no summary) whose framing is also broken mid-file."""
    path = write(tmp_path / "ep")
    index = chunk_index(path)
    counts = [c.messages for c in walk_file(path).chunks]
    data = bytearray(path.read_bytes()[: index[-1].chunk_start_offset])  # cut before the end
    struct.pack_into("<Q", data, index[2].chunk_start_offset + 1, 2**40)  # absurd length
    path.write_bytes(bytes(data))
    walk = walk_file(path)
    assert not walk.summary
    assert f"bytes {index[2].chunk_start_offset}-{index[3].chunk_start_offset} are " \
        "unreadable (record framing is broken)" in walk.problems
    assert [c.offset for c in walk.chunks] == [c.chunk_start_offset
                                              for c in index[:2] + index[3:-1]]
    result = recover(tmp_path / "ep")
    assert not result.complete
    kept = COUNT - counts[2] - counts[-1]
    assert len(messages_of(tmp_path / "ep")) == result.messages == kept


def test_a_damaged_summary_is_found_by_its_crc_and_its_index_not_trusted(tmp_path):
    folder = tmp_path / "ep"
    path = write(folder)
    data = path.read_bytes()
    summary_start = struct.unpack_from("<Q", data, len(data) - 8 - 20)[0]
    with path.open("rb") as f:  # a chunk index entry's start time: still parses, now wrong
        entry = make_reader(f).get_summary().chunk_indexes[3]
    at = data.index(struct.pack("<QQ", entry.message_start_time, entry.message_end_time),
                    summary_start)
    flip(path, at + 2)
    walk = walk_file(path)
    assert "summary CRC mismatch (its chunk index is not used)" in walk.problems
    assert not walk.damaged and not walk.summary
    assert main(["bag", "recover", str(folder)]) == 0
    assert len(messages_of(folder)) == COUNT


def test_a_second_recover_keeps_the_first_original(tmp_path):
    folder = tmp_path / "ep"
    path = write(folder)
    patch(path, path.stat().st_size - 8, bytes(8))
    original = path.read_bytes()
    recover(folder)
    patch(path, path.stat().st_size - 8, bytes(8))
    recover(folder)
    assert (folder / "ep_0.mcap.orig").read_bytes() == original
    assert (folder / "ep_0.mcap.orig.1").is_file()


def test_the_dataset_leaves_a_damaged_chunk_out_with_one_warning(tmp_path, caplog):
    path = write(tmp_path / "ep")
    flip(path, chunk_index(path)[2].chunk_start_offset + 100)
    with caplog.at_level(logging.WARNING), BagFile([path]) as bag:
        topics = [m.topic for m in bag.scan()]
        assert len(bag.damaged) == 1 and "chunk 2" in bag.damaged[0]
    warnings = [r for r in caplog.records if "is damaged" in r.getMessage()]
    assert len(warnings) == 1 and "its messages are left out" in warnings[0].getMessage()
    assert COUNT - 40 < len(topics) < COUNT


@pytest.mark.parametrize("content, expected", [
    (b"\xff\xfe garbage", "is not UTF-8 text"),
    (b"[1, 2", "is not YAML"),
    (b"- a list", "the document must be a mapping"),
    (b"rosbag2_bagfile_information: 3", "rosbag2_bagfile_information must be a mapping"),
    (b"rosbag2_bagfile_information: {duration: {nanoseconds: x}}",
     "duration.nanoseconds must be an integer, got str"),
    (b"rosbag2_bagfile_information: {duration: {nanoseconds: 1}, starting_time: "
     b"{nanoseconds_since_epoch: 1}, message_count: 1, storage_identifier: mcap, "
     b"topics_with_message_count: [{topic_metadata: {name: /a}}]}",
     "topics_with_message_count[0].topic_metadata.type must be text, got NoneType"),
    (b"[" * 5000, "is not YAML"),
    (b"rosbag2_bagfile_information: {duration: {nanoseconds: 1" + b"0" * 30 + b"}}",
     "duration.nanoseconds must be in 0..2**63-1, got 1000"),
])
def test_bag_info_on_bad_metadata_is_one_line(tmp_path, capsys, content, expected):
    folder = tmp_path / "ep"
    write(folder)
    (folder / "metadata.yaml").write_bytes(content)
    assert main(["bag", "info", str(folder)]) == 2
    err = capsys.readouterr().err
    assert expected in err and len(err.strip().splitlines()) == 1, err


def test_check_on_an_eight_byte_file_reports_it(tmp_path, capsys):
    folder = tmp_path / "ep"
    write(folder)
    (folder / "ep_0.mcap").write_bytes(b"\x89MCAP0\r\n")
    assert main(["bag", "check", str(folder)]) == 1
    out = " ".join(capsys.readouterr().out.split())
    assert "ep_0.mcap has no footer" in out
