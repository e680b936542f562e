"""Behaviour profiles: every place where swerve's planners and sensor differ from the paper's
reference code, named once.

`autonomy.profile` in a scenario (and `--profile` on `swerve fly`) picks one: `swerve` (the
default) or `reference` (what the public experiment code does; `autonomy/planners/reference.py`
restates its rules). Each field is one difference and can be switched alone
(`Profile.with_changes`), which is how each one's effect on the success table is measured
(`python -m benchmarks.bench_success --profile reference --set local_rules=swerve`).

Where both already agree nothing is switched: new tracks start at zero velocity with
covariance diag(1, 1, 10, 10); the obstacle outcome is checked at every 0.1 s step in the
in-process loop (`swerve sitl` checks contacts at 50 Hz).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from bridge.errors import SwerveError

Rules = Literal["swerve", "reference"]


@dataclass(frozen=True)
class Profile:
    name: str = "swerve"
    # FullRange's 360-degree sensor: the same angular spacing as the limited view (200 rays
    # for 50 over 90 degrees: "spacing") or the same 50 rays spread over 360 ("count").
    fullrange_rays: Literal["spacing", "count"] = "spacing"
    # The deadlock rule: this many failed plans in a row (counted at rest only, or every
    # failure), with the vehicle slower than `rest_speed` (m/s; 1e-6: exactly at rest).
    deadlock_counts: Literal["at_rest", "all"] = "at_rest"
    rest_speed: float = 0.2
    # Local primitives: swerve's ranked, limit- and tail-checked segments with escapes, or
    # the reference's goal-angle order, fixed 1.2 * 3 m / v_max segments ending at v_max / 2,
    # five-point check, brake on failure.
    local_rules: Rules = "swerve"
    # Global primitives: swerve's polar acceleration set, min-time heuristic, partial paths
    # and escapes, or the reference's per-axis arange set, pixel heuristic, failing search
    # and five-point check.
    global_rules: Rules = "swerve"
    # The in-process loop's order within a step: sense the world at t, then vehicle and
    # obstacles advance ("before_move"); or, as the reference code, the obstacles advance
    # first and are sensed at t + dt from the vehicle still at t ("after_obstacles_move"),
    # so the planner sees them one step fresher than its clock says. `swerve sitl` always
    # senses at t (a real sensor cannot see the future).
    sense: Literal["before_move", "after_obstacles_move"] = "before_move"
    # Rays: exact ray casting, or marched in 0.9 m steps as the reference code does (small
    # discs between two samples go unseen). `swerve sitl` follows autonomy.profile.
    rays: Literal["exact", "sampled"] = "exact"
    # Gaze planners: swerve's, or the reference code's rules (`yaw_planner.py`, restated in
    # autonomy/gaze/reference.py): FullRange holds its yaw, LookAhead turns only when moving,
    # LookGoal looks along the plan, Oxford and Owl as that code computes them.
    gaze_rules: Rules = "swerve"
    # MPC: swerve's real-time-iteration QP with escapes, or the reference code's NLP (soft
    # ellipse constraints, cumulative obstacle prediction, IPOPT for its FORCESPRO).
    mpc_rules: Rules = "swerve"
    # The heading at the start of an in-process flight: toward the goal, or the reference's
    # fixed start heading (pygame -90 degrees: the map's +y axis) whatever the goal.
    start_yaw: Literal["to_goal", "plus_y"] = "to_goal"

    def with_changes(self, **changes: object) -> Profile:
        """This profile with some differences switched (named `name+key=value,...`)."""
        unknown = sorted(set(changes) - {f.name for f in dataclasses.fields(self)} - {"name"})
        if unknown:
            raise SwerveError(f"profile: unknown setting {unknown[0]!r} (known: {_keys()})")
        tag = ",".join(f"{k}={v}" for k, v in changes.items())
        out = dataclasses.replace(self, **changes)  # type: ignore[arg-type]
        return dataclasses.replace(out, name=f"{self.name}+{tag}") if tag else out


SWERVE = Profile()
REFERENCE = Profile(
    name="reference",
    fullrange_rays="count",
    deadlock_counts="all",
    rest_speed=1e-6,
    local_rules="reference",
    global_rules="reference",
    sense="after_obstacles_move",
    rays="sampled",
    gaze_rules="reference",
    mpc_rules="reference",
    start_yaw="plus_y",
)
PROFILES = {p.name: p for p in (SWERVE, REFERENCE)}
NAMES = tuple(PROFILES)


def _keys() -> str:
    return ", ".join(f.name for f in dataclasses.fields(Profile) if f.name != "name")


def profile_named(name: str) -> Profile:
    """The profile called `name`; a one-line error naming the known ones otherwise."""
    try:
        return PROFILES[name]
    except KeyError:
        raise SwerveError(
            f"autonomy.profile: unknown profile {name!r} (known: {', '.join(NAMES)})"
        ) from None


def planner_options(profile: Profile, planner: str) -> dict[str, object]:
    """Keyword options for `make_planner(planner, ...)` that carry the profile's rules."""
    if planner == "local_primitives" and profile.local_rules != "swerve":
        from autonomy.planners.local_primitives import LocalPrimitivesConfig

        return {"config": LocalPrimitivesConfig(rules=profile.local_rules)}
    if planner == "global_primitives" and profile.global_rules != "swerve":
        from autonomy.planners.global_primitives import GlobalPrimitivesConfig

        return {"config": GlobalPrimitivesConfig(rules=profile.global_rules, escape=None)}
    if planner == "mpc" and profile.mpc_rules != "swerve":
        from autonomy.planners.mpc import MpcConfig

        return {"config": MpcConfig(rules=profile.mpc_rules, escape=None)}
    return {}


def gaze_options(profile: Profile) -> dict[str, object]:
    """Keyword options for `make_gaze(name, ...)` that carry the profile's gaze rules."""
    return {"rules": profile.gaze_rules} if profile.gaze_rules != "swerve" else {}


def start_heading(profile: Profile, start: np.ndarray, goal: np.ndarray) -> float:
    """The in-process flight's initial yaw (rad from +x toward +y)."""
    if profile.start_yaw == "plus_y":
        return math.pi / 2
    return math.atan2(goal[1] - start[1], goal[0] - start[0])


def sensor_rays(profile: Profile, rays: int, fov_deg: float) -> int:
    """Rays of FullRange's 360-degree sensor, given the limited view's `rays` over `fov_deg`."""
    if profile.fullrange_rays == "count" or fov_deg >= 360.0:
        return rays
    return max(rays, round(rays * 360.0 / fov_deg))


def parse_setting(text: str) -> tuple[str, object]:
    """`key=value` (as `--set` gives it) with the value typed as the field is."""
    key, sep, raw = text.partition("=")
    fields = {f.name: f for f in dataclasses.fields(Profile)}
    if not sep or key not in fields or key == "name":
        raise SwerveError(f"profile: expected key=value with key one of {_keys()}, got {text!r}")
    default = getattr(SWERVE, key)
    if isinstance(default, float):
        try:
            return key, float(raw)
        except ValueError:
            raise SwerveError(f"profile: {key}: expected a number, got {raw!r}") from None
    choices = {getattr(p, key) for p in PROFILES.values()}
    if raw not in choices:
        raise SwerveError(
            f"profile: {key}: expected one of {', '.join(sorted(choices))}, got {raw!r}"
        )
    return key, raw
