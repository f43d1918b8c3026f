"use strict";
/*
 * Botson's body, drawn from servo angles (degrees, 90 = rest) as SVG transforms.
 *
 * Each joint is one <g id="joint-NAME">. Arms swing from the shoulder and feet
 * tilt at the ankle in the picture's plane: rotate(sign * (deg - 90) px py).
 * A leg's servo turns the leg about the vertical, which shows as the sole
 * turning on the floor: rotate(sign * (deg - 90)). The neck turns the head,
 * which shows as the face sliding round it: translate(R sin t 0) scale(cos t 1).
 * Left/right servos face each other on an Otto body, so one sign per joint
 * keeps a mirrored gesture mirrored in the drawing. Seen from the front, the
 * robot's right is the viewer's left: a neck above 90 looks to the robot's
 * right (towards the arm the greeting raises), an arm moving away from 90
 * rises outwards.
 */

const JOINTS = ["left_foot", "right_foot", "left_leg", "right_leg", "left_arm", "right_arm", "neck"];
const REST_DEG = 90;
const FACE_RADIUS_PX = 60;
const MAX_GLIDE_MS = 400;

const JOINT_DRAWING = {
  left_foot: { kind: "tilt", sign: 1, pivot: [232, 390] },
  right_foot: { kind: "tilt", sign: 1, pivot: [168, 390] },
  left_leg: { kind: "turn", sign: 1 },
  right_leg: { kind: "turn", sign: 1 },
  left_arm: { kind: "tilt", sign: 1, pivot: [282, 200] },
  right_arm: { kind: "tilt", sign: 1, pivot: [118, 200] },
  neck: { kind: "face", sign: -1 },
};

function round2(x) {
  return Math.round(x * 100) / 100;
}

/* The SVG transform that shows one joint at an angle. */
function jointTransform(joint, deg) {
  const drawing = JOINT_DRAWING[joint];
  const turnDeg = drawing.sign * (deg - REST_DEG);
  if (drawing.kind === "tilt") {
    return `rotate(${round2(turnDeg)} ${drawing.pivot[0]} ${drawing.pivot[1]})`;
  }
  if (drawing.kind === "turn") {
    return `rotate(${round2(turnDeg)})`;
  }
  const rad = (turnDeg * Math.PI) / 180;
  return `translate(${round2(FACE_RADIUS_PX * Math.sin(rad))} 0) scale(${round2(Math.cos(rad))} 1)`;
}

/* Glides the drawing from the pose shown towards each pose received. */
class RobotView {
  constructor(svg) {
    this.elements = {};
    for (const joint of JOINTS) this.elements[joint] = svg.querySelector(`#joint-${joint}`);
    this.shown = Object.fromEntries(JOINTS.map((j) => [j, REST_DEG]));
    this.from = { ...this.shown };
    this.to = { ...this.shown };
    this.startMs = 0;
    this.glideMs = 0;
    this.lastPoseAtMs = null;
    this.draw();
    requestAnimationFrame((t) => this.tick(t));
  }

  /* A pose arrived: glide to it over the time since the previous pose (the sender's rhythm). */
  setPose(anglesDeg, atMs) {
    const gap = this.lastPoseAtMs === null ? 0 : atMs - this.lastPoseAtMs;
    this.lastPoseAtMs = atMs;
    this.from = { ...this.shown };
    this.to = { ...this.to, ...anglesDeg };
    this.startMs = performance.now();
    this.glideMs = Math.min(Math.max(gap, 0), MAX_GLIDE_MS);
    if (this.glideMs === 0) this.advance(this.startMs);
  }

  advance(nowMs) {
    // rAF's time is the frame's start, which may come before the pose arrived: clamp to [0, 1]
    const f = this.glideMs > 0 ? Math.min(Math.max((nowMs - this.startMs) / this.glideMs, 0), 1) : 1;
    for (const joint of JOINTS) {
      this.shown[joint] = this.from[joint] + (this.to[joint] - this.from[joint]) * f;
    }
    this.draw();
  }

  tick(nowMs) {
    this.advance(nowMs);
    requestAnimationFrame((t) => this.tick(t));
  }

  draw() {
    for (const joint of JOINTS) {
      const el = this.elements[joint];
      if (el) el.setAttribute("transform", jointTransform(joint, this.shown[joint]));
    }
  }
}

window.BotsonRobot = { JOINTS, RobotView, jointTransform };
