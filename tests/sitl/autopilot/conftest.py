"""Fixtures for the in-process autopilot tests."""

from __future__ import annotations

import pytest
from ap_harness import Harness


@pytest.fixture
def harness() -> Harness:
    return Harness()
