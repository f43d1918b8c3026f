"use strict";
/*
 * The live page: bus events over the WebSocket drive the drawing, the
 * conversation and the timing strip; the controls POST to /api.
 */

const TIMING_KEYS = [
  ["speech_end_detected", "end of speech"],
  ["transcript_ready", "transcript"],
  ["first_token", "first token"],
  ["sentiment_known", "sentiment"],
  ["first_audio", "first audio"],
  ["turn_done", "done"],
];
const RECONNECT_MS = 1000;

const $ = (id) => document.getElementById(id);
const view = new window.BotsonRobot.RobotView($("robot"));
const turns = new Map();
const timings = [];
let conversationNo = 0;

function el(tag, className, text) {
  const node = document.createElement(tag);
  if (className) node.className = className;
  if (text !== undefined) node.textContent = text;
  return node;
}

function setStatus(text) {
  $("status").textContent = text;
}

function notify(text) {
  const notice = $("notice");
  notice.textContent = text;
  notice.hidden = !text;
}

/* POST to the API; a refusal is shown on the page, never thrown. */
async function post(path, body) {
  const options = { method: "POST", headers: { "Content-Type": "application/json" } };
  if (body !== undefined) options.body = JSON.stringify(body);
  const response = await fetch(path, options);
  const data = await response.json().catch(() => ({}));
  if (!response.ok) notify(data.detail || `${path}: HTTP ${response.status}`);
  else notify("");
  return data;
}

/* --- the conversation ---------------------------------------------------- */

function turnEntry(turn) {
  const key = `${conversationNo}:${turn}`;
  if (!turns.has(key)) {
    const item = el("li", "turn");
    item.dataset.turn = String(turn);
    const you = el("p", "you");
    you.append(el("span", "who", "You"), el("span", "text", ""));
    const bot = el("p", "botson pending");
    bot.append(el("span", "who", "Botson"), el("span", "text", ""), el("span", "sentiment", ""),
      el("span", "repaired", ""));
    item.append(you, bot);
    $("conversation").append(item);
    turns.set(key, { item, you, bot, sentences: [] });
  }
  return turns.get(key);
}

function showTranscript(event) {
  const entry = turnEntry(event.turn);
  entry.you.querySelector(".text").textContent = event.text || "(nothing understood)";
  setStatus("thinking…");
}

function showSentence(event) {
  const entry = turnEntry(event.turn);
  entry.sentences.push(event.text);
  entry.bot.querySelector(".text").textContent = entry.sentences.join(" ");
}

function showSentiment(sentimentNode, sentiment) {
  sentimentNode.textContent = sentiment;
  sentimentNode.dataset.sentiment = sentiment;
}

function showReply(event) {
  const entry = turnEntry(event.turn);
  entry.bot.classList.remove("pending");
  entry.bot.querySelector(".text").textContent = event.text;
  showSentiment(entry.bot.querySelector(".sentiment"), event.sentiment);
  const repaired = entry.bot.querySelector(".repaired");
  const fixes = event.repaired || [];
  repaired.textContent = fixes.length ? "repaired" : "";
  repaired.title = fixes.join("; ");
  entry.bot.dataset.repaired = fixes.length ? "yes" : "no";
}

function showInterrupted(event) {
  const entry = turnEntry(event.turn);
  entry.cut = true;
  entry.bot.classList.remove("pending");
  entry.bot.classList.add("cut");
  entry.bot.querySelector(".text").textContent = event.spoken ? `${event.spoken} —` : "(interrupted before a word)";
  entry.bot.title = "you talked over Botson: this is what you heard";
  setStatus("interrupted: hearing you…");
}

function startConversation() {
  conversationNo += 1;
  $("conversation").append(el("li", "divider", `conversation ${conversationNo}`));
}

/* --- the timing strip ---------------------------------------------------- */

function renderLegend() {
  const legend = $("timing-legend");
  for (const [key, label] of TIMING_KEYS) {
    const item = el("span", "legend-item");
    item.append(el("span", `mark-swatch key-${key}`), el("span", "", label));
    legend.append(item);
  }
}

function timingRow(entry, scaleMs) {
  const row = el("li", "timing-row");
  row.dataset.turn = String(entry.turn);
  const done = entry.timings.turn_done || 0;
  const bar = el("div", "bar");
  const fill = el("div", "fill");
  fill.style.width = `${scaleMs ? (100 * done) / scaleMs : 0}%`;
  bar.append(fill);
  const values = el("dl", "values");
  for (const [key, label] of TIMING_KEYS) {
    if (!(key in entry.timings)) continue;
    const ms = Math.max(entry.timings[key], 0);
    const mark = el("span", `mark key-${key}`);
    mark.dataset.key = key;
    mark.style.left = `${scaleMs ? (100 * ms) / scaleMs : 0}%`;
    mark.title = `${label}: ${Math.round(ms)} ms`;
    bar.append(mark);
    const value = el("dd", `key-${key}`, `${Math.round(ms)}`);
    value.dataset.key = key;
    values.append(el("dt", "", label), value);
  }
  row.append(el("span", "turn-label", `turn ${entry.turn}`), bar, values);
  return row;
}

function renderTimings() {
  const scaleMs = Math.max(1, ...timings.map((t) => t.timings.turn_done || 0));
  $("timing-rows").replaceChildren(...timings.map((entry) => timingRow(entry, scaleMs)));
}

function showTurnDone(event) {
  timings.push({ turn: event.turn, timings: event.timings_ms || {} });
  renderTimings();
  if (!turnEntry(event.turn).cut) setStatus("ready");
}

/* --- events ---------------------------------------------------------------- */

const HANDLERS = {
  conversation_started: startConversation,
  listening_started: () => setStatus("listening…"),
  speech_started: () => setStatus("hearing you…"),
  speech_ended: () => setStatus("transcribing…"),
  no_speech: (e) => setStatus(`heard nothing${e.reason ? ` (${e.reason})` : ""}`),
  transcript: showTranscript,
  first_token: () => setStatus("thinking…"),
  sentiment_known: (e) => showSentiment(turnEntry(e.turn).bot.querySelector(".sentiment"), e.sentiment),
  reply_sentence: showSentence,
  reply_done: (e) => (turnEntry(e.turn).cut ? null : showReply(e)),
  voice_paused: () => setStatus("hearing you…"),
  voice_resumed: () => setStatus("speaking…"),
  reply_interrupted: showInterrupted,
  audio_started: () => setStatus("speaking…"),
  gesture_started: (e) => ($("gesture-now").textContent = `playing ${e.gesture}`),
  gesture_done: () => ($("gesture-now").textContent = "at rest"),
  pose: (e) => view.setPose(e.angles_deg, e.at_ms),
  turn_done: showTurnDone,
  error: (e) => notify(`${e.stage}: ${e.message}`),
  camera: (e) => showCamera(e.on ? "on" : "off"),
};

let face = null;
/* --- camera: the page always shows whether it is on ------------------------- */

const CAMERA_PREVIEW_MS = 500;
let cameraTimer = null;

function showCamera(state) {
  const badge = $("info-camera");
  badge.textContent = { on: "ON", off: "off", none: "none" }[state] || state;
  badge.className = `camera ${state}`;
  const preview = $("camera-preview");
  preview.hidden = state !== "on";
  clearInterval(cameraTimer);
  if (state === "on") {
    const refresh = () => (preview.src = `api/camera.jpg?t=${Date.now()}${location.search.replace("?", "&")}`);
    refresh();
    cameraTimer = setInterval(refresh, CAMERA_PREVIEW_MS);
  }
}

function handle(event) {
  const handler = HANDLERS[event.kind];
  if (handler) handler(event);
  if (face) face.handle(event);
}

function connect() {
  const scheme = location.protocol === "https:" ? "wss" : "ws";
  const socket = new WebSocket(`${scheme}://${location.host}/ws${location.search}`);
  socket.onopen = () => {
    $("link").textContent = "live";
    $("link").className = "link up";
  };
  socket.onmessage = (message) => handle(JSON.parse(message.data));
  socket.onclose = () => {
    $("link").textContent = "reconnecting";
    $("link").className = "link down";
    setTimeout(connect, RECONNECT_MS);
  };
}

/* --- controls -------------------------------------------------------------- */

async function loadInfo() {
  const info = await (await fetch("api/info")).json();
  if (info.face === "web") face = new FaceView($("face"));
  $("info-profile").textContent = info.profile;
  $("info-profile").title = info.description || "";
  $("info-voice").textContent = info.voice;
  $("info-model").textContent = info.model || "?";
  $("info-body").textContent = info.body;
  $("info-mic").textContent = info.mic || "none";
  showCamera(info.camera || "none");
  if (!info.mic) {
    $("press").disabled = true;
    $("press").textContent = "No microphone";
    $("press").title = "this robot has no microphone: type below instead";
  }
  for (const gesture of info.gestures) {
    const button = el("button", "gesture", gesture);
    button.type = "button";
    button.dataset.gesture = gesture;
    button.addEventListener("click", () => post(`api/gesture/${encodeURIComponent(gesture)}`));
    $("gestures").append(button);
  }
}

function wireControls() {
  $("press").addEventListener("click", () => post("api/press"));
  $("new").addEventListener("click", () => post("api/new"));
  $("say").addEventListener("submit", (submit) => {
    submit.preventDefault();
    const text = $("say-text").value.trim();
    if (!text) return;
    $("say-text").value = "";
    post("api/say", { text });
  });
}

renderLegend();
wireControls();
loadInfo();
connect();
