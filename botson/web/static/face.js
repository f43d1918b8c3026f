"use strict";
/*
 * Botson's face on the page (face.kind = "web"): the same face as botson/face/draw.py,
 * drawn on a canvas every animation frame. The sentiment shapes the eyes and the mouth,
 * the eyes blink every 2 to 6 s, and the mouth moves while the robot speaks
 * (audio_started .. audio_ended), following the loudness audio_started carries; the eyes look
 * where the camera sees the nearest person ("faces" events). FaceView.handle(event) takes the page's bus events.
 */

const FACE_BLINK_MS = 150;
const FACE_SYLLABLE_HZ = 4;
const FACE_LOUDNESS_FRAME_MS = 50;
const FACE_GAZE_SHIFT = 0.08; // botson/face/draw.py GAZE_SHIFT // botson.events.LOUDNESS_FRAME_MS
const FACE_MOUTH_CURVE = { happy: 1, greeting: 0.7, dance: 1, sad: -0.8, serious: 0, neutral: 0.2 };

class FaceView {
  constructor(canvas) {
    this.canvas = canvas;
    this.pen = canvas.getContext("2d");
    this.expression = "neutral";
    this.speakingSinceMs = null;
    this.loudness = [];
    this.gazeX = 0;
    this.nextBlinkMs = performance.now() + 2000 + Math.random() * 4000;
    this.frames = 0;
    canvas.hidden = false;
    requestAnimationFrame((t) => this.tick(t));
  }

  handle(event) {
    if (event.kind === "sentiment_known") this.expression = event.sentiment;
    if (event.kind === "audio_started") {
      this.speakingSinceMs = performance.now();
      this.loudness = event.loudness || [];
    }
    if (event.kind === "audio_ended") this.speakingSinceMs = null;
    if (event.kind === "faces") this.gazeX = event.count ? 2 * event.x - 1 : 0;
  }

  tick(nowMs) {
    this.draw(nowMs);
    this.frames += 1;
    requestAnimationFrame((t) => this.tick(t));
  }

  eyesOpen(nowMs) {
    if (nowMs > this.nextBlinkMs + FACE_BLINK_MS) this.nextBlinkMs = nowMs + 2000 + Math.random() * 4000;
    return nowMs < this.nextBlinkMs;
  }

  mouthOpen(nowMs) {
    if (this.speakingSinceMs === null) return 0;
    if (this.loudness.length) {
      const index = Math.floor((nowMs - this.speakingSinceMs) / FACE_LOUDNESS_FRAME_MS);
      return index < this.loudness.length ? this.loudness[index] : 0;
    }
    const s = Math.sin((2 * Math.PI * FACE_SYLLABLE_HZ * (nowMs - this.speakingSinceMs)) / 1000);
    return 0.5 + 0.4 * s * s;
  }

  draw(nowMs) {
    const { width, height } = this.canvas;
    const pen = this.pen;
    pen.fillStyle = "#111";
    pen.fillRect(0, 0, width, height);
    pen.fillStyle = pen.strokeStyle = "#eef";
    pen.lineWidth = Math.max(2, height / 30);
    const radius = height * 0.16;
    const shift = -this.gazeX * width * FACE_GAZE_SHIFT; // the robot's right is the viewer's left
    for (const side of [-1, 1]) this.eye(width / 2 + side * width * 0.2 + shift, height * 0.35, radius, side, nowMs);
    this.mouth(width / 2, height * 0.75, width * 0.14, this.mouthOpen(nowMs) * height * 0.18, height);
  }

  eye(cx, cy, r, side, nowMs) {
    const pen = this.pen;
    pen.beginPath();
    if (!this.eyesOpen(nowMs)) {
      pen.moveTo(cx - r, cy);
      pen.lineTo(cx + r, cy);
      pen.stroke();
      return;
    }
    if (this.expression === "happy" || this.expression === "dance") {
      pen.arc(cx, cy, r, Math.PI, 2 * Math.PI);
      pen.stroke();
      return;
    }
    pen.arc(cx, cy, r, 0, 2 * Math.PI);
    pen.fill();
    if (this.expression !== "sad" && this.expression !== "serious") return;
    const outerLow = (this.expression === "sad") === (side === -1);
    const [dropLeft, dropRight] = outerLow ? [r * 1.1, 0] : [0, r * 1.1];
    const top = cy - r - 2;
    pen.fillStyle = "#111";
    pen.beginPath();
    pen.moveTo(cx - r - 1, top);
    pen.lineTo(cx + r + 1, top);
    pen.lineTo(cx + r + 1, top + dropRight);
    pen.lineTo(cx - r - 1, top + dropLeft);
    pen.fill();
    pen.fillStyle = "#eef";
  }

  mouth(cx, cy, half, openPx, height) {
    const pen = this.pen;
    pen.beginPath();
    if (openPx >= 2) {
      pen.ellipse(cx, cy, half / 2, openPx / 2, 0, 0, 2 * Math.PI);
      pen.fill();
      return;
    }
    const bend = (FACE_MOUTH_CURVE[this.expression] ?? 0) * height * 0.08;
    pen.moveTo(cx - half, cy);
    pen.quadraticCurveTo(cx, cy + 2 * bend, cx + half, cy);
    pen.stroke();
  }
}
