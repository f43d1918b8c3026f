"""`botson see`: find faces in an image, a video or the live camera, and where the neck would aim."""

from __future__ import annotations

import argparse
import json
from typing import Any


def register(subparsers: Any) -> None:
    """Add `botson see`."""
    parser = subparsers.add_parser("see", help="find faces in an image, a video or the camera")
    where = parser.add_mutually_exclusive_group(required=True)
    where.add_argument("--image", help="an image file")
    where.add_argument("--video", help="a video file: one line per frame, with the neck angle")
    where.add_argument("--camera", nargs="?", const="", metavar="URI",
                       help="the live camera (default: eyes.camera, else camera:0)")
    parser.add_argument("--json", action="store_true", help="print JSON")
    parser.add_argument("--detector", choices=["mediapipe", "mediapipe-short", "haar"], help="default: eyes.detector")
    parser.add_argument("--frames", type=int, default=0, help="stop the camera after N frames (0: until Ctrl-C)")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Detect and print; 0 when it ran (whether or not there were faces)."""
    from botson.config import load_config
    from botson.eyes.detectors import make_detector
    from botson.eyes.sources import make_source, read_image, scaled

    overrides = {"eyes.detector": args.detector} if args.detector else {}
    eyes = load_config(getattr(args, "config", None), overrides).eyes
    if args.image:
        image = scaled(read_image(args.image), eyes.width)
    else:
        uri = f"video:{args.video}" if args.video else (args.camera or eyes.camera or "camera:0")
        source = make_source(uri, eyes.width, eyes.fps)
    detector = make_detector(eyes.detector, eyes.min_score)
    try:
        if args.image:
            return _see_image(args, detector, image)
        return _see_frames(args, detector, source, eyes)
    finally:
        detector.close()


def _line(faces: list[Any], ms: float, **more: Any) -> dict[str, Any]:
    """One JSON object: the faces, the detection time, and anything else."""
    return {**more, "faces": [face.rounded() for face in faces], "ms": round(ms, 1)}


def _words(faces: list[Any], ms: float, prefix: str = "") -> str:
    """Faces in words for a person at the terminal."""
    from botson.eyes.faces import describe

    boxes = "  ".join(f"[x={f.x:.2f} y={f.y:.2f} w={f.w:.2f} h={f.h:.2f} score={f.score:.2f}]" for f in faces)
    return f"{prefix}{len(faces)} face(s) in {ms:.1f} ms: {describe(faces)}  {boxes}".rstrip()


def _see_image(args: argparse.Namespace, detector: Any, image: Any) -> int:
    """One image: its faces."""
    from botson.eyes.detectors import detect_timed

    timed = detect_timed(detector, image)
    print(json.dumps(_line(timed.faces, timed.ms)) if args.json else _words(timed.faces, timed.ms))
    return 0


def _see_frames(args: argparse.Namespace, detector: Any, source: Any, eyes: Any) -> int:
    """A video or the camera: faces per frame and the neck angle the tracker would send."""
    from botson.eyes.detectors import detect_timed
    from botson.eyes.track import NeckTracker, TrackSettings

    mount = "body" if args.video else eyes.mount  # a file's camera never turns with the neck
    tracker = NeckTracker(TrackSettings(fov_deg=eyes.fov_deg, mount=mount))
    count = 0
    try:
        while (frame := source.read()) is not None:
            timed = detect_timed(detector, frame.rgb)
            tracker.step(frame.t_s, timed.faces)
            neck = round(tracker.neck_deg, 1)
            if args.json:
                print(json.dumps(_line(timed.faces, timed.ms, t_s=round(frame.t_s, 3), neck_deg=neck)), flush=True)
            else:
                print(_words(timed.faces, timed.ms, f"{frame.t_s:7.2f} s  neck {neck:5.1f}  "), flush=True)
            count += 1
            if args.frames and count >= args.frames:
                break
    finally:
        source.close()
    return 0
