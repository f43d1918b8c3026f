"""Face detection on scikit-image photos, and `botson see` on images, videos and a missing camera."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from botson.cli.main import main
from botson.eyes.detectors import FaceDetector
from botson.eyes.faces import Face, describe
from botson.eyes.scenes import face_scenes, hit, no_face_scenes
from botson.eyes.sources import FolderSource


def test_mediapipe_finds_every_face_of_the_set_and_none_where_there_is_none(detector: FaceDetector) -> None:
    for scene in face_scenes():
        found = detector.detect(scene.rgb)
        assert all(any(hit(f, truth) for f in found) for truth in scene.faces), scene.name
        assert len(found) == len(scene.faces), scene.name
    for scene in no_face_scenes():
        assert detector.detect(scene.rgb) == [], scene.name


def test_describe_says_how_many_and_where_from_the_robot() -> None:
    left = Face(x=0.2, y=0.5, w=0.2, h=0.2, score=0.9)
    far_right = Face(x=0.8, y=0.5, w=0.05, h=0.05, score=0.9)
    assert describe([left]) == "one person in front of you to your left"
    assert describe([left, far_right]) == "two people in front of you, the nearest to your left"
    assert describe([]) == "nobody is in front of you"


def _astronaut_jpeg(tmp_path: Path) -> Path:
    """The astronaut photo written as a JPEG file."""
    import cv2
    from skimage import data

    path = tmp_path / "astronaut.jpg"
    cv2.imwrite(str(path), cv2.cvtColor(data.astronaut(), cv2.COLOR_RGB2BGR))
    return path


def test_see_image_json_gives_face_centres_and_sizes_as_fractions(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["see", "--image", str(_astronaut_jpeg(tmp_path)), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) == {"faces", "ms"} and len(out["faces"]) == 1
    face = out["faces"][0]
    assert set(face) == {"x", "y", "w", "h", "score"}
    assert 0.38 < face["x"] < 0.5 and 0.15 < face["y"] < 0.3 and 0.15 < face["w"] < 0.25 and face["score"] > 0.6


def test_see_video_json_prints_a_line_per_frame_with_the_neck_angle(face_video: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["see", "--video", str(face_video), "--json"]) == 0
    lines = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert len(lines) > 100
    assert all({"t_s", "faces", "ms", "neck_deg"} <= set(line) for line in lines)
    assert lines[0]["neck_deg"] < 90 < lines[60]["neck_deg"], "face on the left, then on the right"


@pytest.mark.parametrize(("args", "words"), [
    (["--image", "{tmp}/nothing.png"], "no such image file"),
    (["--image", "{tmp}/text.png"], "not an image"),
    (["--video", "{tmp}/text.png"], "not a video"),
    (["--camera", "camera:57"], "no camera at /dev/video57"),
    (["--camera", "webcam"], "allowed values are"),
])
def test_bad_input_is_one_line_naming_it(tmp_path: Path, capsys: pytest.CaptureFixture[str], args: list[str], words: str) -> None:
    (tmp_path / "text.png").write_text("not a picture")
    assert main(["see", *[a.format(tmp=tmp_path) for a in args]]) != 0
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and words in err, err


def test_a_folder_source_skips_files_that_do_not_decode(tmp_path: Path) -> None:
    _astronaut_jpeg(tmp_path)
    (tmp_path / "broken.png").write_bytes(b"\x89PNG not really")
    source = FolderSource(str(tmp_path))
    frames = [source.read(), source.read()]
    assert frames[0] is not None and frames[0].rgb.shape[1] == 320 and frames[1] is None
    assert source.skipped == ["broken.png"]


def test_a_looping_video_is_a_camera_that_never_ends(face_video: Path) -> None:
    from botson.eyes.sources import make_source

    once, looping = make_source(f"video:{face_video}"), make_source(f"video:{face_video}?loop")
    count = 0
    while once.read() is not None:
        count += 1
    assert all(looping.read() is not None for _ in range(count + 20))
