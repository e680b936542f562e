"""`swerve analyze --recover` on complete, truncated and corrupted logs from the recorder."""

from __future__ import annotations

import json
import random
import struct
from pathlib import Path

import pytest
from mcap.reader import make_reader
from synthetic_flight import FlightScript, fly

from bridge.errors import SwerveError
from bridge.recorder import Recorder, RecordingInfo
from bridge.recover import MAGIC, recover
from bridge.scenario import parse_scenario, scenario_to_dict
from scenarios.analyze import analyze_file
from scenarios.cli import main

SCENARIO = parse_scenario(
    {
        "name": "recover",
        "seed": 4,
        "map": {"size": [30.0, 30.0]},
        "obstacles": {"items": [{"position": [14.0, 9.0], "velocity": [0.0, 0.0]}]},
        "vehicle": {"start": [4.0, 4.0], "goal": [26.0, 26.0]},
        "run": {"timeout": 30.0},
    }
)
CHUNK = 32 * 1024  # small chunks: a few seconds of flight spans dozens of them


@pytest.fixture(scope="module")
def log(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("recover") / "flight.mcap"
    info = RecordingInfo(seed=SCENARIO.seed, planner="scripted", gaze="lookgoal")
    with Recorder.to_file(path, info, chunk_size=CHUNK) as recorder:
        recorder.record_scenario(scenario_to_dict(SCENARIO))
        fly(SCENARIO, recorder.record, recorder.record_mavlink, FlightScript(speed=4.0))
        recorder.record_result({"outcome": "success"})
    return path


def messages(path: Path) -> list[tuple[str, int, bytes]]:
    with open(path, "rb") as f:
        return [(c.topic, m.log_time, m.data) for _s, c, m in make_reader(f).iter_messages()]


def chunk_offsets(data: bytes) -> list[tuple[int, int]]:
    """(start, end) of every chunk record of the data section."""
    out, pos = [], len(MAGIC)
    while data[pos] != 0x0F:  # DATA_END
        end = pos + 9 + struct.unpack_from("<Q", data, pos + 1)[0]
        if data[pos] == 0x06:
            out.append((pos, end))
        pos = end
    return out


def only_the_log_in(directory: Path, *names: str) -> None:
    assert sorted(p.name for p in directory.iterdir()) == sorted(names)


def test_complete_log_is_copied_whole_and_analyze_accepts_it(log: Path, tmp_path: Path) -> None:
    target = tmp_path / "copy.mcap"
    result = recover(log, target)
    assert result.complete and result.corrupt_chunks == 0 and result.lost_bytes == 0
    assert messages(target) == messages(log)  # every message once, in order
    with open(target, "rb") as f:
        summary = make_reader(f).get_summary()
    topics = [c.topic for c in summary.channels.values()]
    assert len(topics) == len(set(topics))  # each channel once
    recovered, original = (json.loads(analyze_file(p).to_json()) for p in (target, log))
    assert recovered.pop("file") == str(target) and original.pop("file") == str(log)
    assert recovered == original


def test_analyze_recover_on_a_complete_log(log: Path, tmp_path: Path, capsys) -> None:
    source = tmp_path / "flight.mcap"
    source.write_bytes(log.read_bytes())
    assert main(["analyze", str(source), "--recover", "--json"]) == 0
    captured = capsys.readouterr()
    assert "was complete" in captured.err
    assert json.loads(captured.out)["outcome"] == "success"


@pytest.mark.parametrize("fraction", [0.3, 0.55, 0.8, 0.97])
def test_truncated_log_keeps_the_complete_chunks(log: Path, tmp_path: Path, fraction) -> None:
    data = log.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: int(len(data) * fraction)])
    whole = [(s, e) for s, e in chunk_offsets(data) if e <= int(len(data) * fraction)]
    result = recover(cut, tmp_path / "fixed.mcap")
    assert not result.complete and result.corrupt_chunks == 0
    got = messages(tmp_path / "fixed.mcap")
    original = messages(log)
    assert got == original[: len(got)]  # a prefix: nothing invented, nothing reordered
    # every whole chunk before the cut is in (a chunk holds at least one message)
    assert len(got) >= len(whole)
    assert analyze_file(tmp_path / "fixed.mcap").outcome in ("success", "timeout")


def test_a_corrupt_chunk_is_skipped_and_counted(log: Path, tmp_path: Path, capsys) -> None:
    data = bytearray(log.read_bytes())
    chunks = chunk_offsets(bytes(data))
    start, end = chunks[len(chunks) // 2]
    data[(start + end) // 2] ^= 0x10  # one flipped bit in the compressed data
    bad = tmp_path / "flipped.mcap"
    bad.write_bytes(bytes(data))
    assert main(["analyze", str(bad)]) == 2  # as it is: one line that points at --recover
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "corrupt MCAP file" in err and "--recover" in err
    assert main(["analyze", str(bad), "--recover", "--json"]) == 0
    captured = capsys.readouterr()
    assert "1 corrupt chunks skipped" in captured.err and "Traceback" not in captured.err
    got, original = messages(tmp_path / "flipped.recovered.mcap"), messages(log)
    assert 0 < len(original) - len(got) < len(original) // 4
    assert set(got) < set(original)
    # what follows the corrupt chunk is kept, up to the very last message
    assert got[-1] == original[-1]


def test_a_flipped_chunk_length_loses_only_that_chunk(log: Path, tmp_path: Path) -> None:
    data = bytearray(log.read_bytes())
    chunks = chunk_offsets(bytes(data))
    start, _end = chunks[2]
    data[start + 6] ^= 0x40  # the length now runs far past the end of the file
    bad = tmp_path / "length.mcap"
    bad.write_bytes(bytes(data))
    result = recover(bad, tmp_path / "fixed.mcap")
    assert not result.complete
    got, original = messages(tmp_path / "fixed.mcap"), messages(log)
    assert set(got) < set(original) and got[-1] == original[-1]
    assert len(original) - len(got) < len(original) // 4


def test_a_message_index_flipped_into_a_message_invents_nothing(log: Path, tmp_path: Path) -> None:
    """0x07 (MessageIndex) ^ 0x02 is 0x05 (Message): the index after a chunk then parses as
    a message of a real channel at a real time with garbage for data, and no CRC covers it."""
    data = bytearray(log.read_bytes())
    _start, end = chunk_offsets(bytes(data))[3]
    assert data[end] == 0x07  # the chunk's first MessageIndex record
    data[end] ^= 0x02
    bad = tmp_path / "index.mcap"
    bad.write_bytes(bytes(data))
    recover(bad, tmp_path / "fixed.mcap")
    assert messages(tmp_path / "fixed.mcap") == messages(log)


def test_random_bit_flips_never_crash_and_never_invent(log: Path, tmp_path: Path) -> None:
    data = log.read_bytes()
    original = set(messages(log))
    rng = random.Random(7)
    outcomes = {"recovered": 0, "refused": 0}
    for trial in range(40):
        bad = bytearray(data)
        for _ in range(rng.randint(1, 6)):
            bad[rng.randrange(len(bad))] ^= 1 << rng.randrange(8)
        directory = tmp_path / f"t{trial}"
        directory.mkdir()
        source = directory / "flight.mcap"
        source.write_bytes(bytes(bad))
        target = directory / "flight.recovered.mcap"
        try:
            recover(source, target)
        except SwerveError as exc:
            assert "\n" not in str(exc)
            only_the_log_in(directory, "flight.mcap")
            outcomes["refused"] += 1
            continue
        only_the_log_in(directory, "flight.mcap", "flight.recovered.mcap")
        assert set(messages(target)) <= original
        outcomes["recovered"] += 1
    assert outcomes["recovered"] >= 30  # a flipped bit costs a chunk, not the log


@pytest.mark.parametrize(
    "content",
    [b"", b"hello, not mcap at all", MAGIC, MAGIC + b"\x01" + b"\xff" * 40],
    ids=["empty", "text", "magic-only", "garbage-header"],
)
def test_nothing_recoverable_leaves_nothing_behind(tmp_path: Path, content: bytes, capsys) -> None:
    source = tmp_path / "flight.mcap"
    source.write_bytes(content)
    assert main(["analyze", str(source), "--recover"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(source) in err and "Traceback" not in err
    only_the_log_in(tmp_path, "flight.mcap")


def test_a_failed_recovery_keeps_an_earlier_one(log: Path, tmp_path: Path) -> None:
    target = tmp_path / "flight.recovered.mcap"
    recover(log, target)
    before = target.read_bytes()
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(MAGIC + bytes(100))
    with pytest.raises(SwerveError, match="nothing recoverable"):
        recover(junk, target)
    assert target.read_bytes() == before
    only_the_log_in(tmp_path, "flight.recovered.mcap", "junk.mcap")
