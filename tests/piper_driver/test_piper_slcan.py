"""The SLCAN (Lawicel) device: exact bytes on the line, and an unmodified python-can client."""
from __future__ import annotations

import os
import select
import threading

import can
import pytest

from piper_driver.errors import FrameValueError
from piper_driver.sim.link import RawFrame
from piper_driver.sim.slcan import SlcanServer, encode_frame, parse_frame

H = bytes.fromhex


@pytest.mark.parametrize(("frame", "line"), [
    (RawFrame(0x2A5, H("00015F90FFFF5038")), b"t2A5800015F90FFFF5038\r"),
    (RawFrame(0x471, H("0702")), b"t47120702\r"),
    (RawFrame(0x1ABCDEF, H("01"), extended=True), b"T01ABCDEF101\r"),
    (RawFrame(0x123, bytes(2), remote=True), b"r1232\r"),
    (RawFrame(0x7FF, b""), b"t7FF0\r"),
])
def test_frame_lines_are_byte_exact_and_parse_back(frame: RawFrame, line: bytes) -> None:
    assert encode_frame(frame) == line
    assert parse_frame(line[:-1]) == frame


def test_timestamps_are_appended_as_four_hex_digits() -> None:
    assert encode_frame(RawFrame(0x2A1, H("01")), timestamp_ms=61_000) == b"t2A1101" b"03E8\r"


@pytest.mark.parametrize(("line", "match"), [
    (b"t2A", "truncated"),
    (b"T1ABCDEF", "truncated"),
    (b"tXYZ8", r"bad id b'XYZ' \(want 3 hex digits\)"),
    (b"t-1F0", r"bad id b'-1F'"),  # int(x, 16) would read -31
    (b"t+1F0", r"bad id b'\+1F'"),
    (b"t1_20", r"bad id b'1_2'"),  # int(x, 16) would read 0x12
    (b"t 120", r"bad id b' 12'"),
    (b"T-0000001" b"0", r"bad id b'-0000001' \(want 8 hex digits\)"),
    (b"t12\xd9\xa3", r"bad id"),
    (b"t2A59" + b"00" * 9, r"bad length b'9' \(want a digit 0-8\)"),
    (b"t2A5-", r"bad length b'-'"),
    (b"t1232  12", r"bad data \(not hex digits\)"),  # bytes.fromhex would skip the spaces
    (b"t1232\t012", "bad data"),
    (b"t12320x12", "bad data"),
    (b"t2A52001", "2 data bytes announced, 1.5 given"),
    (b"t2A5100" b"03E8", "1 data bytes announced, 3 given"),  # a device's timestamp
    (b"t80000", r"id 0x800 out of range for a 11-bit frame"),
    (b"T200000000", r"id 0x20000000 out of range for a 29-bit frame"),
    (b"r1232" b"00", "remote frame with data"),
    (b"x1", "not a frame command"),
    (b"", "not a frame command"),
])
def test_malformed_lines_are_frame_value_errors(line: bytes, match: str) -> None:
    with pytest.raises(FrameValueError, match=match):
        parse_frame(line)


def test_hex_digits_may_be_lower_case() -> None:
    assert parse_frame(b"t2a52abff") == RawFrame(0x2A5, H("ABFF"))


@pytest.mark.parametrize("frame", [
    RawFrame(0x800, b""), RawFrame(0x20000000, b"", extended=True), RawFrame(-1, b""),
    RawFrame(0x123, bytes(9)),
])
def test_frames_slcan_cannot_carry_are_refused_by_the_encoder(frame: RawFrame) -> None:
    with pytest.raises(FrameValueError, match="SLCAN cannot carry"):
        encode_frame(frame)


class RawClient:
    """The client end opened with plain os calls, to see exactly what the device sends."""

    def __init__(self, path: str) -> None:
        self.fd = os.open(path, os.O_RDWR | os.O_NOCTTY)

    def ask(self, command: bytes, expect: int = 1) -> bytes:
        os.write(self.fd, command)
        return self.read(expect)

    def read(self, lines: int = 1, timeout: float = 2.0) -> bytes:
        out = b""
        while out.count(b"\r") + out.count(b"\a") < lines:
            if not select.select([self.fd], [], [], timeout)[0]:
                break
            out += os.read(self.fd, 4096)
        return out

    def close(self) -> None:
        os.close(self.fd)


@pytest.fixture
def server(tmp_path):
    with SlcanServer(tmp_path / "piper") as srv:
        yield srv


def pump(server: SlcanServer) -> RawFrame | None:
    """The simulator's receive step: read and answer whatever the client wrote."""
    return server.recv(0.5)


def test_device_speaks_lawicel(server: SlcanServer) -> None:
    client = RawClient(str(server.path))
    try:
        os.write(client.fd, b"V\r")
        pump(server)
        assert client.read() == b"V1013\r"
        os.write(client.fd, b"t15580000000000000000\r")  # channel still closed: refused
        pump(server)
        assert client.read() == b"\a"
        for command, reply in ((b"S8\r", b"\r"), (b"O\r", b"\r"), (b"S6\r", b"\a"),
                               (b"Q\r", b"\a"), (b"F\r", b"F00\r")):
            os.write(client.fd, command)
            pump(server)
            assert client.read() == reply, command
        assert server.bitrate == 1_000_000 and server.channel_open
        os.write(client.fd, b"t155800015F90FFFF5038\r")
        assert pump(server) == RawFrame(0x155, H("00015F90FFFF5038"))
        assert client.read() == b"z\r"
        server.send(RawFrame(0x2A8, H("00004E20FF38C000")))
        assert client.read() == b"t2A8800004E20FF38C000\r"
        os.write(client.fd, b"C\r")
        pump(server)
        assert client.read() == b"\r"
        server.send(RawFrame(0x2A8, bytes(8)))  # closed: nothing goes out
        assert client.read(timeout=0.2) == b""
        assert server.counters["bad_command"] == 2 and server.counters["frame_while_closed"] == 1
    finally:
        client.close()


def test_an_unmodified_python_can_client_talks_to_the_device(server: SlcanServer) -> None:
    bus = can.Bus(interface="slcan", channel=str(server.path), bitrate=1_000_000,
                  sleep_after_open=0)
    try:
        bus.send(can.Message(arbitration_id=0x471, data=H("0702000000000000"),
                             is_extended_id=False))
        received = None
        for _ in range(10):  # the client's S8 / O commands come first
            received = pump(server)
            if received is not None:
                break
        assert received == RawFrame(0x471, H("0702000000000000"))
        assert server.bitrate == 1_000_000 and server.channel_open
        server.send(RawFrame(0x2A5, H("00015F90FFFF5038")))
        msg = bus.recv(2.0)
        while msg is not None and msg.arbitration_id != 0x2A5:
            msg = bus.recv(2.0)
        assert msg is not None and bytes(msg.data) == H("00015F90FFFF5038")
        assert not msg.is_extended_id
    finally:
        bus.shutdown()
    pump(server)
    assert not server.channel_open  # shutdown sent C


def test_symlink_is_replaced_atomically_and_removed_on_close(tmp_path) -> None:
    path = tmp_path / "piper"
    path.symlink_to("/nonexistent-stale-device")
    server = SlcanServer(path)
    assert os.readlink(path) == server.device
    server.close()
    server.close()
    assert not path.exists() and not path.is_symlink()


def test_refuses_to_replace_a_regular_file(tmp_path) -> None:
    path = tmp_path / "piper"
    path.write_text("not a device")
    with pytest.raises(FileExistsError, match="exists and is not a symlink"):
        SlcanServer(path)


def test_frames_flow_again_after_a_client_stalls_and_the_queue_overflows(
        server: SlcanServer) -> None:
    client = RawClient(str(server.path))
    try:
        os.write(client.fd, b"O\r")
        pump(server)
        assert client.read() == b"\r"
        stale = RawFrame(0x2A1, bytes(8))
        for _ in range(20_000):  # ~460 kB while nobody reads: the pty and the queue fill up
            server.send(stale)
        dropped = server.counters["tx_dropped"]
        assert dropped > 0
        received = b""
        for n in range(2_000):  # the client reads again while the arm keeps reporting
            server.send(RawFrame(0x2A2, n.to_bytes(8, "big")))
            while select.select([client.fd], [], [], 0)[0]:
                received += os.read(client.fd, 65536)
        lines = received.split(b"\r")[:-1]
        fresh = [line for line in lines if line.startswith(b"t2A2")]
        assert fresh[-1] == encode_frame(RawFrame(0x2A2, (1999).to_bytes(8, "big")))[:-1]
        assert server.counters["tx_dropped"] - dropped < 2_000  # most new frames got through
    finally:
        client.close()


def test_reopening_the_channel_while_feedback_is_written_is_safe(server: SlcanServer) -> None:
    client = RawClient(str(server.path))
    stop = threading.Event()
    errors: list[BaseException] = []

    def feedback() -> None:
        try:
            while not stop.is_set():
                server.send(RawFrame(0x2A5, bytes(8)))
        except BaseException as e:  # noqa: BLE001 - the test reports whatever the thread hit
            errors.append(e)

    thread = threading.Thread(target=feedback)
    thread.start()
    try:
        for _ in range(300):  # a client re-opening the channel, as python-can does on connect
            os.write(client.fd, b"O\r")
            pump(server)
            while select.select([client.fd], [], [], 0)[0]:
                os.read(client.fd, 65536)
    finally:
        stop.set()
        thread.join()
        client.close()
    assert not errors


def test_bad_lines_are_refused_and_counted_and_the_next_frame_gets_through(
        server: SlcanServer) -> None:
    client = RawClient(str(server.path))
    try:
        for command, reply in ((b"O\r", b"\r"), (b"t-1F0\r", b"\a"), (b"t1232  12\r", b"\a"),
                               (b"t1_20\r", b"\a"), (b"s12 4\r", b"\a"), (b"M\r", b"\a"),
                               (b"A" * 100, b"\a")):  # no CR: refused once it cannot be a line
            os.write(client.fd, command)
            pump(server)
            assert client.read() == reply, command
        os.write(client.fd, b"\rt1230\r")
        assert pump(server) == RawFrame(0x123, b"")
        assert client.read() == b"z\r"  # the empty command before it has no reply
        assert server.counters == {"bad_frame": 3, "bad_command": 2, "overlong": 1}
    finally:
        client.close()
