"""`/swerve/sim/reset` called by a third-party ROS 2-over-Zenoh client (zenoh-ros2-sdk) on a
running `swerve sitl` (instance 35, namespace /px4_35), as a ROS 2 node would call it.

The SDK reads only the interface's `.srv` file (what a ROS 2 workspace builds from), makes
its own type hash, key, attachment and `SC` token, and finds the server by its `SS` token in
the graph. A reset must take, a scenario that cannot be built must be refused in the
response, and the simulator must fly on in the world of the last reset that took.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

from fly_support import watch_truth
from ros2_sdk import sdk_with
from sitl_support import ROOT, running_sitl

INSTANCE, GCS_PORT, PORT = 35, 14735, 17535
NS = f"/px4_{INSTANCE}"
SRV_DIR = ROOT / "bridge" / "schemas" / "msg" / "swerve_msgs" / "srv"


def _sdk(tmp: Path):
    """The SDK, its registry reading swerve_msgs' .srv files, its session on the SITL's hub."""
    return sdk_with(tmp, PORT, "swerve_msgs/srv", SRV_DIR.glob("*.srv"))


def test_a_third_party_client_resets_the_sitl_over_its_ros2_service(tmp_path) -> None:
    endpoint = f"tcp/127.0.0.1:{PORT}"
    with running_sitl(INSTANCE, GCS_PORT, "--zenoh", endpoint, timeout=120):
        sdk = _sdk(tmp_path)
        from zenoh_ros2_sdk.discovery import get_service_info

        deadline = time.monotonic() + 20.0
        info = None
        while info is None or info.server_count == 0:
            assert time.monotonic() < deadline, "no SS token of /px4_35/swerve/sim/reset"
            info = get_service_info(
                f"{NS}/swerve/sim/reset", router_port=PORT, timeout=1.0, verbose=True
            )
        assert info.service_types == ["swerve_msgs/srv/Reset"]
        (server,) = info.servers
        assert server.node_namespace == NS and server.node_name == "swerve_perception"
        client = sdk.ROS2ServiceClient(
            f"{NS}/swerve/sim/reset", "swerve_msgs/srv/Reset", namespace=NS,
            router_port=PORT, timeout=30.0,
        )  # fmt: skip
        assert server.type_hash == client.type_hash  # the SDK's own hash of the .srv
        session, sub, truth = watch_truth(endpoint, f"v{INSTANCE}")
        try:
            three = {"obstacles": {"random": {"count": 3, "radius": 1.0}}}
            response = client.call(scenario=json.dumps(three))
            assert response is not None and response.success, response
            assert "\n" not in response.message
            start = time.monotonic()
            while not truth.messages or len(truth.messages[-1].obstacle_radii) != 3:
                assert time.monotonic() - start < 20.0, "the reset did not take"
                time.sleep(0.1)
            refused = client.call(scenario=json.dumps({"map": {"size": [1e7, 1e7]}}))
            assert refused is not None and not refused.success
            assert refused.message.startswith("/swerve/sim/reset: ") and "size" in refused.message
            before = len(truth.messages)
            while len(truth.messages) < before + 5:
                assert time.monotonic() - start < 40.0, "the SITL stopped after a refused reset"
                time.sleep(0.1)
            assert len(truth.messages[-1].obstacle_radii) == 3  # the world it had
        finally:
            client.close()
            sub.close()
            session.close()
