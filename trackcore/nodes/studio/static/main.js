// The studio page: six windows over one model of the session. Edits go to the server as operations;
// its answers change the model, and every window draws from the model at the display's pace.
// window.trackStudio reads the state for tests and automation (it never edits).

import { Connection } from "/static/connection.js";
import { attachTrackball, isTrackballEvent } from "/static/pointer.js";
import { parse } from "/static/wire.js";
import { TrackBrowser } from "./browser.js";
import { CurveEditor } from "./curves.js";
import { DopeSheet } from "./dopesheet.js";
import { HierarchyGraph } from "./graph.js";
import { evaluate } from "./hermite.js";
import { Live } from "./live.js";
import { Model } from "./model.js";
import { attachSplitters } from "./panes.js";
import { Requests } from "./requests.js";
import { Tools } from "./tools.js";
import { View3D } from "./view3d.js";

const $ = (id) => document.getElementById(id);
const model = new Model();
model.view = { t0: 0, t1: 1 };
const stats = { framesDrawn: 0, headsPlaced: 0, dragLatencyMs: [], serverEditMs: [], errors: 0, lastError: null,
  connected: false, sessions: 0, openedMs: null, firstDrawMs: null, dragPhasesMs: [],
  workMs: { pose: 0, view: 0, curves: 0, dope: 0, heads: 0, panels: 0, messages: 0 } };

/** Run `job`, adding its milliseconds to stats.workMs[part] (the benchmark shows where the page's time goes). */
function timed(part, job) {
  const started = performance.now();
  const out = job();
  stats.workMs[part] += performance.now() - started;
  return out;
}
const play = { started: 0, from: 0 };
const drag = { events: [], waiting: [], next: 1 };
let picking = null, live = null;
let drawn = { version: -1, selection: -1, time: NaN };

// -- the connection ------------------------------------------------------------------------------------
const connection = new Connection(`ws://${location.host}/ws`, {
  onFrame,
  onJson: () => {},
  onState(open) {
    stats.connected = open;
    if (!open) requests.fail();
  },
});
const requests = new Requests(connection);
requests.onError = showError;

function onFrame(buffer) {
  timed("messages", () => takeFrame(buffer));
}

function takeFrame(buffer) {
  let message;
  try {
    message = parse(buffer);
  } catch (error) {
    return showError(`unreadable message: ${error.message}`);
  }
  const { kind, name, fields } = message;
  if (kind !== "studio") {
    if (live) live.busMessage(kind, name, fields);
    return;
  }
  if (name === "session") openSession(fields);
  else if (name === "update") {
    model.update(fields);
    if (fields.reply !== null && fields.ms !== undefined) stats.serverEditMs.push(fields.ms);
  } else if (name === "live" && live) live.status(fields);
  if (!requests.settle(name, fields) && name === "error") showError(fields.message);  // else its request says it
}

function openSession(fields) {
  const first = !model.skeleton;
  model.open(fields);
  stats.sessions++;
  stats.openedMs = performance.now();
  stats.firstDrawMs = null;
  view.setFigure(fields.skeleton);
  drawn.values = null;
  graph.show(fields.skeleton.hierarchy);
  browser.fill();
  const [start, end] = model.span();
  if (first || model.time < start || model.time > end) model.time = start;
  model.marks = { left: null, right: null };
  if (!model.selected.length) model.selected = defaultSelection();
  curves.frame();
  if (!model.selected.length) Object.assign(model.view, { t0: start, t1: end });
  if (!fields.live) live = null;
  else if (!live) live = new Live($("live"), app, fields.live);  // kept when another file opens: its figures stay
  $("live-box").hidden = !live;
  $("trackball-hint").hidden = !live;
  refreshFiles();
}

function defaultSelection() {
  const rotations = model.dofs.filter((d) => model.rotational.get(d) && model.tracks.has(d));
  return rotations.slice(0, 1);
}

// -- what windows and tools ask for ----------------------------------------------------------------------
const app = {
  model,
  requests,
  /** Send a request; its reply, or null after showing the error. */
  async request(fields) {
    try {
      return await requests.send(fields);
    } catch (error) {
      showError(error.message);
      return null;
    }
  },
  send: (fields) => connection.send(fields),
  error: showError,
  pick(purpose, onPick = null, onEnd = null) {
    if (picking && picking.onEnd) picking.onEnd();
    picking = purpose ? { purpose, onPick, onEnd } : null;
  },
  worldOf(node) {
    const i = view.figure ? view.figure.node(node) : -1;
    return i < 0 ? null : view.figure.position(i);
  },
  highlightPicks(nodes) {
    highlight(nodes);
  },
  showConstraints(list) {
    view.constraints = list;
    view.changed = true;
  },
  view: null,
};

const actions = {
  dragId: () => drag.next++,
  endDrag: (id) => requests.end(id),
  scrub: (t) => setTime(model.snap(t)),
  viewChanged: () => { curves.changed = dope.changed = true; },
  selectTrack: (name, toggle) => select([name], toggle ? "toggle" : false),
  clampTime(dof, index, t) {
    const track = model.tracks.get(dof), step = model.rate ? 1 / model.rate : 1e-3;
    const low = index > 0 ? track.t[index - 1] + step : -Infinity;
    const high = index + 1 < track.t.length ? track.t[index + 1] - step : Infinity;
    return Math.min(high, Math.max(low, t));
  },
  setValues: (id, keys, stamp) => dragStep(id, { op: "set_value", keys }, stamp),
  moveKey: (id, dof, index, to, value, stamp) => dragStep(id, { op: "move_key", dof, index, to, value }, stamp),
  setSlope: (id, dof, index, slope, stamp) => dragStep(id, { op: "set_slope", dof, index, slope }, stamp),
  retime: (id, fields, stamp) => dragStep(id, { op: "retime", ...fields }, stamp),
};

/** One step of a drag, and the pointer events it answers (for the latency figures). */
function dragStep(id, fields, stamp) {
  drag.events.push(stamp);
  requests.drag(id, fields, {
    sent: () => ({ events: drag.events.splice(0), sent: performance.now() }),
    replied: (step) => {
      drag.waiting.push({ ...step, replied: performance.now() });
      if (model.skeleton) render();
    },
  });
}

function showError(message) {
  stats.errors++;
  stats.lastError = message;
  const line = $("message");
  if (line) {
    line.textContent = message;
    line.className = "error";
  }
}

function showNote(message) {
  const line = $("message");
  if (line) {
    line.textContent = message;
    line.className = "ok";
  }
}

// -- windows ----------------------------------------------------------------------------------------------
const view = new View3D($("view3d"), {
  isOwnedElsewhere: (event) => Boolean(live) && isTrackballEvent(event),
  onPick: (node, floorPoint) => pickFrom(node, floorPoint, false, true),
});
app.view = view;
attachTrackball($("view3d"), (object) => (live ? connection.send(object) : false), () => {});
const curves = new CurveEditor($("curves"), model, actions);
const dope = new DopeSheet($("dopesheet"), model, actions);
const graph = new HierarchyGraph($("hierarchy"), (node, event) => pickFrom(node, null, event.ctrlKey || event.shiftKey));
const browser = new TrackBrowser($("track-search"), $("track-list"), model, select);
const tools = new Tools(app);
const resized = () => { curves.changed = dope.changed = view.changed = true; };
attachSplitters(document.body, resized);
window.addEventListener("resize", resized);

/** A node clicked in the 3D view (`joint`: a whole joint) or the hierarchy: a tool's pick, or a selection. */
function pickFrom(node, floorPoint, additive, joint = false) {
  if (picking) {
    const stay = picking.onPick(node, floorPoint);
    if (!stay) app.pick(null);
    return;
  }
  if (!node) return;
  const dofs = model.groupDofs(node, joint);
  if (dofs.length) select(dofs, additive ? "add" : false);
}

/** Select tracks (`how`: false replaces, "add" adds, "toggle" toggles each); the curves frame them. */
function select(names, how) {
  if (how === "toggle") {
    const set = new Set(model.selected);
    for (const n of names) if (set.has(n)) set.delete(n); else set.add(n);
    model.select([...set]);
  } else model.select(names, how === "add");
  curves.frame();
  if (model.selected.length) {
    browser.reveal(model.selected[0]);
    dope.reveal(model.selected[0]);
  }
}

function highlight(extra = []) {
  const nodes = new Set(extra);
  for (const dof of model.selected) {
    nodes.add(dof);
    nodes.add(model.frameOf(dof));
  }
  view.highlight([...nodes]);
  graph.mark(new Set([...nodes, ...model.selected]));
}

// -- time -----------------------------------------------------------------------------------------------
function setTime(t) {
  const [start, end] = model.span();
  model.time = Math.min(end, Math.max(start, t));
  if (model.playing) {
    play.from = model.time;
    play.started = performance.now();
  }
}

function togglePlay() {
  model.playing = !model.playing;
  const [start, end] = model.span();
  if (model.playing && model.time >= end) model.time = start;
  play.from = model.time;
  play.started = performance.now();
  $("play").textContent = model.playing ? "Pause" : "Play";
}

function advance(now) {
  if (!model.playing) return;
  const [start, end] = model.span(), length = end - start;
  let t = play.from + ((now - play.started) / 1000) * Number($("speed").value);
  if (t > end) {
    if ($("loop").checked && length > 0) t = start + ((t - start) % length);
    else {
      t = end;
      togglePlay();
    }
  }
  model.time = t;
}

// -- files --------------------------------------------------------------------------------------------------
let fileAction = null;

function askFile(what, action) {
  fileAction = action;
  $("file-what").textContent = what;
  $("file-form").hidden = false;
  $("file-path").value = what === "open" ? "" : model.file || "";
  $("file-path").focus();
  refreshFiles();
}

async function refreshFiles() {
  const reply = await requests.send({ op: "files" }).catch(() => null);
  if (reply) $("file-list").replaceChildren(...reply.files.map((f) => new Option(f, f)));
}

$("file-form").addEventListener("submit", async (event) => {
  event.preventDefault();
  const path = $("file-path").value.trim();
  $("file-form").hidden = true;
  if (fileAction && path) await fileAction(path);
});
$("file-cancel").addEventListener("click", () => { $("file-form").hidden = true; });

async function openFile(path) {
  if (model.dirty && !window.confirm("Discard the unsaved changes?")) return;
  const reply = await app.request({ op: "open", path, discard: true });
  if (reply) showNote(`opened ${path}`);
}

async function saveAs(path, overwrite = false) {
  try {
    const reply = await requests.send({ op: "save_as", path, overwrite });
    showNote(`saved ${reply.path}`);
  } catch (error) {
    if (/exists already/.test(error.message) && window.confirm(`${path} exists. Replace it?`)) return saveAs(path, true);
    showError(error.message);
  }
}

async function save() {
  if (!model.file) return askFile("save as", saveAs);
  const reply = await app.request({ op: "save" });
  if (reply) showNote(`saved ${reply.path}`);
}

$("open").addEventListener("click", () => askFile("open", openFile));
$("save").addEventListener("click", save);
$("save-as").addEventListener("click", () => askFile("save as", saveAs));
$("undo").addEventListener("click", () => app.request({ op: "undo" }));
$("redo").addEventListener("click", () => app.request({ op: "redo" }));
$("play").addEventListener("click", togglePlay);
$("speed").addEventListener("change", () => setTime(model.time));  // go on from here at the new speed
$("frame").addEventListener("click", () => curves.frame());
$("follow").addEventListener("change", (event) => { view.following = event.target.checked; view.changed = true; });
$("fit").addEventListener("click", () => { view.fit(); view.changed = true; });
$("show-slopes").addEventListener("change", (event) => { curves.showSlopes = event.target.checked; curves.changed = true; });
window.addEventListener("beforeunload", (event) => {
  if (!model.dirty) return;
  event.preventDefault();
  event.returnValue = "";
});

// -- keys ---------------------------------------------------------------------------------------------------
function insertKeys() {
  const dofs = model.selected;
  if (!dofs.length) return showError("select tracks to key first");
  app.request({ op: "insert", dofs, at: model.time });
}

function removeKeys() {
  if (!model.keys.length) return showError("select keys to remove first");
  app.request({ op: "remove", keys: model.keys.map(({ dof, index }) => ({ dof, index })) });
  model.selectKeys([]);
}

window.addEventListener("keydown", (event) => {
  const typing = ["INPUT", "SELECT", "TEXTAREA"].includes(event.target.tagName);
  const ctrl = event.ctrlKey || event.metaKey, key = event.key.toLowerCase();
  if (ctrl && key === "z") {
    event.preventDefault();
    app.request({ op: event.shiftKey ? "redo" : "undo" });
  } else if (ctrl && key === "y") {
    event.preventDefault();
    app.request({ op: "redo" });
  } else if (ctrl && key === "s") {
    event.preventDefault();
    if (event.shiftKey) askFile("save as", saveAs); else save();
  } else if (ctrl && key === "o") {
    event.preventDefault();
    askFile("open", openFile);
  } else if (typing) {
    return;
  } else if (event.key === " ") {
    event.preventDefault();
    togglePlay();
  } else if (key === "i" && !ctrl) {
    insertKeys();
  } else if (event.key === "Delete" || event.key === "Backspace") {
    removeKeys();
  } else if (event.key === "Home") {
    curves.frame();
  } else if (event.key === "[" || event.key === "]") {
    model.marks[event.key === "[" ? "left" : "right"] = model.snap(model.time);
    curves.changed = dope.changed = true;
  } else if (event.key === "\\") {
    model.marks = { left: null, right: null };
    curves.changed = dope.changed = true;
  } else if (event.key === "ArrowLeft" || event.key === "ArrowRight") {
    const step = model.rate ? 1 / model.rate : 0.01;
    setTime(model.snap(model.time + (event.key === "ArrowLeft" ? -step : step)));
  } else if (event.key === "Escape") {
    app.pick(null);
    model.selectKeys([]);
  }
});

// -- the loop ---------------------------------------------------------------------------------------------
function tick(now) {
  requestAnimationFrame(tick);
  if (!model.skeleton) return;
  advance(now);
  render();
  if (stats.firstDrawMs === null && stats.openedMs !== null) stats.firstDrawMs = performance.now();
  showStatus(now);
}

/** Draw what changed since the last drawing: the pose at the play head, the 3D view, curves, dope sheet,
 * panels. Called at each display refresh, and at once when a drag's answer arrives (its pixels then show
 * at the next refresh without waiting a frame to be drawn). */
function render() {
  const tracksChanged = drawn.version !== model.version, selectionChanged = drawn.selection !== model.selection;
  const timeChanged = drawn.time !== model.time;
  if (tracksChanged || timeChanged) {
    timed("pose", () => {
      const values = model.values(model.time);
      if (!drawn.values || values.some((v, d) => v !== drawn.values[d])) view.setPose(values);
      drawn.values = values;
    });
    if (live && timeChanged) live.playhead(model.time);
  }
  if (selectionChanged) highlight();
  if (timed("view", () => view.draw())) stats.framesDrawn++;
  const curvesMoved = curves.changed || tracksChanged || selectionChanged;
  if (curvesMoved) timed("curves", () => curves.draw());
  const dopeMoved = dope.changed || tracksChanged || selectionChanged;
  if (dopeMoved) timed("dope", () => dope.draw());
  if (curvesMoved || dopeMoved || timeChanged) {
    timed("heads", () => { curves.placeHead(model.time); dope.placeHead(model.time); });
    stats.headsPlaced++;
  }
  timed("panels", () => {
    if (tracksChanged || selectionChanged) browser.refresh();
    if (tracksChanged) tools.renderHistory();
    if (tracksChanged || selectionChanged) tools.renderKey();
  });
  drawn = { ...drawn, version: model.version, selection: model.selection, time: model.time };
  const done = performance.now();
  for (const step of drag.waiting.splice(0)) {
    for (const stamp of step.events) stats.dragLatencyMs.push(done - stamp);
    const newest = step.events[step.events.length - 1];
    stats.dragPhasesMs.push([step.sent - newest, step.replied - step.sent, done - step.replied]);
  }
}

let lastStatus = 0, lastStatusText = "";
function showStatus(now) {
  if (now - lastStatus < 200) return;
  lastStatus = now;
  const set = (element, property, value) => { if (element[property] !== value) element[property] = value; };
  set($("clock"), "textContent", `${model.time.toFixed(3)} s`);
  set($("file"), "textContent", model.file || "(new: not saved yet)");
  set($("dirty"), "hidden", !model.dirty);
  set($("undo"), "disabled", model.position === 0);
  set($("redo"), "disabled", model.position >= model.history.length - 1);
  let keys = 0;
  for (const track of model.tracks.values()) keys += track.t.length;
  const items = [["figure", model.figure], ["tracks", String(model.tracks.size)], ["keys", String(keys)],
    ["server", stats.connected ? "connected" : "reconnecting"]];
  const last = stats.serverEditMs[stats.serverEditMs.length - 1];
  if (last !== undefined) items.push(["last edit", `${last.toFixed(1)} ms`]);
  if (live) items.push(...live.statusItems());
  const message = $("message");
  const text = items.map((item) => item.join(" ")).join("|");
  if (text === lastStatusText && message) return;
  lastStatusText = text;
  $("status").replaceChildren(...items.map(([label, value]) => {
    const span = document.createElement("span");
    const name = document.createElement("b");
    name.textContent = label;
    span.append(name, " ", value);
    return span;
  }), message || Object.assign(document.createElement("span"), { id: "message" }));
}

// -- window.trackStudio ------------------------------------------------------------------------------------
window.trackStudio = {
  state() {
    const keys = {};
    for (const [name, track] of model.tracks) keys[name] = track.t.length;
    return {
      file: model.file, figure: model.figure, dofs: model.dofs ? [...model.dofs] : [], selected: [...model.selected],
      key: model.key ? { dof: model.key.dof, index: model.key.index } : null,
      selectedKeys: model.keys.map(({ dof, index }) => ({ dof, index })), keys, time: model.time,
      playing: model.playing, undo: model.history.slice(1, model.position + 1).reverse(),
      redo: model.history.slice(model.position + 1), dirty: model.dirty, marks: { ...model.marks },
      history: [...model.history], position: model.position, idle: requests.idle, connected: stats.connected,
    };
  },
  keyAt: (dof, index) => curves.keyAt(dof, index),
  handleAt: () => curves.handleAt(),
  curveAt: (dof, t, slope = false) => curves.curveAt(dof, t, slope),
  /** Every track's keys as the page holds them: {dof: {t, v, s, m}} (lists), with `o` ({t, v}: the original
   * samples drawn under it) for a compressed track. */
  tracks: () => Object.fromEntries([...model.tracks].map(([name, track]) => [name,
    { t: [...track.t], v: [...track.v], s: [...track.s], m: [...track.m],
      ...(track.o ? { o: { t: [...track.o.t], v: [...track.o.v] } } : {}) }])),
  jointAt: (name) => view.jointAt(name),
  dopeKeyAt: (dof, index) => dope.keyAt(dof, index),
  dopeX: (t) => dope.pageX(t),
  curvesX: (t) => curves.pageX(t),
  /** The page's own evaluation of a track at `times` (what it draws), for comparing with the core's. */
  evaluate: (dof, times, derivative = false) => {
    const track = model.tracks.get(dof);
    return track ? times.map((t) => evaluate(track, t, derivative)) : null;
  },
  worldPositions: () => (view.figure ? view.figure.model.names.map((_, i) => view.figure.position(i)) : null),
  /** A live figure of the bus as last drawn: {names, positions, n, targets: {name: 4x4 row-major}} (null until
   * it has been drawn). */
  live: (name) => {
    const figure = view.live.get(name);
    if (!figure || !figure.drawn) return null;
    return { names: [...figure.model.names], positions: figure.model.names.map((_, i) => figure.position(i)),
      n: figure.frame ? figure.frame.n : null, targets: Object.fromEntries([...figure.targets].map(([k, m]) => [k, [...m]])) };
  },
  stats,
};

requestAnimationFrame(tick);
