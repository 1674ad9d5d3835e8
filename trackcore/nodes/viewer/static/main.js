// The viewer page: figures from the bus, drawn at the display's pace from the newest frame only.
// window.trackViewer exposes stats and a few probes for tests and for people debugging a setup.

import { attachControls, Camera } from "./camera.js";
import { Connection } from "./connection.js";
import { Figure } from "./figure.js";
import { transform } from "./mat.js";
import { attachTrackball, isTrackballEvent } from "./pointer.js";
import { Renderer } from "./renderer.js";
import { boneColor, buildScene, sceneSize } from "./scene.js";
import { Rates, renderStatus } from "./status.js";
import { TrackPanel, liveliest } from "./tracks.js";
import { float32s, parse, uint32s } from "./wire.js";

const $ = (id) => document.getElementById(id);
const TRACKS_PERIOD = 33;

const canvas = $("scene");
const renderer = new Renderer(canvas);
const camera = new Camera();
const panel = new TrackPanel($("tracks"));
const figures = new Map();
const rates = new Rates();
const state = { paused: false, follow: null, chosen: null, userChose: false, relay: null, viewProjection: null,
  fitted: false, skeleton: true, mesh: true, tracksDrawn: 0, tracksStale: false };
const stats = {
  figures: [], framesReceived: 0, framesDrawn: 0, dropped: 0, meshesReceived: 0, meshesDrawn: 0,
  receivedPerSecond: 0, drawnPerSecond: 0, latencyMs: null, relay: "connecting", bus: "unknown",
  connections: 0, inputSent: 0, rejected: 0, lastFrame: {},
};

function onFrame(buffer) {
  let message;
  try {
    message = parse(buffer);
  } catch (error) {
    stats.rejected++;
    return;
  }
  const { kind, name, fields } = message;
  if (kind === "skeleton") addSkeleton(fields);
  else if (kind === "frame") {
    const figure = figures.get(name);
    if (!figure || !figure.receive(fields)) { stats.rejected++; return; }
    stats.framesReceived++;
    rates.count("received");
  } else if (kind === "meshdef") addMeshdef(name, fields);
  else if (kind === "mesh") {
    const figure = figures.get(name);
    if (!figure || !figure.skin || fields.vertices.length !== figure.skin.bytes) { stats.rejected++; return; }
    figure.skin.pending = float32s(fields.vertices);
    stats.meshesReceived++;
  }
}

function addSkeleton(fields) {
  const held = figures.get(fields.figure);
  if (held && held.layout === fields.layout) return;
  const figure = new Figure(fields);
  figure.color = boneColor([...figures.keys()].filter((n) => n !== fields.figure).length);
  figure.rigid = figure.rigidMeshes.map(([node, i]) => {
    const mesh = renderer.createMesh(new Uint32Array(node.mesh.faces.flat()), node.mesh.vertices.length);
    renderer.updateMesh(mesh, new Float32Array(node.mesh.vertices.flat()));
    return { node: i, mesh };
  });
  if (held && held.skin) figure.skin = held.skin;
  figures.set(fields.figure, figure);
  if (!held) state.fitted = false;
  if (state.chosen && state.chosen.figure === fields.figure) state.chosen = null;
  refreshLists();
}

function addMeshdef(name, fields) {
  const figure = figures.get(name);
  if (!figure) return;
  const mesh = renderer.createMesh(uint32s(fields.faces), fields.vertices.length / 12);
  renderer.updateMesh(mesh, float32s(fields.vertices));
  figure.skin = { mesh, bytes: fields.vertices.length, pending: null };
}

function onJson(message) {
  if (message.type !== "status") return;
  state.relay = message;
  stats.bus = message.bus.alive ? "connected" : "down";
}

const connection = new Connection(`ws://${location.host}/ws`, {
  onFrame, onJson,
  onState(open) {
    stats.relay = open ? "connected" : "reconnecting";
    if (open) stats.connections = connection.opened;
    else stats.bus = "unknown";
  },
});

attachControls(canvas, camera, isTrackballEvent);
attachTrackball(canvas, (object) => connection.send(object), () => { stats.inputSent++; });

// -- the scene ------------------------------------------------------------------------------------

function fit() {
  const list = [...figures.values()];
  if (!list.length) return camera.reset([0, 1, 0], 2);
  const centre = [0, 0, 0];
  for (const figure of list) figure.position(figure.root).forEach((v, k) => { centre[k] += v / list.length; });
  camera.reset(centre, sceneSize(figures));
  state.fitted = true;
}

// -- the loop: draw when something changed, from the newest frame of each figure ------------------

function tick(now) {
  requestAnimationFrame(tick);
  let changed = renderer.resize() || camera.changed;
  if (!state.paused) {
    const wall = Date.now();
    for (const figure of figures.values()) {
      if (figure.update()) {
        changed = true;
        stats.framesDrawn++;
        rates.count("drawn");
        rates.latency(wall - figure.frame.stamp / 1e6);
        stats.lastFrame[figure.name] = { n: figure.frame.n, t: figure.frame.t, drawn: figure.drawn, received: figure.received };
      }
      if (figure.skin && figure.skin.pending) {
        renderer.updateMesh(figure.skin.mesh, figure.skin.pending);
        figure.skin.pending = null;
        stats.meshesDrawn++;
        changed = true;
      }
    }
  }
  if (!state.fitted && [...figures.values()].some((f) => f.drawn)) fit();
  const followed = figures.get($("follow").value);
  if (followed) camera.follow(followed.position(followed.root));
  if (changed) {
    const started = performance.now();
    const viewProjection = camera.matrix(canvas.width / canvas.height);
    renderer.draw(viewProjection, camera.light(), buildScene(figures, camera.target, state));
    state.viewProjection = viewProjection;
    camera.changed = false;
    state.tracksStale = true;
    rates.work(performance.now() - started);
  }
  if (panel.changed || (state.tracksStale && now - state.tracksDrawn > TRACKS_PERIOD)) {
    drawTracks();
    panel.changed = state.tracksStale = false;
    state.tracksDrawn = now;
  }
  rates.update(now, stats);
  stats.figures = [...figures.keys()];
  stats.dropped = [...figures.values()].reduce((n, f) => n + f.dropped, 0);
  showStatus(now);
}

function drawTracks() {
  const figure = figures.get($("track-figure").value) || figures.values().next().value;
  if (!figure) return panel.draw(null, []);
  if (!state.userChose && (!state.chosen || state.chosen.figure !== figure.name || !state.chosen.dofs.length)
      && figure.history.count > 60) {
    state.chosen = { figure: figure.name, dofs: liveliest(figure) };
    selectDofs(state.chosen.dofs);
  }
  panel.draw(figure, state.chosen && state.chosen.figure === figure.name ? state.chosen.dofs : []);
}

// -- controls and status ------------------------------------------------------------------------------

function refreshLists() {
  for (const id of ["follow", "track-figure"]) {
    const select = $(id), value = select.value;
    const none = id === "follow" ? [new Option("(none)", "")] : [];
    select.replaceChildren(...none, ...[...figures.keys()].map((n) => new Option(n, n)));
    const fallback = figures.size ? figures.keys().next().value : "";
    select.value = figures.has(value) || (id === "follow" && state.follow === "") ? value : fallback;
  }
  fillDofs();
}

function fillDofs() {
  const figure = figures.get($("track-figure").value);
  $("dofs").replaceChildren(...(figure ? figure.dofs.map((name, d) => new Option(name, String(d))) : []));
  if (state.chosen && figure && state.chosen.figure === figure.name) selectDofs(state.chosen.dofs);
}

function selectDofs(dofs) {
  for (const option of $("dofs").options) option.selected = dofs.includes(Number(option.value));
}

$("follow").addEventListener("change", (event) => { state.follow = event.target.value; });
$("track-figure").addEventListener("change", () => {
  state.userChose = false;
  state.chosen = null;
  fillDofs();
  panel.changed = true;
});
$("dofs").addEventListener("change", (event) => {
  const dofs = [...event.target.selectedOptions].map((o) => Number(o.value)).slice(0, 6);
  state.userChose = true;
  state.chosen = { figure: $("track-figure").value, dofs };
  panel.changed = true;
});
$("reset").addEventListener("click", fit);
$("pause").addEventListener("click", () => setPaused(!state.paused));
$("show-skeleton").addEventListener("change", (event) => { state.skeleton = event.target.checked; camera.changed = true; });
$("show-mesh").addEventListener("change", (event) => { state.mesh = event.target.checked; camera.changed = true; });
window.addEventListener("resize", () => { panel.changed = camera.changed = true; });
window.addEventListener("keydown", (event) => {
  if (event.target.tagName === "SELECT" || event.ctrlKey || event.altKey || event.metaKey) return;
  if (event.key === "r") fit();
  if (event.key === "p") setPaused(!state.paused);
});

function setPaused(paused) {
  state.paused = paused;
  $("pause").textContent = paused ? "resume" : "pause";
}

let lastStatus = 0;
function showStatus(now) {
  if (now - lastStatus < 250) return;
  lastStatus = now;
  renderStatus($("status"), stats, state.relay, state.paused);
}

/** Screen position (CSS pixels from the canvas's top left) of a node of a figure, as last drawn. */
function screenPosition(figureName, nodeName) {
  const figure = figures.get(figureName);
  if (!figure || !state.viewProjection) return null;
  const i = figure.node(nodeName);
  if (i < 0) return null;
  const [x, y, , w] = transform(state.viewProjection, figure.position(i));
  return { x: ((x / w + 1) / 2) * canvas.clientWidth, y: ((1 - y / w) / 2) * canvas.clientHeight };
}

window.trackViewer = {
  stats,
  screenPosition,
  worldPositions: (name) => {
    const figure = figures.get(name);
    return figure ? figure.model.names.map((_, i) => figure.position(i)) : null;
  },
  nodeNames: (name) => (figures.has(name) ? [...figures.get(name).model.names] : null),
  parts: (name) => {
    const figure = figures.get(name);
    if (!figure) return null;
    const names = (list) => list.map((i) => figure.model.names[i]);
    return { joints: names(figure.joints), effectors: names(figure.effectors), feet: names([...figure.feet]),
      free: names(figure.free), bones: figure.segments.length };
  },
  chooseDofs: (figureName, names) => {
    const figure = figures.get(figureName);
    $("track-figure").value = figureName;
    fillDofs();
    state.userChose = true;
    state.chosen = { figure: figureName, dofs: names.map((n) => figure.dofs.indexOf(n)).filter((d) => d >= 0) };
    selectDofs(state.chosen.dofs);
    panel.changed = true;
  },
  keysShown: (name) => (figures.has(name) ? figures.get(name).history.keyCount() : 0),
  setPaused,
  fit,
};

requestAnimationFrame(tick);
