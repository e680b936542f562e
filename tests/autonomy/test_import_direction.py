"""The avoidance stack must fly a real vehicle too: it never imports the simulator.

(Only `autonomy/closed_loop.py`, the in-process test loop, may.)"""

from __future__ import annotations

import ast
from pathlib import Path

import autonomy

STACK = ("mapping", "planners", "gaze", "stack.py")


def test_nothing_in_the_stack_imports_the_simulator():
    root = Path(autonomy.__file__).parent
    offenders = []
    files = [
        p
        for part in STACK
        for p in ((root / part).rglob("*.py") if (root / part).is_dir() else [root / part])
    ]
    for path in files:
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module]
            if any(n == "sitl" or n.startswith("sitl.") for n in names):
                offenders.append(str(path.relative_to(root)))
    assert offenders == []
