"""Failsafe triggers and actions, as PX4's commander maps COM_OBL_RC_ACT and NAV_DLL_ACT.

COM_OBL_RC_ACT 0 (PX4's default) falls back to POSCTL, as PX4 does: the vehicle holds its
position until the operator's sticks (MANUAL_CONTROL) or a mode command take over. swerve
flies no altitude or stabilized mode, so 1 and 2 fall back to POSCTL too.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum


class FailsafeAction(Enum):
    NONE = "none"
    POSCTL = "posctl"
    HOLD = "hold"
    RTL = "rtl"
    LAND = "land"
    TERMINATE = "terminate"
    DISARM = "disarm"


def offboard_loss_action(com_obl_rc_act: int) -> FailsafeAction:
    """COM_OBL_RC_ACT: 0 position, 1 altitude, 2 stabilized (all POSCTL here), 3 RTL, 4 land,
    5 hold, 6 terminate, 7 disarm."""
    return {
        0: FailsafeAction.POSCTL,
        1: FailsafeAction.POSCTL,
        2: FailsafeAction.POSCTL,
        3: FailsafeAction.RTL,
        4: FailsafeAction.LAND,
        5: FailsafeAction.HOLD,
        6: FailsafeAction.TERMINATE,
        7: FailsafeAction.DISARM,
    }.get(com_obl_rc_act, FailsafeAction.POSCTL)


def datalink_loss_action(nav_dll_act: int) -> FailsafeAction:
    """NAV_DLL_ACT: 0 disabled, 1 hold, 2 RTL, 3 land, 5 terminate, 6 disarm (lockdown)."""
    return {
        1: FailsafeAction.HOLD,
        2: FailsafeAction.RTL,
        3: FailsafeAction.LAND,
        5: FailsafeAction.TERMINATE,
        6: FailsafeAction.DISARM,
    }.get(nav_dll_act, FailsafeAction.NONE)


@dataclass(frozen=True)
class FailsafeInputs:
    """What the failsafe checks look at, at one instant of simulation time."""

    now: float
    armed: bool
    in_offboard: bool
    last_offboard: float | None  # sim time of the last offboard setpoint
    last_gcs_heartbeat: float | None
    com_of_loss_t: float
    com_obl_rc_act: int
    com_dl_loss_t: float
    nav_dll_act: int


@dataclass(frozen=True)
class FailsafeEvent:
    reason: str
    action: FailsafeAction


def check_failsafes(i: FailsafeInputs) -> FailsafeEvent | None:
    """The failsafe that should fire now, if any (the caller latches it until disarm)."""
    if not i.armed:
        return None
    if i.in_offboard and (i.last_offboard is None or i.now - i.last_offboard > i.com_of_loss_t):
        return FailsafeEvent("offboard control lost", offboard_loss_action(i.com_obl_rc_act))
    dll = datalink_loss_action(i.nav_dll_act)
    if (
        dll != FailsafeAction.NONE
        and i.last_gcs_heartbeat is not None
        and i.now - i.last_gcs_heartbeat > i.com_dl_loss_t
    ):
        return FailsafeEvent("ground station lost", dll)
    return None
