"""A corpus of bad scenario and dataset files, each with the key its error must name.

Every case is what a careless user or an attacker could hand `swerve sitl`, `swerve
survivability`, `swerve fly`, `swerve demo` (scenario files) or `swerve run` (dataset files):
wrong encodings, hostile YAML, values outside the documented bounds, NaN and infinity,
geometry that cannot fly, and datasets too big to plan. A scenario case also goes to
`swerve run` as the `base:` of a dataset (or as the dataset file itself, for cases about
the file's bytes), so the dataset path refuses it too.
"""

from __future__ import annotations

import codecs
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml


@dataclass(frozen=True)
class BadFile:
    name: str
    kind: str  # "scenario" or "dataset"
    content: bytes | None  # None: the path is a directory (see `write`)
    key: str  # what the one-line error must contain (the key, or the file's problem)
    raw: bool = False  # about the bytes themselves: `swerve run` gets the file as is

    def write(self, directory: Path) -> Path:
        path = directory / f"{self.kind}-{self.name}.yaml"
        if self.content is None:
            path.mkdir()
        else:
            path.write_bytes(self.content)
        return path

    def as_dataset(self) -> BadFile:
        """A scenario case as `swerve run` gets it: the file itself, or a dataset's base."""
        if self.raw or self.content is None:
            return BadFile(self.name, "dataset-raw", self.content, _dataset_key(self.key), True)
        base = yaml.safe_load(self.content)
        text = yaml.safe_dump({"name": "bad", "base": base}, sort_keys=False)
        return BadFile(self.name, "dataset-base", text.encode(), self.key)


def _dataset_key(key: str) -> str:
    return "empty dataset file" if key == "empty scenario file" else key


def _yaml(data: Any) -> bytes:
    return yaml.safe_dump(data, sort_keys=False).encode()


def _scenario(name: str, data: Any, key: str) -> BadFile:
    return BadFile(name, "scenario", _yaml(data), key)


def _raw(name: str, content: bytes | None, key: str, kind: str = "scenario") -> BadFile:
    return BadFile(name, kind, content, key, raw=True)


def _dataset(name: str, data: Any, key: str) -> BadFile:
    return BadFile(name, "dataset", _yaml({"name": "bad", **data}), key)


NAN, INF = float("nan"), float("inf")
BILLION_LAUGHS = b'a: &a ["x","x","x","x","x","x","x","x","x"]\n' + b"".join(
    f"{chr(98 + i)}: &{chr(98 + i)} [{','.join([f'*{chr(97 + i)}'] * 9)}]\n".encode()
    for i in range(8)
)
WALLED = {"map": {"static": [{"min": [10.0, 10.0], "max": [20.0, 20.0]}]}}

# The bytes of the file: encodings, YAML that attacks the parser, and files that are no
# configuration at all. (Item 11 and 17 of the hardening issue, and more.)
RAW = [
    _raw("binary", bytes(range(256)) * 4, "binary"),
    _raw("random-bytes", bytes((i * 7919 + 13) % 251 + 1 for i in range(4096)), "not UTF-8"),
    _raw("utf16-bom", "name: x\nseed: 3\n".encode("utf-16"), "UTF-16"),
    _raw("utf16-be-bom", codecs.BOM_UTF16_BE + "name: x\n".encode("utf-16-be"), "UTF-16"),
    _raw("utf16-no-bom", "name: x\n".encode("utf-16-le"), "binary"),
    _raw("utf32", "name: x\n".encode("utf-32"), "UTF-32"),
    _raw("latin1", "name: caf\xe9\n".encode("latin-1"), "not UTF-8"),
    _raw("nul-byte", b"name: x\x00\n", "binary"),
    _raw("deep-list-50000", b"a: " + b"[" * 50_000 + b"]" * 50_000, "larger than"),
    _raw("deep-list-30000", b"a: " + b"[" * 30_000 + b"]" * 30_000, "nesting depth"),
    _raw("deep-list-40", b"map: {size: " + b"[" * 40 + b"]" * 40 + b"}", "nested deeper"),
    _raw("deep-map-10000", b"a: " + b"{a: " * 10_000 + b"1" + b"}" * 10_000, "nested deeper"),
    _raw(
        "deep-block",
        b"".join(b"  " * i + b"a:\n" for i in range(40)) + b"  " * 40 + b"1\n",
        "nested deeper",
    ),
    _raw("billion-laughs", BILLION_LAUGHS, "aliases expanded"),
    _raw("alias-cycle", b"obstacles: &a {items: [*a]}\n", "alias cycle"),
    _raw("duplicate-top", b"name: a\nseed: 1\nname: b\n", "name: duplicate key"),
    _raw("duplicate-nested", b"map: {size: [50, 50], size: [60, 60]}\n", "map.size: duplicate key"),
    _raw(
        "duplicate-in-list",
        b"obstacles:\n  items:\n    - {position: [9, 9], position: [20, 20]}\n",
        "obstacles.items[0].position: duplicate key",
    ),
    _raw(
        "duplicate-block",
        b"vehicle:\n  radius: 1\n  max_speed: 3\n  radius: 2\n",
        "vehicle.radius: duplicate key",
    ),
    _raw("empty", b"", "empty scenario file"),
    _raw("comments-only", b"# nothing here\n\n", "empty scenario file"),
    _raw("unclosed-flow", b"map: {size: [50, 50]\nvehicle: [\n", "not valid YAML at line"),
    _raw("bad-indent", b"map:\n  size: [50, 50]\n resolution: 1\n", "not valid YAML at line"),
    _raw("tab-indent", b"map:\n\tsize: [50, 50]\n", "not valid YAML"),
    _raw("two-documents", b"name: a\n---\nname: b\n", "not valid YAML"),
    _raw("python-tag", b"name: !!python/object/apply:os.system [echo hi]\n", "not valid YAML"),
    _raw("unknown-tag", b"seed: !secret 3\n", "not valid YAML"),
    _raw("undefined-alias", b"seed: *nowhere\n", "not valid YAML"),
    _raw("huge-integer", b"seed: 1" + b"0" * 5000 + b"\n", "not valid YAML"),
    _raw("too-large", b"name: x\n" + b"# padding\n" * 10_000, "larger than"),
    _raw("directory", None, "cannot read"),
    _raw("top-list", b"- map\n- vehicle\n", "top level"),
    _raw("top-scalar", b"42\n", "top level"),
    _raw("top-string", b"just some text\n", "top level"),
]

# Values: ranges that contradict themselves (item 12), sizes past the bounds checked before
# any allocation (13), NaN and infinity anywhere (14), geometry that cannot fly (15), types.
VALUES = [
    _scenario(
        "speed-range-reversed",
        {"obstacles": {"random": {"speed_range": [5, 1]}}},
        "obstacles.random.speed_range",
    ),
    _scenario(
        "speed-range-negative",
        {"obstacles": {"random": {"speed_range": [-1, 2]}}},
        "obstacles.random.speed_range",
    ),
    _scenario(
        "speed-range-huge",
        {"obstacles": {"random": {"speed_range": [1, 1e9]}}},
        "obstacles.random.speed_range",
    ),
    _scenario(
        "speed-range-short",
        {"obstacles": {"random": {"speed_range": [1]}}},
        "obstacles.random.speed_range",
    ),
    _scenario(
        "radius-range-negative",
        {"obstacles": {"random": {"radius_range": [-1, 2]}}},
        "obstacles.random.radius_range",
    ),
    _scenario(
        "radius-range-reversed",
        {"obstacles": {"random": {"radius_range": [2, 1]}}},
        "obstacles.random.radius_range",
    ),
    _scenario(
        "radius-range-zero",
        {"obstacles": {"random": {"radius_range": [0, 0]}}},
        "obstacles.random.radius_range",
    ),
    _scenario(
        "jitter-above-radius",
        {"obstacles": {"random": {"radius": 0.5, "radius_jitter": 2.0}}},
        "obstacles.random.radius_jitter",
    ),
    _scenario(
        "jitter-equal-radius",
        {"obstacles": {"random": {"radius": 1.0, "radius_jitter": 1.0}}},
        "obstacles.random.radius_jitter",
    ),
    _scenario("map-1e9", {"map": {"size": [1e9, 1e9]}}, "map.size"),
    _scenario("map-inf", {"map": {"size": [INF, INF]}}, "map.size"),
    _scenario("map-nan", {"map": {"size": [NAN, 50]}}, "map.size"),
    _scenario("map-zero", {"map": {"size": [0, 50]}}, "map.size"),
    _scenario("map-negative", {"map": {"size": [-50, 50]}}, "map.size"),
    _scenario("map-one-side", {"map": {"size": [50]}}, "map.size"),
    _scenario("map-three-sides", {"map": {"size": [50, 50, 50]}}, "map.size"),
    _scenario("map-string", {"map": {"size": "50x50"}}, "map.size"),
    _scenario("resolution-1e-6", {"map": {"resolution": 1e-6}}, "map.resolution"),
    _scenario("resolution-zero", {"map": {"resolution": 0}}, "map.resolution"),
    _scenario(
        "resolution-cells", {"map": {"size": [1000, 1000], "resolution": 0.5}}, "map.resolution"
    ),
    _scenario("resolution-nan", {"map": {"resolution": NAN}}, "map.resolution"),
    _scenario("rays-1e9", {"sensor": {"rays": 1_000_000_000}}, "sensor.rays"),
    _scenario("rays-3601", {"sensor": {"rays": 3601}}, "sensor.rays"),
    _scenario("rays-zero", {"sensor": {"rays": 0}}, "sensor.rays"),
    _scenario("rays-float", {"sensor": {"rays": 50.5}}, "sensor.rays"),
    _scenario("range-1e9", {"sensor": {"range": 1e9}}, "sensor.range"),
    _scenario("fov-400", {"sensor": {"fov_deg": 400}}, "sensor.fov_deg"),
    _scenario("fov-nan", {"sensor": {"fov_deg": NAN}}, "sensor.fov_deg"),
    _scenario("noise-nan", {"sensor": {"noise": NAN}}, "sensor.noise"),
    _scenario("noise-negative", {"sensor": {"noise": -0.1}}, "sensor.noise"),
    _scenario(
        "count-1e6", {"obstacles": {"random": {"count": 1_000_000}}}, "obstacles.random.count"
    ),
    _scenario(
        "count-201",
        {"obstacles": {"random": {"count": 201, "radius": 0.3}}},
        "obstacles.random.count",
    ),
    _scenario("count-inf", {"obstacles": {"random": {"count": INF}}}, "obstacles.random.count"),
    _scenario(
        "count-string", {"obstacles": {"random": {"count": "ten"}}}, "obstacles.random.count"
    ),
    _scenario("count-bool", {"obstacles": {"random": {"count": True}}}, "obstacles.random.count"),
    _scenario(
        "items-plus-count",
        {
            "obstacles": {
                "items": [{"position": [25, 25], "radius": 0.2}] * 150,
                "random": {"count": 100, "radius": 0.3},
            }
        },
        "obstacles.items",
    ),
    _scenario(
        "items-201",
        {"obstacles": {"items": [{"position": [25, 25], "radius": 0.1}] * 201}},
        "obstacles.items",
    ),
    _scenario(
        "static-101", {"map": {"static": [{"min": [30, 30], "max": [31, 31]}] * 101}}, "map.static"
    ),
    _scenario(
        "cover-too-much", {"obstacles": {"random": {"count": 60, "radius": 5.0}}}, "obstacles"
    ),
    _scenario(
        "obstacle-too-big",
        {"obstacles": {"random": {"count": 1, "radius": 30.0}}},
        "obstacles.random",
    ),
    _scenario(
        "position-nan",
        {"obstacles": {"items": [{"position": [NAN, NAN]}]}},
        "obstacles.items[0].position",
    ),
    _scenario(
        "velocity-inf",
        {"obstacles": {"items": [{"position": [20, 20], "velocity": [INF, 0]}]}},
        "obstacles.items[0].velocity",
    ),
    _scenario(
        "velocity-fast",
        {"obstacles": {"items": [{"position": [20, 20], "velocity": [300, 0]}]}},
        "obstacles.items[0].velocity",
    ),
    _scenario(
        "item-radius-nan",
        {"obstacles": {"items": [{"position": [20, 20], "radius": NAN}]}},
        "obstacles.items[0].radius",
    ),
    _scenario("vehicle-radius-inf", {"vehicle": {"radius": INF}}, "vehicle.radius"),
    _scenario("vehicle-start-nan", {"vehicle": {"start": [NAN, 4]}}, "vehicle.start"),
    _scenario("vehicle-goal-neg-inf", {"vehicle": {"goal": [40, -INF]}}, "vehicle.goal"),
    _scenario("max-speed-nan", {"vehicle": {"max_speed": NAN}}, "vehicle.max_speed"),
    _scenario("max-speed-px4", {"vehicle": {"max_speed": 25.0}}, "vehicle.max_speed"),
    _scenario("max-accel-neg-inf", {"vehicle": {"max_accel": -INF}}, "vehicle.max_accel"),
    _scenario("yaw-rate-inf", {"vehicle": {"max_yaw_rate": INF}}, "vehicle.max_yaw_rate"),
    _scenario("altitude-inf", {"vehicle": {"altitude": INF}}, "vehicle.altitude"),
    _scenario(
        "random-speed-inf", {"obstacles": {"random": {"speed": INF}}}, "obstacles.random.speed"
    ),
    _scenario(
        "random-radius-nan", {"obstacles": {"random": {"radius": NAN}}}, "obstacles.random.radius"
    ),
    _scenario(
        "clearance-inf", {"obstacles": {"random": {"clearance": INF}}}, "obstacles.random.clearance"
    ),
    _scenario(
        "static-nan", {"map": {"static": [{"min": [NAN, 0], "max": [2, 2]}]}}, "map.static[0].min"
    ),
    _scenario("timeout-inf", {"run": {"timeout": INF}}, "run.timeout"),
    _scenario("timeout-1e9", {"run": {"timeout": 1e9}}, "run.timeout"),
    _scenario("dt-tiny", {"run": {"dt": 1e-9}}, "run.dt"),
    _scenario("dt-ten", {"run": {"dt": 10.0}}, "run.dt"),
    _scenario("tolerance-nan", {"run": {"goal_tolerance": NAN}}, "run.goal_tolerance"),
    _scenario("seed-negative", {"seed": -1}, "seed"),
    _scenario("seed-2-64", {"seed": 2**64}, "seed"),
    _scenario("seed-float", {"seed": 1.5}, "seed"),
    _scenario("seed-nan", {"seed": NAN}, "seed"),
    _scenario("start-in-block", {**WALLED, "vehicle": {"start": [15, 15]}}, "vehicle.start"),
    _scenario("goal-in-block", {**WALLED, "vehicle": {"goal": [12, 18]}}, "vehicle.goal"),
    _scenario("start-touching-block", {**WALLED, "vehicle": {"start": [9.5, 15]}}, "vehicle.start"),
    _scenario("start-outside", {"vehicle": {"start": [70, 3]}}, "vehicle.start"),
    _scenario("goal-outside", {"vehicle": {"goal": [46, -1]}}, "vehicle.goal"),
    _scenario("start-in-wall", {"vehicle": {"start": [0, 0]}}, "vehicle.start"),
    _scenario(
        "obstacle-outside",
        {"obstacles": {"items": [{"position": [80, 20]}]}},
        "obstacles.items[0].position",
    ),
    _scenario(
        "obstacle-past-wall",
        {"obstacles": {"items": [{"position": [-0.5, 20]}]}},
        "obstacles.items[0].position",
    ),
    _scenario(
        "block-outside", {"map": {"static": [{"min": [40, 40], "max": [60, 45]}]}}, "map.static[0]"
    ),
    _scenario(
        "block-inverted", {"map": {"static": [{"min": [3, 3], "max": [1, 1]}]}}, "map.static[0].max"
    ),
    _scenario("unknown-top", {"colour": "red"}, "colour: unknown key"),
    _scenario("unknown-nested", {"map": {"sise": [1, 2]}}, "map.sise: unknown key"),
    _scenario("unknown-int-key", {"map": {1: 2}}, "map.1: unknown key"),
    _scenario("walls-string", {"map": {"walls": "yes"}}, "map.walls"),
    _scenario("motion-unknown", {"obstacles": {"motion": "brownian"}}, "obstacles.motion"),
    _scenario(
        "heading-unknown",
        {"obstacles": {"random": {"heading": "north"}}},
        "obstacles.random.heading",
    ),
    _scenario("planner-unknown", {"autonomy": {"planner": "rrt"}}, "autonomy.planner"),
    _scenario("gaze-number", {"autonomy": {"gaze": 3}}, "autonomy.gaze"),
    _scenario("on-collision", {"run": {"on_collision": "ignore"}}, "run.on_collision"),
    _scenario("name-empty", {"name": ""}, "name"),
    _scenario("name-number", {"name": 123}, "name"),
    _scenario("name-newline", {"name": "a\nb"}, "name"),
    _scenario("name-long", {"name": "x" * 300}, "name"),
    _scenario("items-not-list", {"obstacles": {"items": {"position": [1, 1]}}}, "obstacles.items"),
    _scenario("item-not-mapping", {"obstacles": {"items": [3]}}, "obstacles.items[0]"),
    _scenario(
        "item-no-position",
        {"obstacles": {"items": [{"velocity": [1, 0]}]}},
        "obstacles.items[0].position",
    ),
    _scenario("random-scalar", {"obstacles": {"random": 5}}, "obstacles.random"),
    _scenario("vehicle-list", {"vehicle": [1, 2]}, "vehicle"),
    _scenario("sensor-string", {"sensor": "wide"}, "sensor"),
    _scenario("start-mapping", {"vehicle": {"start": {"x": 1, "y": 2}}}, "vehicle.start"),
]

SCENARIOS = RAW + VALUES

# Dataset files: the plan's size from counts alone (item 16), the grid, the trials, the
# combinations and the file itself.
D1 = {"obstacles.random.count": [10, 20, 30]}
DATASETS = [
    _dataset("seeds-1e9", {"seeds": 1_000_000_000}, "seeds"),
    _dataset("seeds-zero", {"seeds": 0}, "seeds"),
    _dataset("seeds-negative", {"seeds": -3}, "seeds"),
    _dataset("seeds-string", {"seeds": "many"}, "seeds"),
    _dataset("seeds-float", {"seeds": 2.5}, "seeds"),
    _dataset(
        "maps-too-many",
        {"grid": {"obstacles.random.count": list(range(1, 101))}, "seeds": 200},
        "seeds",
    ),
    _dataset(
        "flights-too-many",
        {
            "grid": D1,
            "seeds": 3000,
            "combinations": [
                {"planner": "mpc", "gaze": "owl"},
                {"planner": "mpc", "gaze": "finean"},
            ],
        },
        "trials",
    ),
    _dataset("grid-unknown-key", {"grid": {"obstacles.random.colour": [1]}}, "colour"),
    _dataset(
        "grid-bad-value", {"grid": {"obstacles.random.count": ["ten"]}}, "obstacles.random.count"
    ),
    _dataset("grid-nan", {"grid": {"vehicle.radius": [NAN]}}, "vehicle.radius"),
    _dataset(
        "grid-uniform-reversed",
        {"grid": {"obstacles.random.speed": {"uniform": [5, 1]}}},
        "grid.obstacles.random.speed.uniform",
    ),
    _dataset(
        "grid-uniform-nan",
        {"grid": {"obstacles.random.speed": {"uniform": [NAN, 1]}}},
        "grid.obstacles.random.speed.uniform",
    ),
    _dataset(
        "grid-uniform-out",
        {"grid": {"obstacles.random.speed": {"uniform": [1, 500]}}},
        "obstacles.random.speed",
    ),
    _dataset(
        "grid-empty-list", {"grid": {"obstacles.random.count": []}}, "grid.obstacles.random.count"
    ),
    _dataset(
        "grid-1001-values",
        {"grid": {"obstacles.random.count": [5] * 1001}},
        "grid.obstacles.random.count",
    ),
    _dataset("grid-not-mapping", {"grid": [1, 2]}, "grid"),
    _dataset(
        "grid-speed-range",
        {"grid": {"obstacles.random.speed_range": [[5, 1]]}},
        "obstacles.random.speed_range",
    ),
    _dataset(
        "start-goal-outside",
        {"trials": {"start_goal": [{"start": [4, 4], "goal": [90, 4]}]}},
        "trials.start_goal[0]",
    ),
    _dataset(
        "start-goal-nan",
        {"trials": {"start_goal": [{"start": [NAN, 4], "goal": [9, 4]}]}},
        "trials.start_goal[0].start",
    ),
    _dataset(
        "start-goal-missing",
        {"trials": {"start_goal": [{"start": [4, 4]}]}},
        "trials.start_goal[0].goal",
    ),
    _dataset("start-goal-unknown", {"trials": {"start_goal": "grid4x4"}}, "trials.start_goal"),
    _dataset(
        "trial-start-in-block",
        {
            "base": {"map": {"static": [{"min": [22, 22], "max": [28, 28]}]}},
            "trials": {"start_goal": "grid3x3", "per_map": 72},
        },
        "trials.start_goal[3]",
    ),
    _dataset(
        "grid-block-on-grid3x3",
        {"grid": {"map.static": [[], [{"min": [22, 22], "max": [28, 28]}]]}},
        "map 1 trial 3: vehicle.goal [25.0, 25.0] lies within",
    ),
    _dataset("max-speed-zero", {"trials": {"max_speed": [0]}}, "trials.max_speed"),
    _dataset("max-speed-inf", {"trials": {"max_speed": [INF]}}, "trials.max_speed"),
    _dataset("max-speed-px4", {"trials": {"max_speed": [40]}}, "trials.max_speed"),
    _dataset("max-speed-empty", {"trials": {"max_speed": []}}, "trials.max_speed"),
    _dataset("per-map-zero", {"trials": {"per_map": 0}}, "trials.per_map"),
    _dataset("per-map-string", {"trials": {"per_map": "all"}}, "trials.per_map"),
    _dataset("trial-seed-negative", {"trials": {"seed": -1}}, "trials.seed"),
    _dataset("trial-unknown-key", {"trials": {"repeat": 3}}, "trials.repeat: unknown key"),
    _dataset("trial-draw-unknown", {"trials": {"draw": "sometimes"}}, "trials.draw"),
    _dataset("combinations-empty", {"combinations": []}, "combinations"),
    _dataset(
        "combinations-twice",
        {"combinations": [{"planner": "mpc", "gaze": "owl"}] * 2},
        "combinations",
    ),
    _dataset(
        "combination-unknown",
        {"combinations": [{"planner": "rrt", "gaze": "owl"}]},
        "combinations[0].planner",
    ),
    _dataset("combinations-not-list", {"combinations": "all"}, "combinations"),
    _dataset("unknown-top", {"maps": 3}, "maps: unknown key"),
    _dataset("name-empty", {"name": ""}, "name"),
    _dataset("base-not-mapping", {"base": [1, 2]}, "base"),
    _dataset("base-noise-nan", {"base": {"sensor": {"noise": NAN}}}, "base: sensor.noise"),
    _dataset(
        "base-jitter",
        {"base": {"obstacles": {"random": {"radius": 0.5, "radius_jitter": 2.0}}}},
        "base: obstacles.random.radius_jitter",
    ),
    _raw("binary", bytes(range(256)), "binary", kind="dataset"),
    _raw("utf16", "name: x\nseeds: 2\n".encode("utf-16"), "UTF-16", kind="dataset"),
    _raw("deep", b"grid: " + b"[" * 30_000 + b"]" * 30_000, "nesting depth", kind="dataset"),
    _raw(
        "duplicate-seeds", b"name: x\nseeds: 1\nseeds: 2\n", "seeds: duplicate key", kind="dataset"
    ),
    _raw(
        "duplicate-grid-key",
        b"name: x\ngrid:\n  obstacles.random.count: [1]\n  obstacles.random.count: [2]\n",
        "grid.obstacles.random.count: duplicate key",
        kind="dataset",
    ),
    _raw("empty", b"", "empty dataset file", kind="dataset"),
    _raw("too-large", b"name: x\n" + b"# pad\n" * 20_000, "larger than", kind="dataset"),
    _raw("top-list", b"- 1\n- 2\n", "top level", kind="dataset"),
]
