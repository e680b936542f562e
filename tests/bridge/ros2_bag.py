"""Reading a flight log's ROS 2 channels as an independent reader does: rosbags, knowing
nothing but the `ros2msg` schemas the file carries."""

from __future__ import annotations

from rosbags.typesys import get_types_from_msg


def types_from_embedded(text: str, name: str) -> dict:
    """rosbags types from a ros2msg schema with its `MSG:` dependency sections."""
    sections = text.split("=" * 80 + "\n")
    types = get_types_from_msg(sections[0], name)
    for section in sections[1:]:
        header, _, body = section.partition("\n")
        dep = header.removeprefix("MSG: ").strip()
        package, short = dep.split("/")
        types.update(get_types_from_msg(body, f"{package}/msg/{short}"))
    return types
