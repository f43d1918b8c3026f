"""The page's camera: whether it is on, and a preview of the latest frame with the face boxes (memory only)."""

from __future__ import annotations

from typing import Any

from fastapi import FastAPI, HTTPException, Response


def camera_state(robot: Any) -> str:
    """'on' while frames are taken, 'off' when the camera is set but not taking any, 'none' when not set."""
    eyes = getattr(robot, "eyes", None)
    if eyes is None:
        return "none"
    return "on" if eyes.camera_on else "off"


def preview_jpeg(eyes: Any) -> bytes | None:
    """The latest frame with a box round each face, as JPEG bytes (never written anywhere)."""
    import cv2

    from botson.eyes.vision import jpeg_of

    frame = eyes.frame
    if frame is None:
        return None
    image = frame.rgb.copy()
    height, width = image.shape[:2]
    for face in eyes.faces:
        top_left = (round((face.x - face.w / 2) * width), round((face.y - face.h / 2) * height))
        bottom_right = (round((face.x + face.w / 2) * width), round((face.y + face.h / 2) * height))
        cv2.rectangle(image, top_left, bottom_right, (0, 220, 0), 2)
    return jpeg_of(image)


def add_camera_routes(app: FastAPI, robot: Any) -> None:
    """GET /api/camera.jpg: the preview (404 while the camera is off or not set)."""

    @app.get("/api/camera.jpg")
    async def camera_preview() -> Response:
        eyes = getattr(robot, "eyes", None)
        jpeg = preview_jpeg(eyes) if eyes is not None and eyes.camera_on else None
        if jpeg is None:
            raise HTTPException(404, "the camera is off (set eyes.camera to turn it on)")
        return Response(jpeg, media_type="image/jpeg", headers={"Cache-Control": "no-store"})
