"""The batch store: one committed row per flight, resume keys, atomic CSV, dataset binding."""

from __future__ import annotations

import csv
import sqlite3

import pytest

from bridge.errors import SwerveError
from scenarios.runner.store import COLUMNS, FlightRow, FlightStore, read_csv


def row(map_id=0, trial=0, outcome="success", **kw):
    base = dict(
        map_id=map_id,
        trial=trial,
        planner="local_primitives",
        gaze="fullrange",
        start="4.0,4.0",
        goal="46.0,46.0",
        max_speed=4.0,
        outcome=outcome,
        time_s=12.5,
        path_length_m=60.2,
        min_clearance_m=0.8,
        log=f"logs/m{map_id}-t{trial}.mcap",
        obstacle_seed=map_id,
        obstacle_start="4,4",
    )
    base.update(kw)
    return FlightRow(**base)


def test_rows_survive_reopening_and_repeat_adds_are_ignored(tmp_path):
    with FlightStore(tmp_path) as store:
        store.add(row(0, 0))
        store.add(row(0, 1, "dynamic_collision"))
        store.add(row(0, 1, "success"))  # a repeat of a finished trial changes nothing
    with FlightStore(tmp_path) as store:
        assert store.done_keys() == {
            (0, 0, "local_primitives", "fullrange"),
            (0, 1, "local_primitives", "fullrange"),
        }
        assert [r.outcome for r in store.rows()] == ["success", "dynamic_collision"]


def test_unknown_outcome_is_refused(tmp_path):
    with FlightStore(tmp_path) as store, pytest.raises(ValueError):
        store.add(row(outcome="crashed-ish"))


def test_csv_export_has_the_design_columns_and_round_trips(tmp_path):
    with FlightStore(tmp_path) as store:
        for i in range(5):
            store.add(row(i // 2, i % 2))
        path = store.export_csv()
    with path.open() as handle:
        header = next(csv.reader(handle))
    assert (
        tuple(header)
        == COLUMNS
        == (
            "map_id",
            "trial",
            "planner",
            "gaze",
            "start",
            "goal",
            "max_speed",
            "outcome",
            "time_s",
            "path_length_m",
            "min_clearance_m",
            "log",
            "obstacle_seed",
            "obstacle_start",
        )
    )
    rows = read_csv(path)
    assert len(rows) == 5 and rows[0] == row(0, 0)
    assert not list(tmp_path.glob("*.tmp"))


def test_a_store_is_bound_to_one_dataset(tmp_path):
    with FlightStore(tmp_path) as store:
        store.bind_dataset({"dataset_sha256": "a"})
        store.bind_dataset({"dataset_sha256": "a"})
    with FlightStore(tmp_path) as store, pytest.raises(SwerveError, match="different dataset"):
        store.bind_dataset({"dataset_sha256": "b"})


def test_malformed_csv_is_a_one_line_error(tmp_path):
    bad = tmp_path / "flights.csv"
    bad.write_text("map_id,trial\n1,2\n")
    with pytest.raises(SwerveError, match="missing columns: planner"):
        read_csv(bad)


def test_rows_keep_the_seed_and_start_of_their_obstacle_draw(tmp_path):
    with FlightStore(tmp_path) as store:
        store.add(row(3, 1, obstacle_seed=17, obstacle_start="46,25"))
        path = store.export_csv()
    with FlightStore(tmp_path) as store:
        (stored,) = store.rows()
    (exported,) = read_csv(path)
    assert stored == exported
    assert (stored.obstacle_seed, stored.obstacle_start) == (17, "46,25")


def test_a_store_from_before_the_draw_columns_opens_and_keeps_its_rows(tmp_path):
    db = sqlite3.connect(tmp_path / "flights.sqlite")
    db.execute(
        "CREATE TABLE flights (map_id INTEGER, trial INTEGER, planner TEXT, gaze TEXT, "
        "start TEXT, goal TEXT, max_speed REAL, outcome TEXT, time_s REAL, "
        "path_length_m REAL, min_clearance_m REAL, log TEXT, "
        "PRIMARY KEY (map_id, trial, planner, gaze))"
    )
    db.execute(
        "INSERT INTO flights VALUES (0, 0, 'mpc', 'lookahead', '4,4', '46,46', 4.0, "
        "'success', 10.0, 50.0, 1.0, 'a.mcap')"
    )
    db.commit()
    db.close()
    with FlightStore(tmp_path) as store:
        store.add(row(1, 0, obstacle_seed=1, obstacle_start="5,5"))
        old, new = store.rows()
    assert (old.obstacle_seed, old.obstacle_start) == (-1, "")
    assert (new.obstacle_seed, new.obstacle_start) == (1, "5,5")


def test_a_csv_from_before_the_draw_columns_reads(tmp_path):
    old = tmp_path / "flights.csv"
    old.write_text(
        "map_id,trial,planner,gaze,start,goal,max_speed,outcome,time_s,path_length_m,"
        'min_clearance_m,log\n0,0,mpc,lookahead,"4,4","46,46",4.0,success,1,2,3,a.mcap\n'
    )
    (parsed,) = read_csv(old)
    assert (parsed.outcome, parsed.obstacle_seed, parsed.obstacle_start) == ("success", -1, "")
