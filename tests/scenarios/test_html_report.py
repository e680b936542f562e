"""`swerve metrics DIR --html`: one self-contained page, its tables and its intervals."""

from __future__ import annotations

import base64
import io
import re
import sys
import warnings
from pathlib import Path

import numpy as np
from PIL import Image

sys.path.insert(0, str(Path(__file__).resolve().parent))
from report_support import synthetic_batch

from scenarios.cli import main
from scenarios.evaluation import sampling_ceiling
from scenarios.table import PUBLISHED


def _images(page: str) -> list[Image.Image]:
    sources = re.findall(r'<img[^>]* src="([^"]+)"', page)
    assert sources and all(s.startswith("data:image/png;base64,") for s in sources)
    return [Image.open(io.BytesIO(base64.b64decode(s.split(",", 1)[1]))) for s in sources]


def test_html_report_is_one_self_contained_page(tmp_path: Path, capsys) -> None:
    run = synthetic_batch(tmp_path / "run")
    out = tmp_path / "report.html"
    assert main(["metrics", str(run), "--resamples", "50", "--html", str(out)]) == 0
    assert f"report in {out}" in capsys.readouterr().out
    page = out.read_text()
    # nothing fetched from anywhere: no scripts, no links, no external sources
    assert "<script" not in page and "http://" not in page and "https://" not in page
    assert not re.search(r'(src|href)="(?!data:)', page)
    images = _images(page)
    assert images[0].size[0] >= 600 and len(np.unique(np.asarray(images[0].convert("L")))) > 20
    for needle in ("survivability (sparse)", "95% CI", "fullrange+local_primitives",
                   "finean+global_primitives", "success [95% Wilson]", "paper SRCC / CV",
                   "swerve version", "tiny", "metrics wall time", "1 and 2 sigma"):  # fmt: skip
        assert needle in page, needle
    # the paper's rate stands beside this batch's for the combinations it published
    row = re.search(r"<tr><td>finean\+global_primitives</td>(.*?)</tr>", page).group(1)
    assert f"<td>{PUBLISHED['finean+global_primitives'][0]:.3f}</td>" in row
    assert "<td>72</td>" in row  # 12 maps x 6 trials of that combination
    text = re.sub(r'src="data:[^"]*"', "", page)
    assert not re.search(r"\bnan\b", text, re.IGNORECASE)


def test_html_report_unwritable_is_a_one_line_error(tmp_path: Path, capsys) -> None:
    run = synthetic_batch(tmp_path / "run")
    out = tmp_path / "missing" / "report.html"
    assert main(["metrics", str(run), "--resamples", "0", "--no-plots", "--html", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "--html" in err and "cannot write" in err
    assert not out.parent.exists()


def test_tiny_batches_print_no_nan_and_raise_no_warning(tmp_path: Path, capsys) -> None:
    """Four maps, one per difficulty group: CV is undefined, said once, never 'nan'."""
    data = {
        "name": "four",
        "base": {"obstacles": {"random": {"radius": 1.0}}},
        "grid": {"obstacles.random.count": [10, 30], "obstacles.random.speed": [2.0, 6.0]},
        "seeds": 1,
        "trials": {"start_goal": "grid3x3", "max_speed": [4.0], "per_map": 6},
        "combinations": [{"planner": "local_primitives", "gaze": "fullrange"}],
    }
    run = synthetic_batch(tmp_path / "run", data)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert main(["metrics", str(run), "--resamples", "20", "--no-plots"]) == 0
        survivability = np.array([2.0, 5.0, 8.0, 11.0])
        success = np.array([[0.1], [0.4], [0.6], [0.9]])
        assert np.isnan(sampling_ceiling(survivability, success, 6)[1])  # no warning either
    out = capsys.readouterr().out
    assert "nan" not in out.lower()
    assert out.count("undefined for a group of one map") == 1
    surv = next(line for line in out.splitlines() if line.startswith("survivability (sparse)"))
    assert surv.split()[-3] == "-"  # the CV column, before "0.60 ms"
