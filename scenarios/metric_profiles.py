"""The metric profiles, named in one place: which definitions the difficulty metrics use.

- `default`: the definitions of DESIGN.md (`scenarios/metrics/survivability.py`, ...).
- `reference`: survivability (sparse, dense) and global survivability exactly as the
  paper's code computes them (`scenarios/metrics/reference.py` says how they differ); the
  other metrics are the same under both.

Kept free of heavy imports so that the command line can offer the names.
"""

from __future__ import annotations

DEFAULT_PROFILE = "default"
REFERENCE_PROFILE = "reference"
PROFILES = (DEFAULT_PROFILE, REFERENCE_PROFILE)
