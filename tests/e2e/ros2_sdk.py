"""zenoh-ros2-sdk, the third-party ROS 2-over-Zenoh client, pointed at PX4's own .msg files
(not swerve's), with its session connected to a given loopback port."""

from __future__ import annotations

import shutil
from pathlib import Path
from types import ModuleType

PX4_REFERENCE = Path(__file__).resolve().parents[1] / "fixtures" / "px4-msgs"


def px4_sdk(tmp: Path, port: int) -> ModuleType:
    """The SDK module, its registry reading PX4's files and its session on `port`."""
    import zenoh_ros2_sdk as sdk
    from zenoh_ros2_sdk import message_registry

    target = tmp / "px4_msgs" / "msg"
    target.mkdir(parents=True, exist_ok=True)
    for path in PX4_REFERENCE.glob("*.msg"):
        shutil.copy(path, target / path.name)
    message_registry._registry = message_registry.MessageRegistry(str(tmp))
    if sdk.ZenohSession._instance is not None:
        sdk.ZenohSession._instance.session.close()
        sdk.ZenohSession._instance = None
    sdk.ZenohSession.get_instance("127.0.0.1", port)
    return sdk
