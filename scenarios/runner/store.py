"""The store of record of a batch: one SQLite database in the output directory.

Every finished flight is one transaction, so a killed runner loses at most the flights that
were in the air, and `--resume` knows exactly which trials are done. `flights.csv` is an
export of the database, written to a temporary file and renamed, so it is never half-written.
"""

from __future__ import annotations

import csv
import json
import os
import sqlite3
from collections.abc import Iterable
from dataclasses import astuple, dataclass, fields
from pathlib import Path

from bridge.errors import SwerveError

DB_NAME = "flights.sqlite"
CSV_NAME = "flights.csv"

OUTCOMES = ("success", "static_collision", "dynamic_collision", "deadlock", "timeout", "error")


@dataclass(frozen=True)
class FlightRow:
    """One row of `flights.csv`, with the columns DESIGN.md fixes."""

    map_id: int
    trial: int
    planner: str
    gaze: str
    start: str  # "x,y" in the map frame
    goal: str
    max_speed: float
    outcome: str
    time_s: float
    path_length_m: float
    min_clearance_m: float
    log: str  # the MCAP path, relative to the batch directory
    # The draw that reproduces the flown obstacles: the scenario seed and the vehicle start
    # the obstacles were kept clear of ("x,y"); see `scenarios.datasets.obstacle_origin`.
    obstacle_seed: int = -1  # -1: not recorded (a store written before these columns)
    obstacle_start: str = ""

    def key(self) -> tuple[int, int, str, str]:
        return (self.map_id, self.trial, self.planner, self.gaze)


COLUMNS = tuple(f.name for f in fields(FlightRow))
_ADDED_COLUMNS = (("obstacle_seed", "INTEGER", "-1"), ("obstacle_start", "TEXT", "''"))
_OPTIONAL = {name for name, _, _ in _ADDED_COLUMNS}


class FlightStore:
    """SQLite-backed set of finished flights, keyed by (map_id, trial, planner, gaze)."""

    def __init__(self, directory: str | Path) -> None:
        self.directory = Path(directory)
        self.directory.mkdir(parents=True, exist_ok=True)
        self.path = self.directory / DB_NAME
        try:
            self._db = sqlite3.connect(self.path, isolation_level=None, timeout=30.0)
            self._db.execute("PRAGMA journal_mode=WAL")
            self._db.execute("PRAGMA synchronous=NORMAL")
        except sqlite3.Error as exc:
            raise SwerveError(f"{self.path}: cannot open the results database: {exc}") from None
        self._db.execute(
            "CREATE TABLE IF NOT EXISTS flights ("
            "map_id INTEGER, trial INTEGER, planner TEXT, gaze TEXT, start TEXT, goal TEXT, "
            "max_speed REAL, outcome TEXT, time_s REAL, path_length_m REAL, "
            "min_clearance_m REAL, log TEXT, obstacle_seed INTEGER, obstacle_start TEXT, "
            "PRIMARY KEY (map_id, trial, planner, gaze))"
        )
        self._db.execute("CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT)")
        self._add_missing_columns()

    def _add_missing_columns(self) -> None:
        """A store written before the obstacle columns gets them, empty, on open."""
        have = {row[1] for row in self._db.execute("PRAGMA table_info(flights)")}
        for name, kind, default in _ADDED_COLUMNS:
            if name not in have:
                self._db.execute(f"ALTER TABLE flights ADD COLUMN {name} {kind} DEFAULT {default}")

    def close(self) -> None:
        self._db.close()

    def __enter__(self) -> FlightStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def bind_dataset(self, fingerprint: dict) -> None:
        """Record which dataset this directory holds; refuse to mix two in one store."""
        text = json.dumps(fingerprint, sort_keys=True)
        row = self._db.execute("SELECT value FROM meta WHERE key = 'dataset'").fetchone()
        if row is None:
            self._db.execute("INSERT INTO meta VALUES ('dataset', ?)", (text,))
        elif row[0] != text:
            raise SwerveError(
                f"{self.directory}: holds results of a different dataset or settings; "
                "use a new --out directory"
            )

    def done_keys(self) -> set[tuple[int, int, str, str]]:
        rows = self._db.execute("SELECT map_id, trial, planner, gaze FROM flights")
        return {tuple(r) for r in rows}

    def add(self, row: FlightRow) -> None:
        """Commit one finished flight (atomically; a repeat of a done trial is ignored)."""
        if row.outcome not in OUTCOMES:
            raise ValueError(f"unknown outcome {row.outcome!r}")
        self._db.execute(
            f"INSERT OR IGNORE INTO flights VALUES ({', '.join('?' * len(COLUMNS))})",
            astuple(row),
        )

    def rows(self) -> list[FlightRow]:
        cursor = self._db.execute(
            f"SELECT {', '.join(COLUMNS)} FROM flights ORDER BY map_id, trial, planner, gaze"
        )
        return [FlightRow(*r) for r in cursor]

    def export_csv(self, path: str | Path | None = None) -> Path:
        target = Path(path) if path is not None else self.directory / CSV_NAME
        write_csv_atomic(target, self.rows())
        return target


def write_csv_atomic(target: Path, rows: Iterable[FlightRow]) -> None:
    tmp = target.with_suffix(target.suffix + ".tmp")
    with tmp.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(COLUMNS)
        for row in rows:
            writer.writerow(astuple(row))
        handle.flush()
        os.fsync(handle.fileno())
    os.replace(tmp, target)


def read_csv(path: str | Path) -> list[FlightRow]:
    """Read `flights.csv` back into typed rows; a malformed file is a one-line error."""
    path = Path(path)
    try:
        with path.open(newline="") as handle:
            reader = csv.DictReader(handle)
            missing = [
                c for c in COLUMNS if c not in (reader.fieldnames or ()) and c not in _OPTIONAL
            ]
            if missing:
                raise SwerveError(f"{path}: missing columns: {', '.join(missing)}")
            return [_parse_row(path, n, r) for n, r in enumerate(reader, start=2)]
    except OSError as exc:
        raise SwerveError(f"{path}: cannot read: {exc.strerror}") from None


def _parse_row(path: Path, line: int, raw: dict[str, str]) -> FlightRow:
    try:
        return FlightRow(
            map_id=int(raw["map_id"]),
            trial=int(raw["trial"]),
            planner=raw["planner"],
            gaze=raw["gaze"],
            start=raw["start"],
            goal=raw["goal"],
            max_speed=float(raw["max_speed"]),
            outcome=raw["outcome"],
            time_s=float(raw["time_s"]),
            path_length_m=float(raw["path_length_m"]),
            min_clearance_m=float(raw["min_clearance_m"]),
            log=raw["log"],
            obstacle_seed=int(raw.get("obstacle_seed") or -1),
            obstacle_start=raw.get("obstacle_start") or "",
        )
    except (TypeError, ValueError) as exc:
        raise SwerveError(f"{path}: line {line}: bad value ({exc})") from None
