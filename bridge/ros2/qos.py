"""ROS 2 QoS profiles and rmw_zenoh's encoding of them in liveliness tokens.

rmw_zenoh writes a QoS as `<reliability>:<durability>:<history>,<depth>:<deadline s>,<ns>:
<lifespan s>,<ns>:<liveliness>,<lease s>,<ns>`, leaving empty every value equal to its
default profile (RELIABLE, VOLATILE, KEEP_LAST 10, infinite durations, AUTOMATIC), so the
default profile is `::,:,:,:,,`. Enum values are rmw's: reliability 1 reliable / 2 best
effort, durability 1 transient local / 2 volatile, history 1 keep last / 2 keep all.
"""

from __future__ import annotations

from dataclasses import dataclass

RELIABILITY_RELIABLE, RELIABILITY_BEST_EFFORT = 1, 2
DURABILITY_TRANSIENT_LOCAL, DURABILITY_VOLATILE = 1, 2
HISTORY_KEEP_LAST, HISTORY_KEEP_ALL = 1, 2


@dataclass(frozen=True)
class Qos:
    reliability: int = RELIABILITY_RELIABLE
    durability: int = DURABILITY_VOLATILE
    history: int = HISTORY_KEEP_LAST
    depth: int = 10

    def encode(self) -> str:
        """The token form; deadline, lifespan and liveliness stay at their defaults."""
        default = Qos()
        rel = "" if self.reliability == default.reliability else str(self.reliability)
        dur = "" if self.durability == default.durability else str(self.durability)
        hist = "" if self.history == default.history else str(self.history)
        depth = "" if self.depth == default.depth else str(self.depth)
        return f"{rel}:{dur}:{hist},{depth}:,:,:,,"


RELIABLE = Qos()
SENSOR = Qos(RELIABILITY_BEST_EFFORT, DURABILITY_VOLATILE, HISTORY_KEEP_LAST, 5)
# PX4's bridge publishes best effort, and its ROS 2 examples subscribe with the sensor-data
# profile; swerve keeps no publication cache, so it announces VOLATILE rather than promise
# late joiners a history it does not serve.
FMU_OUT = SENSOR
FMU_IN = Qos(RELIABILITY_BEST_EFFORT, DURABILITY_VOLATILE, HISTORY_KEEP_LAST, 1)
# rmw's services default (rmw_qos_profile_services_default): reliable, volatile, keep last 10
SERVICES = Qos()
