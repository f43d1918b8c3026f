"""Measure the eyes: detectors on the scikit-image scenes, tracking on the synthetic videos, CPU per frame.

`botson eval eyes [--runs 3] [--plot track.png] [--json]`. Times are medians over the runs.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import statistics
import tempfile
import time
from pathlib import Path
from typing import Any

from botson.eyes.detectors import DETECTORS, FaceDetector, make_detector
from botson.eyes.measure import (
    Sample,
    bearing_of,
    follow_two_people,
    settling,
    track_head_view,
    track_source,
)
from botson.eyes.scenes import Scene, face_scenes, hit, no_face_scenes
from botson.eyes.sources import VideoSource
from botson.eyes.synthetic import HOLDS_S, HeadView, face_x_at, write_two_people_video, write_video
from botson.eyes.track import TrackSettings


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of `botson eval eyes`."""
    parser.add_argument("--runs", type=int, default=3, help="repeat each timing this many times (medians)")
    parser.add_argument("--plot", help="write the tracking plot (face against neck over time) to this PNG")
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def score_detector(detector: FaceDetector, scenes: list[Scene], runs: int) -> dict[str, Any]:
    """Faces found, false detections, and the median ms per frame over the runs."""
    found = false_on_faces = false_on_empty = total = 0
    times_ms: list[float] = []
    cpu_ms: list[float] = []
    for scene in scenes:
        for run in range(runs):
            started, cpu0 = time.perf_counter(), time.process_time()
            faces = detector.detect(scene.rgb)
            times_ms.append((time.perf_counter() - started) * 1000)
            cpu_ms.append((time.process_time() - cpu0) * 1000)
            if run:
                continue
            total += len(scene.faces)
            found += sum(any(hit(f, truth) for f in faces) for truth in scene.faces)
            extra = sum(not any(hit(f, truth) for truth in scene.faces) for f in faces)
            false_on_faces += extra if scene.faces else 0
            false_on_empty += extra if not scene.faces else 0
    return {"detector": detector.name, "found": found, "faces": total, "false_on_face_scenes": false_on_faces,
            "false_on_empty_scenes": false_on_empty, "ms_median": round(statistics.median(times_ms), 1),
            "ms_max": round(max(times_ms), 1), "cpu_ms_median": round(statistics.median(cpu_ms), 1)}


def tracking_report(samples: list[Sample], settings: TrackSettings) -> dict[str, Any]:
    """Settle time and reversals per hold, and the loop's cost per frame."""
    holds = []
    for stop_s, until_s in HOLDS_S:
        target = bearing_of(face_x_at(stop_s), settings.fov_deg)  # the same room angle for both mounts
        result = settling(samples, stop_s, until_s, target, settings.dead_band_deg)
        holds.append({"stop_s": stop_s, "settle_s": None if result.settle_s is None else round(result.settle_s, 2),
                      "reversals": result.reversals})
    cpu_ms = statistics.median(s.cpu_ms for s in samples)
    wall_ms = statistics.median(s.wall_ms for s in samples)
    return {"holds": holds, "frames": len(samples), "cpu_ms_per_frame": round(cpu_ms, 1),
            "wall_ms_per_frame": round(wall_ms, 1), "max_fps": round(1000 / wall_ms, 1),
            "cpu_percent_at_10_fps": round(cpu_ms * 10 / 10, 1)}


def plot(runs: dict[str, list[Sample]], settings: TrackSettings, path: str) -> None:
    """Face bearing (true and detected) and the neck angle over time, one panel per camera mount, as a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, panels = plt.subplots(len(runs), 1, figsize=(8, 3.2 * len(runs)), sharex=True)
    for axes, (title, samples) in zip(panels, runs.items(), strict=True):
        times = [s.t_s for s in samples]
        head = title.startswith("camera on the head")
        detected = [float("nan") if s.face_x is None else
                    (s.view_neck_deg if head else 90.0) + (s.face_x - 0.5) * settings.fov_deg for s in samples]
        axes.plot(times, [bearing_of(face_x_at(t), settings.fov_deg) for t in times], "k--", lw=1, label="face (truth)")
        axes.plot(times, detected, ".", ms=3, color="tab:orange", label="face (detected)")
        axes.plot(times, [s.neck_deg for s in samples], "-", color="tab:blue", lw=2, label="neck sent")
        axes.set_ylabel("angle (deg, 90 = ahead)")
        axes.set_title(title)
        axes.legend(loc="lower right")
    panels[-1].set_xlabel("time (s)")
    figure.tight_layout()
    figure.savefig(path, dpi=120)
    plt.close(figure)


async def live_loop(video: Path, fps: float = 10.0) -> dict[str, Any]:
    """The real run-time loop (Eyes, sim body, tracking on) over the video at eyes.fps: frames/s and CPU share."""
    from botson.body.sim import SimBody
    from botson.config import EyesConfig
    from botson.events import EventBus
    from botson.eyes.eyes import Eyes

    bus = EventBus()
    config = EyesConfig(camera=f"video:{video}", track=True, mount="body", fps=fps)
    eyes = Eyes(config, bus, SimBody(bus))
    frames: list[float] = []
    eyes.listeners.append(lambda t_s, faces: frames.append(time.perf_counter()))
    await eyes.start()
    cpu0, wall0 = time.process_time(), time.perf_counter()
    await asyncio.wait_for(eyes.finished(), timeout=600)
    cpu_s, wall_s = time.process_time() - cpu0, time.perf_counter() - wall0
    await eyes.close()
    return {"fps_target": fps, "fps": round((len(frames) - 1) / (frames[-1] - frames[0]), 1),
            "cpu_percent": round(100 * cpu_s / wall_s, 1)}


def measure(runs: int, plot_path: str | None = None) -> dict[str, Any]:
    """Every measurement of the eyes."""
    scenes = face_scenes() + no_face_scenes()
    table = []
    for name in DETECTORS:
        detector = make_detector(name)
        table.append(score_detector(detector, scenes, runs))
        detector.close()
    settings = TrackSettings(mount="body")
    detector = make_detector("mediapipe")
    with tempfile.TemporaryDirectory() as folder:
        video = write_video(Path(folder) / "face-moving.avi")
        reports = [tracking_report(samples := track_source(VideoSource(str(video)), detector, settings), settings)
                   for _ in range(runs)]
        live = [asyncio.run(live_loop(video)) for _ in range(runs)]
        two = follow_two_people(write_two_people_video(Path(folder) / "two-people.avi"), detector, settings)
    head_settings = TrackSettings(mount="head")
    head_samples = track_head_view(HeadView(head_settings.fov_deg), detector, head_settings)
    head = tracking_report(head_samples, head_settings)
    detector.close()
    if plot_path:
        plot({"camera fixed on the body: the synthetic video": samples,
              "camera on the head: the same scene, the view following the neck (closed loop)": head_samples},
             settings, plot_path)
    best = sorted(reports, key=lambda r: r["cpu_ms_per_frame"])[len(reports) // 2]
    live_median = sorted(live, key=lambda r: r["cpu_percent"])[len(live) // 2]
    return {"detectors": table, "tracking": best, "tracking_head": head, "live_loop": live_median, "two_people": two,
            "runs": runs}


def run(args: argparse.Namespace) -> int:
    """Print the detector table and the tracking numbers."""
    result = measure(max(1, args.runs), args.plot)
    if args.json:
        print(json.dumps(result))
        return 0
    print(f"{'detector':16} {'found':>7} {'false (faces)':>14} {'false (empty)':>14} {'ms median':>10} {'ms max':>7}"
          f" {'CPU ms median':>14}")
    for row in result["detectors"]:
        print(f"{row['detector']:16} {row['found']:>3}/{row['faces']:<3} {row['false_on_face_scenes']:>14} "
              f"{row['false_on_empty_scenes']:>14} {row['ms_median']:>10} {row['ms_max']:>7} {row['cpu_ms_median']:>14}")
    track = result["tracking"]
    for mount, report in (("body", track), ("head", result["tracking_head"])):
        for hold in report["holds"]:
            print(f"tracking, camera on the {mount}: face stopped at {hold['stop_s']} s: neck settled in "
                  f"{hold['settle_s']} s, {hold['reversals']} reversal(s) after")
    print(f"loop: {track['cpu_ms_per_frame']} ms CPU a frame ({track['cpu_percent_at_10_fps']} % of a core at 10 fps), "
          f"up to {track['max_fps']} frames/s")
    live = result["live_loop"]
    print(f"live loop (Eyes + tracking + sim body at {live['fps_target']:g} frames/s): {live['fps']} frames/s, "
          f"{live['cpu_percent']} % of one core (whole process)")
    two = result["two_people"]
    print(f"two people: the first followed in {two['first_followed']}/{two['frames_with_both']} frames with someone "
          f"nearer beside them; the newcomer followed {two['newcomer_taken_after_s']} s after the first left")
    if args.plot:
        print(f"plot: {args.plot}")
    return 0
