"""A mission's log holds the simulator's truth up to the flight's last instant.

The truth reaches the autonomy's recorder over Zenoh, behind the MAVLink telemetry the flight
runs on; `await_truth` is what keeps `fly_once` from closing the log before it caught up.
Real Zenoh sessions on loopback, a real recorder, real MCAP files.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from autonomy.mission import await_truth
from bridge.recorder import Recorder, RecordingInfo
from bridge.scenario import default_scenario, scenario_to_dict
from bridge.schemas import SimTruth, VehicleTruth
from bridge.schemas.registry import TRUTH
from bridge.zenoh import SessionConfig, TypedPublisher, open_session
from scenarios.analyze import analyze_file
from scenarios.flight_log import load_flight

HUB = "tcp/127.0.0.1:17467"
VEHICLE = "v7"
SCENARIO = default_scenario()


@pytest.fixture
def link() -> Iterator[tuple]:
    """(simulator session publishing truth, autonomy session recording it)."""
    hub = open_session(SessionConfig(listen=(HUB,)))
    autonomy = open_session(SessionConfig(connect=(HUB,)))
    try:
        yield hub, autonomy
    finally:
        autonomy.close()
        hub.close()


def _truth(t: float, speed: float = 4.0) -> SimTruth:
    start = SCENARIO.vehicle.start
    return SimTruth(
        t, VehicleTruth((start[0] + speed * t, start[1]), (speed, 0.0), 0.0), [], [], []
    )


def _recording(path: Path, session) -> tuple[Recorder, TypedPublisher]:
    recorder = Recorder.to_file(path, RecordingInfo(vehicle=VEHICLE), visuals=False)
    recorder.record_scenario(scenario_to_dict(SCENARIO))
    recorder.attach_zenoh(session[1])
    publisher: TypedPublisher[SimTruth] = TypedPublisher(session[0], VEHICLE, TRUTH)
    deadline = time.monotonic() + 10.0
    while not publisher.matched() and time.monotonic() < deadline:
        time.sleep(0.01)
    assert publisher.matched()
    return recorder, publisher


def test_the_log_waits_for_the_truth_of_the_last_instant(link, tmp_path: Path) -> None:
    """The flight ended at t = 3 s by its telemetry; the simulator's truth of the last second
    is still on its way (a loaded machine), and lands in this log, not in the next one's."""
    path = tmp_path / "flight.mcap"
    recorder, publisher = _recording(path, link)
    stamps = np.round(np.arange(1, 31) * 0.1, 6)
    for t in stamps[:20]:
        publisher.put(_truth(float(t)))

    def late() -> None:
        time.sleep(0.5)
        for t in stamps[20:]:
            publisher.put(_truth(float(t)))

    thread = threading.Thread(target=late)
    thread.start()
    try:
        assert await_truth(recorder, VEHICLE, until=3.0, timeout=30.0)
    finally:
        thread.join()
    recorder.close()
    publisher.close()
    log = load_flight(path)
    np.testing.assert_allclose(log.t, stamps)
    # scored over the whole flight: 2.9 s at 4 m/s from the first sample
    assert analyze_file(path).path_length_m == pytest.approx(4.0 * 2.9)


def test_truth_that_never_comes_gives_up_after_the_timeout(link, tmp_path: Path) -> None:
    recorder, publisher = _recording(tmp_path / "short.mcap", link)
    publisher.put(_truth(0.1))
    deadline = time.monotonic() + 10.0
    while recorder.newest_truth() is None and time.monotonic() < deadline:
        time.sleep(0.01)
    began = time.monotonic()
    assert not await_truth(recorder, VEHICLE, until=3.0, timeout=0.3)
    assert time.monotonic() - began >= 0.3
    recorder.close()
    publisher.close()


def test_a_log_without_any_truth_does_not_wait(tmp_path: Path) -> None:
    """A vehicle no swerve simulator flies publishes no truth: nothing to wait for."""
    recorder = Recorder.to_file(tmp_path / "none.mcap", RecordingInfo(vehicle=VEHICLE))
    began = time.monotonic()
    assert await_truth(recorder, VEHICLE, until=3.0, timeout=20.0)
    assert time.monotonic() - began < 10.0
    recorder.close()


def test_truth_not_yet_written_is_waited_for(link, tmp_path: Path) -> None:
    """The first truth published but not yet written when the flight ends (the recorder's
    thread is behind) is "none yet", not "none": the wait holds until it is in."""
    path = tmp_path / "behind.mcap"
    recorder, publisher = _recording(path, link)
    checked = threading.Event()

    def late() -> None:
        checked.wait(30.0)  # publish only once "none yet" was seen, however slow the machine
        time.sleep(0.5)
        for t in np.round(np.arange(1, 31) * 0.1, 6):
            publisher.put(_truth(float(t)))

    thread = threading.Thread(target=late)
    thread.start()
    try:
        assert recorder.newest_truth() is None
        checked.set()
        assert await_truth(recorder, VEHICLE, until=3.0, timeout=30.0)
        assert recorder.newest_truth() is not None
    finally:
        thread.join()
    recorder.close()
    publisher.close()
