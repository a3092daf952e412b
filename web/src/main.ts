// sprung serve's page: connects to /ws, draws each frame, sends the controls.

import "./style.css";
import * as THREE from "three";
import { EnergyChart } from "./chart";
import { FLAGS, KIND_FRAME, KIND_TOPOLOGY, readFrame, readHeader, readTopology } from "./protocol";
import type { Frame, SceneInfo } from "./protocol";
import { View } from "./view";

const $ = <T extends HTMLElement>(id: string) => document.getElementById(id) as T;

const view = new View($("view"));
const chart = new EnergyChart($("chart"), $("legend"));
const ui = {
  scene: $<HTMLSelectElement>("scene"),
  play: $<HTMLButtonElement>("play"),
  step: $<HTMLButtonElement>("step"),
  reset: $<HTMLButtonElement>("reset"),
  integrator: $<HTMLSelectElement>("integrator"),
  dt: $<HTMLInputElement>("dt"),
  precision: $<HTMLSelectElement>("precision"),
  wind: $<HTMLInputElement>("wind"),
  springs: $<HTMLInputElement>("show-springs"),
  particles: $<HTMLInputElement>("show-particles"),
  frame: $("frame"),
  time: $("time"),
  steps: $("steps"),
  info: $("info"),
  message: $("message"),
  warning: $("warning"),
  warningText: $("warning-text"),
};

let ws: WebSocket;
let seq = 0;
let info: SceneInfo | null = null;
let latest: Frame | null = null;
let paused = false;
let dragging: number | null = null;
let dragPlane = new THREE.Vector3();
let lastFile = "";

// For the browser test and the curious: what the page has seen.
const status = { frames: 0, frame: 0, t: 0, steps: 0, flags: 0, integrator: "", scene: "", errors: [] as string[], unstable: "", unstableDt: 0 };
(window as unknown as { sprung: unknown }).sprung = {
  status,
  send,
  positions: () => Array.from(latest?.positions ?? []),
  energy: (name: string) => {
    const k = info?.energy_terms.indexOf(name) ?? -1;
    return k >= 0 && latest ? latest.energies[k] : NaN;
  },
  project: (i: number) => {
    const x = view.positions;
    const v = new THREE.Vector3(x[3 * i], x[3 * i + 1], x[3 * i + 2]).project(view.camera);
    const r = (document.getElementById("view") as HTMLCanvasElement).getBoundingClientRect();
    return [r.left + ((v.x + 1) / 2) * r.width, r.top + ((1 - v.y) / 2) * r.height];
  },
};

function send(msg: Record<string, unknown>): void {
  if (ws?.readyState !== WebSocket.OPEN) return;
  seq += 1;
  ws.send(JSON.stringify({ ...msg, seq }));
}

function say(text: string, error = false): void {
  ui.message.textContent = text;
  ui.message.className = error ? "error" : "";
}

function connect(): void {
  ws = new WebSocket(`${location.protocol === "https:" ? "wss" : "ws"}://${location.host}/ws`);
  ws.binaryType = "arraybuffer";
  seq = 0;
  ws.onopen = () => say("connected");
  ws.onclose = () => {
    say("disconnected: retrying…", true);
    setTimeout(connect, 1000);
  };
  ws.onmessage = (ev) => {
    if (typeof ev.data === "string") onText(JSON.parse(ev.data));
    else onBinary(ev.data as ArrayBuffer);
  };
}

function onText(m: { type: string; message?: string } & Record<string, unknown>): void {
  if (m.type === "scene") {
    const s = m as unknown as SceneInfo;
    const newScene = s.file !== lastFile;
    lastFile = s.file;
    info = s;
    status.integrator = s.settings.integrator;
    status.scene = s.file;
    $("scene-name").textContent = s.name;
    fill(ui.scene, s.scenes, s.file);
    fill(ui.integrator, s.integrators, s.settings.integrator);
    ui.dt.value = String(s.settings.dt);
    ui.precision.value = s.settings.precision;
    ui.wind.checked = s.settings.wind;
    chart.reset(s.energy_terms);
    view.setColliders(s.colliders, s.moving_colliders);
    ui.info.textContent = `${s.particles} particles · ${s.springs} springs · ${s.settings.integrator} · dt ${s.settings.dt} s · ${s.steps_per_frame} steps a frame · ${s.settings.precision}`;
    if (newScene) say(`scene ${s.file}`);
    pendingReframe = newScene;
    ui.warning.hidden = true;
    status.unstable = "";
  } else if (m.type === "error") {
    status.errors.push(m.message ?? "");
    say(m.message ?? "error", true);
  } else if (m.type === "unstable") {
    status.unstable = m.message ?? "";
    status.unstableDt = Number(m.dt);
    ui.warningText.textContent = `${m.message} (integrator ${m.integrator}, dt ${m.dt} s). Reset, or pick a smaller dt or another integrator.`;
    ui.warning.hidden = false;
  }
}

let pendingReframe = true;

function onBinary(buf: ArrayBuffer): void {
  const h = readHeader(buf);
  if (!h) return;
  if (h.kind === KIND_TOPOLOGY) {
    if (pendingReframe) extent = null;
    view.setTopology(readTopology(buf, h), pendingReframe);
    pendingReframe = false;
    ui.springs.checked = view.showSprings;
    ui.particles.checked = view.showParticles;
  } else if (h.kind === KIND_FRAME) {
    const frame = readFrame(buf, h);
    paused = (h.flags & FLAGS.paused) !== 0;
    ui.play.textContent = paused ? "play" : "pause";
    Object.assign(status, { frames: status.frames + 1, frame: h.frame, t: h.t, steps: h.c, flags: h.flags });
    // A world that blows up keeps its last sane picture on screen: nothing drawn past 50
    // times the size it started with (or past NaN).
    if (!sane(frame.positions)) return;
    latest = frame;
    chart.push(latest.energies);
    view.update(latest.positions, latest.colliderOffsets);
  }
}

let extent: { c: number[]; r: number } | null = null;

function sane(x: Float32Array): boolean {
  if (!extent) {
    const lo = [Infinity, Infinity, Infinity];
    const hi = [-Infinity, -Infinity, -Infinity];
    for (let i = 0; i < x.length; i++) {
      if (!Number.isFinite(x[i])) return false;
      lo[i % 3] = Math.min(lo[i % 3], x[i]);
      hi[i % 3] = Math.max(hi[i % 3], x[i]);
    }
    const c = lo.map((l, k) => (l + hi[k]) / 2);
    extent = { c, r: Math.hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]) / 2 + 1 };
    return true;
  }
  const limit = 50 * extent.r;
  for (let i = 0; i < x.length; i++) {
    const d = x[i] - extent.c[i % 3];
    if (!(Math.abs(d) < limit)) return false;
  }
  return true;
}

function fill(sel: HTMLSelectElement, names: string[], value: string): void {
  if (sel.options.length !== names.length || [...sel.options].some((o, i) => o.value !== names[i])) {
    sel.innerHTML = "";
    for (const n of names) sel.add(new Option(n, n));
  }
  sel.value = value;
}

ui.play.onclick = () => send({ type: paused ? "play" : "pause" });
ui.step.onclick = () => send({ type: "step" });
ui.reset.onclick = () => send({ type: "reset" });
$("warning-reset").onclick = () => send({ type: "reset" });
ui.scene.onchange = () => send({ type: "scene", name: ui.scene.value });
ui.integrator.onchange = () => send({ type: "settings", integrator: ui.integrator.value });
ui.precision.onchange = () => send({ type: "settings", precision: ui.precision.value });
ui.wind.onchange = () => send({ type: "settings", wind: ui.wind.checked });
ui.dt.onchange = () => {
  const dt = Number(ui.dt.value);
  if (Number.isFinite(dt) && dt > 0) send({ type: "settings", dt });
  else say(`dt must be a positive number of seconds, got ${ui.dt.value}`, true);
};
ui.springs.onchange = () => { view.showSprings = ui.springs.checked; };
ui.particles.onchange = () => { view.showParticles = ui.particles.checked; };
window.addEventListener("keydown", (e) => {
  if (e.target instanceof HTMLInputElement || e.target instanceof HTMLSelectElement) return;
  if (e.key === " ") { send({ type: paused ? "play" : "pause" }); e.preventDefault(); }
  if (e.key === "s") send({ type: "step" });
  if (e.key === "r") send({ type: "reset" });
});

// Dragging a particle: a control force pulls it to the pointer, on the plane through it
// facing the camera; elsewhere the pointer orbits.
const canvas = $<HTMLCanvasElement>("view");
canvas.addEventListener("pointerdown", (e) => {
  if (e.button !== 0) return;
  const i = view.pick(e.clientX, e.clientY);
  if (i === null) return;
  dragging = i;
  view.controls.enabled = false;
  const x = view.positions;
  dragPlane = new THREE.Vector3(x[3 * i], x[3 * i + 1], x[3 * i + 2]);
  send({ type: "drag_start", particle: i, target: dragPlane.toArray() });
  canvas.setPointerCapture(e.pointerId);
});
canvas.addEventListener("pointermove", (e) => {
  if (dragging === null) return;
  const p = view.pointOnPlane(e.clientX, e.clientY, dragPlane);
  if (p) send({ type: "drag_move", target: p.toArray() });
});
const endDrag = () => {
  if (dragging === null) return;
  dragging = null;
  view.controls.enabled = true;
  send({ type: "drag_end" });
};
canvas.addEventListener("pointerup", endDrag);
canvas.addEventListener("pointercancel", endDrag);
canvas.addEventListener("dblclick", (e) => {
  const p = view.pointUnder(e.clientX, e.clientY);
  if (!p) return;
  send({ type: "explode", centre: p.toArray() });
  say(`explosion at (${p.x.toFixed(2)}, ${p.y.toFixed(2)}, ${p.z.toFixed(2)})`);
});

function animate(): void {
  requestAnimationFrame(animate);
  if (latest) {
    ui.frame.textContent = String(latest.header.frame);
    ui.time.textContent = latest.header.t.toFixed(3);
    ui.steps.textContent = String(latest.header.c);
  }
  chart.draw();
  view.render();
}

connect();
animate();
