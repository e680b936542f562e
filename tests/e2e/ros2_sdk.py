"""zenoh-ros2-sdk, the third-party ROS 2-over-Zenoh client, pointed at interface files that
are not swerve's code (PX4's own .msg files, or the .srv files a ROS 2 workspace builds
from), with its session connected to a given loopback port."""

from __future__ import annotations

import shutil
from collections.abc import Iterable
from pathlib import Path
from types import ModuleType

PX4_REFERENCE = Path(__file__).resolve().parents[1] / "fixtures" / "px4-msgs"


def px4_sdk(tmp: Path, port: int) -> ModuleType:
    """The SDK module, its registry reading PX4's files and its session on `port`."""
    return sdk_with(tmp, port, "px4_msgs/msg", PX4_REFERENCE.glob("*.msg"))


def sdk_with(tmp: Path, port: int, folder: str, files: Iterable[Path]) -> ModuleType:
    """The SDK module, its registry reading `files` as `folder` (`pkg/msg` or `pkg/srv`),
    its one session (the SDK keeps a singleton) reopened on `port`."""
    import zenoh_ros2_sdk as sdk
    from zenoh_ros2_sdk import message_registry

    target = tmp / folder
    target.mkdir(parents=True, exist_ok=True)
    for path in files:
        shutil.copy(path, target / path.name)
    message_registry._registry = message_registry.MessageRegistry(str(tmp))
    if sdk.ZenohSession._instance is not None:
        sdk.ZenohSession._instance.session.close()
        sdk.ZenohSession._instance = None
    sdk.ZenohSession.get_instance("127.0.0.1", port)
    return sdk
