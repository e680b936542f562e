"""The batch runner's side of `swerve fly --serve`: call `/swerve/autonomy/mission`, wait for
the mission's `/swerve/autonomy/result`, and see from the service's `SS` token that the
server is up."""

from __future__ import annotations

import threading
import time
from collections import OrderedDict
from collections.abc import Callable
from typing import Any

from autonomy.mission import Mission, result_report
from bridge.errors import SwerveError
from bridge.ros2 import topics
from bridge.ros2.rmw import RosNode
from bridge.ros2.services import ServiceClient, server_alive
from bridge.ros2.swerve import vehicle_graph
from bridge.ros2.topics import Graph

NODE_NAME = "swerve_mission_client"
ALIVE_CHECK_PERIOD = 0.5  # s between checks that the flying processes still run
ANSWER_TIMEOUT_S = 5.0  # a request is answered at once (accepted or why not)
KEPT_RESULTS = 16  # results of missions nobody waits for (yet), newest kept


class MissionClient:
    """Missions to one vehicle's mission server, with the results subscribed once."""

    def __init__(self, session: Any, vehicle: str | Graph) -> None:
        self.graph = vehicle_graph(vehicle)
        self._session = session
        self._node = RosNode(session, self.graph, NODE_NAME)
        self._client = ServiceClient(self._node, topics.MISSION)
        self.name = self._client.name
        self._results: OrderedDict[str, dict] = OrderedDict()
        self._arrived = threading.Condition()
        self._node.subscription(topics.MISSION_RESULT, self._on_result)

    def _on_result(self, message: Any) -> None:
        with self._arrived:
            self._results[message.id] = result_report(message)
            while len(self._results) > KEPT_RESULTS:
                self._results.popitem(last=False)
            self._arrived.notify_all()

    def alive(self, timeout: float = 0.5) -> bool:
        """True if a mission server of this vehicle shows its `SS` token."""
        return server_alive(self._session, self.graph, topics.MISSION, timeout)

    def fly(
        self, mission: Mission, timeout: float, alive: Callable[[], bool] | None = None
    ) -> dict:
        """Have the server fly `mission`; its result report (outcome, time_s, ...).

        `alive`: the caller's check that the processes flying it still run, so a dead one
        fails the mission at once instead of after `timeout`."""
        response = self._client.call(mission.to_request(), ANSWER_TIMEOUT_S)
        if not response.accepted:
            raise SwerveError(response.message)
        deadline = time.monotonic() + timeout
        with self._arrived:
            while response.id not in self._results:
                left = deadline - time.monotonic()
                if left <= 0:
                    raise SwerveError(
                        f"{self.name}: mission {response.id} not finished in {timeout:g} s"
                    )
                self._arrived.wait(min(left, ALIVE_CHECK_PERIOD))
                if alive is not None and not alive():
                    raise SwerveError(
                        f"{self.name}: mission {response.id}: a process flying it exited"
                    )
            return self._results.pop(response.id)

    def close(self) -> None:
        self._client.close()
        self._node.close()


def request_mission(
    session: Any,
    vehicle: str | Graph,
    mission: Mission,
    timeout: float,
    alive: Callable[[], bool] | None = None,
) -> dict:
    """Fly one mission on a client of its own (`MissionClient.fly`)."""
    client = MissionClient(session, vehicle)
    try:
        return client.fly(mission, timeout, alive)
    finally:
        client.close()
