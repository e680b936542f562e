"""A flight worker: one long-lived `swerve sitl --lockstep` + `swerve fly --serve` pair.

Per trial the worker resets the simulator to the trial's scenario (the ROS 2 service
`/swerve/sim/reset` in the vehicle's namespace), asks the autonomy to fly it with the trial's
planner and gaze and to record it (`/swerve/autonomy/mission`, its end on
`/swerve/autonomy/result`), then reads the outcome back from the MCAP log alone, as `swerve
analyze` does. Nothing about the flight comes from in-process state.
"""

from __future__ import annotations

import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import yaml

from autonomy.mission import Mission
from autonomy.mission_client import MissionClient
from bridge.errors import SwerveError
from bridge.scenario import Scenario, default_scenario, scenario_to_dict
from bridge.zenoh import SessionConfig, default_endpoint, open_session, vehicle_name
from scenarios.analyze import analyze_file
from scenarios.demo import vehicle_params
from scenarios.runner.lifetime import die_with_parent
from scenarios.runner.plan import FlightTask
from scenarios.runner.store import FlightRow
from sitl.perception_pub import ResetClient

# Wall seconds a lockstepped SITL waits for the autonomy before it runs free. Between the
# per-trial reset and the first setpoint the autonomy sets up the flight (imports, solver
# set-up, link); if the SITL ran free in that gap the flight would depend on machine load.
LOCKSTEP_TIMEOUT_S = 30.0
START_TIMEOUT_S = 90.0  # first start compiles the physics kernels on a cold cache
WALL_PER_SIM_SECOND = 1.0  # lockstep flights run far faster than real time; free-run is 1x
STOP_GRACE_S = 5.0
PORTS_TIMEOUT_S = 20.0
RETRIES = 1
ERRORS_LOG = "errors.log"  # in the batch directory: one line per failed try, with its reason


def _swerve(*args: str) -> list[str]:
    return [sys.executable, "-m", "scenarios.cli", *args]


def _fmt(point: tuple[float, float]) -> str:
    return f"{point[0]:g},{point[1]:g}"


def _row(
    task: FlightTask, outcome: str, time_s: float, path_m: float, clearance_m: float
) -> FlightRow:
    """A `flights.csv` row: the trial's own columns plus what the flight gave."""
    t = task.trial
    return FlightRow(
        t.map_id, t.trial, t.planner, t.gaze, _fmt(t.start), _fmt(t.goal), t.max_speed,
        outcome, time_s, path_m, clearance_m, task.log,
        task.obstacle_seed, _fmt(task.obstacle_start),
    )  # fmt: skip


def error_row(task: FlightTask) -> FlightRow:
    """The row of a flight that could not be flown; the reason is in DIR/errors.log."""
    nan = float("nan")
    return _row(task, "error", nan, nan, nan)


class FlightWorker:
    """Owns one sitl + fly pair on SITL instance `instance` (its ports and Zenoh hub)."""

    def __init__(self, instance: int, directory: Path, scenario: Scenario | None = None) -> None:
        self.instance = instance
        self.directory = Path(directory)
        self.vehicle = vehicle_name(instance)
        self.endpoint = default_endpoint(instance)
        self._scenario = scenario
        self._procs: list[subprocess.Popen] = []
        self._logs: list = []
        self._session = None
        self._reset: ResetClient | None = None
        self._missions: MissionClient | None = None
        self._work = self.directory / "work" / f"i{instance}"

    def __enter__(self) -> FlightWorker:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- lifetime -------------------------------------------------------------------------
    def start(self) -> None:
        self._work.mkdir(parents=True, exist_ok=True)
        self._wait_ports_free()
        scenario = self._scenario or default_scenario()
        path = self._work / "scenario.yaml"
        path.write_text(yaml.safe_dump(scenario_to_dict(scenario), sort_keys=False))
        instance = str(self.instance)
        fly_log = (self._work / "fly.log").open("a")
        sitl_log = (self._work / "sitl.log").open("a")
        self._logs = [fly_log, sitl_log]
        fly = _swerve(
            "fly", "--serve", "--instance", instance, "--zenoh", self.endpoint,
            "--connect", f"udpin://127.0.0.1:{14540 + self.instance}", "--timeout", "60",
            "--log-dir", str(self.directory.resolve()),
        )  # fmt: skip
        sitl = _swerve(
            "sitl", str(path), "--lockstep", "--lockstep-timeout", str(LOCKSTEP_TIMEOUT_S),
            "--instance", instance, "--zenoh", self.endpoint,
            "--gcs-port", str(24550 + self.instance), *vehicle_params(scenario),
            "--param", "SWV_EST_EKF2=0",  # the datasets fly the truth, as the paper's flights
        )  # fmt: skip
        self._procs = [
            subprocess.Popen(
                sitl, stdout=sitl_log, stderr=subprocess.STDOUT, preexec_fn=_die_with_worker
            ),
            subprocess.Popen(
                fly, stdout=fly_log, stderr=subprocess.STDOUT, preexec_fn=_die_with_worker
            ),
        ]
        self._session = open_session(SessionConfig(connect=(self.endpoint,)))
        self._reset = ResetClient(self._session, self.vehicle)
        self._missions = MissionClient(self._session, self.vehicle)
        self._wait_ready()

    def _wait_ports_free(self) -> None:
        """A pair from a killed batch may still be shutting down on this instance's ports."""
        udp = [14540 + self.instance, 14580 + self.instance]
        tcp = [int(self.endpoint.rsplit(":", 1)[1])]
        deadline = time.monotonic() + PORTS_TIMEOUT_S
        while not all(_port_free(p, socket.SOCK_DGRAM) for p in udp) or not all(
            _port_free(p, socket.SOCK_STREAM) for p in tcp
        ):
            if time.monotonic() > deadline:
                raise SwerveError(
                    f"run: worker {self.instance}: ports {udp + tcp} stay in use; "
                    "is another swerve using this instance? (--first-instance)"
                )
            time.sleep(0.2)

    def _wait_ready(self) -> None:
        """Up when the SITL answers a reset and the mission service's `SS` token shows."""
        deadline = time.monotonic() + START_TIMEOUT_S
        scenario = self._scenario or default_scenario()
        while time.monotonic() < deadline:
            for proc in self._procs:
                if proc.poll() is not None:
                    raise SwerveError(
                        f"run: worker {self.instance}: {proc.args[3]} exited with "
                        f"{proc.returncode} (see {self._work})"
                    )
            if self._missions.alive():
                try:
                    self._reset.reset(scenario, timeout=1.0)
                    return
                except SwerveError:
                    pass
            time.sleep(0.2)
        raise SwerveError(f"run: worker {self.instance}: not ready in {START_TIMEOUT_S:g} s")

    def restart(self) -> None:
        self.close()
        self.start()

    def _pair_running(self) -> bool:
        return bool(self._procs) and all(proc.poll() is None for proc in self._procs)

    def close(self) -> None:
        for proc in reversed(self._procs):
            if proc.poll() is None:
                proc.terminate()
        for proc in self._procs:
            try:
                proc.wait(STOP_GRACE_S)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        self._procs = []
        for handle in self._logs:
            handle.close()
        self._logs = []
        for client in (self._reset, self._missions):
            if client is not None:
                client.close()
        self._reset = self._missions = None
        if self._session is not None:
            self._session.close()
            self._session = None

    # -- flights --------------------------------------------------------------------------
    def fly(self, task: FlightTask) -> FlightRow:
        log = self.directory / task.log
        log.parent.mkdir(parents=True, exist_ok=True)
        log.unlink(missing_ok=True)
        self._reset.reset(task.scenario)
        mission = Mission(
            scenario=task.scenario,
            planner=task.trial.planner,
            gaze=task.trial.gaze,
            record=task.log,  # relative to the batch directory, the server's --log-dir
        )
        budget = 60.0 + WALL_PER_SIM_SECOND * task.scenario.run.timeout
        result = self._missions.fly(mission, timeout=budget, alive=self._pair_running)
        if result.get("outcome") == "error":
            raise SwerveError(f"the autonomy could not fly it: {result.get('reason')}")
        return row_from_log(task, log)

    def run(self, task: FlightTask) -> FlightRow:
        """Fly `task` on a fresh pair if the first try fails; then an `error` row.

        A flight that never got off the ground (a process that died, a link that did not
        come up) says nothing about the map, so it is tried once more before it counts.
        """
        for attempt in range(1 + RETRIES):
            try:
                return self.fly(task)
            except Exception as exc:  # one bad flight must not end the batch
                self._note(task, attempt, exc)
                self.restart()
        return error_row(task)

    def _note(self, task: FlightTask, attempt: int, exc: Exception) -> None:
        message = (
            f"run: worker {self.instance}: map {task.trial.map_id} trial {task.trial.trial} "
            f"(try {attempt + 1}): {type(exc).__name__}: {exc}"
        )
        print(message, file=sys.stderr, flush=True)
        with (self.directory / ERRORS_LOG).open("a") as handle:
            handle.write(message + "\n")


def _die_with_worker() -> None:
    # SIGKILL, not SIGTERM: a pair left behind by a dead worker would answer the next
    # batch's missions on the same Zenoh hub, and nothing is in the air worth landing.
    die_with_parent(signal.SIGKILL)


def _port_free(port: int, kind: int) -> bool:
    with socket.socket(socket.AF_INET, kind) as probe:
        if kind == socket.SOCK_STREAM:  # connections in TIME_WAIT do not block a listener
            probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            probe.bind(("127.0.0.1", port))
        except OSError:
            return False
    return True


def row_from_log(task: FlightTask, log: Path) -> FlightRow:
    """The `flights.csv` row of one flight, recomputed from its MCAP log."""
    report = analyze_file(log)
    return _row(task, report.outcome, report.time_s, report.path_length_m, report.min_clearance_m)
