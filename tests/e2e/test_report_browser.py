"""The HTML report of `swerve metrics --html` in a real headless Chromium: it loads without
console errors, and its screenshot shows the tables and the plots."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
import pytest
from browser_support import Browser
from PIL import Image

from scenarios.cli import main
from tests.scenarios.report_support import synthetic_batch


@pytest.fixture(scope="module")
def browser():
    with Browser() as b:
        yield b


def test_the_error_check_sees_console_errors(browser: Browser, tmp_path: Path) -> None:
    page = tmp_path / "broken.html"
    page.write_text(
        '<!DOCTYPE html><html><body><p>x</p><script>console.error("boom");'
        "undefinedFunction();</script></body></html>"
    )
    errors = browser.load(page.as_uri()).errors
    assert any("boom" in e for e in errors) and len(errors) >= 2, errors


def _region(shot: np.ndarray, box: dict) -> np.ndarray:
    x, y = int(box["x"]), int(box["y"])
    return shot[y : y + int(box["height"]), x : x + int(box["width"])]


def test_report_loads_cleanly_and_shows_tables_and_plots(browser: Browser, tmp_path: Path):
    run = synthetic_batch(tmp_path / "run")
    out = tmp_path / "report.html"
    assert main(["metrics", str(run), "--resamples", "50", "--html", str(out)]) == 0
    page = browser.load(
        out.as_uri(),
        selectors=("table", "img"),
        probe="Array.from(document.images).map(i => [i.complete, i.naturalWidth])",
    )
    assert page.errors == []
    assert page.facts and all(done and width >= 600 for done, width in page.facts)
    shot = np.asarray(Image.open(io.BytesIO(page.screenshot)).convert("RGB")).astype(int)
    (tmp_path / "screenshot.png").write_bytes(page.screenshot)
    assert shot.shape[0] > 900  # the whole page, not one viewport
    assert len(page.boxes["table"]) == 3 and len(page.boxes["img"]) == 1
    for box in page.boxes["table"]:
        cells = _region(shot, box)
        assert cells.size and (cells.sum(axis=2) < 200).mean() > 0.01, "table shows no text"
    plot = _region(shot, page.boxes["img"][0])
    assert plot.shape[0] > 200 and plot.shape[1] > 600
    colours = {tuple(c) for c in plot.reshape(-1, 3)[::7].tolist()}
    assert len(colours) > 50, "the plot is blank"
    assert plot.std() > 20
