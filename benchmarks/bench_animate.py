"""`swerve analyze --animate` on an 80 s flight: render time, GIF length and size.

The flight is the scripted 80 s flight of `bench_recorder` (truth, scans, plans and PX4
topics of the default world). Its first contact comes early, and the animation stops at the
outcome, so the report is given the log's end as a timeout: the longest playback there is.
Baseline in the same run: the static `--plot` PNG of the same log. Targets: under 30 s to
render, at most about 10 s of GIF, under 5 MB.
"""

from __future__ import annotations

import dataclasses
import tempfile
import time
from pathlib import Path

from PIL import Image

from benchmarks.bench_recorder import flight_log
from scenarios.analyze import analyze, window_start
from scenarios.analyze_plot import plot_flight
from scenarios.animate import animate_flight
from scenarios.flight_log import load_flight


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        directory = Path(tmp)
        path = flight_log(directory)
        t0 = time.perf_counter()
        log = load_flight(path, scans=True)
        first = analyze(log)
        end = float(log.t[-1])
        report = dataclasses.replace(
            first, outcome="timeout", outcome_time_s=end, time_s=end - window_start(log)
        )
        loaded = time.perf_counter() - t0
        t0 = time.perf_counter()
        plot_flight(log, report, directory / "flight.png")
        png = time.perf_counter() - t0
        t0 = time.perf_counter()
        gif = animate_flight(log, report, directory / "flight.gif")
        rendered = time.perf_counter() - t0
        with Image.open(gif) as image:
            frames = image.n_frames
            length = 0.0
            for k in range(frames):
                image.seek(k)
                length += image.info["duration"] / 1000.0
        size = gif.stat().st_size / 1e6
        flight = float(log.t[-1] - log.t[0])
        print(
            f"animate: {flight:.0f} s flight log, {report.time_s:.0f} s played back, loaded "
            f"with scans in {loaded:.2f} s"
        )
        print(
            f"  GIF {rendered:.1f} s to render (target < 30 s; {rendered / png:.1f}x the "
            f"static PNG's {png:.2f} s), {frames} frames, {length:.1f} s long (target ~10 s), "
            f"{size:.2f} MB (target < 5 MB)"
        )


if __name__ == "__main__":
    main()
