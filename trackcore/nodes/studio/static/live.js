// The studio on the bus (`track studio --bus`): live figures drawn beside the edited one, Record a
// generator's output into the sequence, key its pose, walking controls as sliders (control/<node>),
// and IK posture design (pick the chain's root and end; a Spaceball or a Ctrl-drag moves the target).

const CONTROL_PERIOD = 50;  // ms between two control messages of one slider

function element(tag, attributes = {}, text = "") {
  const out = document.createElement(tag);
  for (const [key, value] of Object.entries(attributes)) out.setAttribute(key, value);
  if (text) out.textContent = text;
  return out;
}

export class Live {
  constructor(container, app, description) {
    this.app = app;
    this.description = description;
    this.state = { bus: false, nodes: {}, recording: null, published: 0 };
    this.lastPlayhead = null;
    this.build(container);
  }

  build(container) {
    const { app } = this;
    this.figures = element("select", { id: "live-figure", title: "a figure on the bus" });
    this.record = element("button", { id: "record", "data-testid": "record" }, "Record");
    this.keyPose = element("button", { id: "key-pose", title: "key the figure's pose now at the play head" }, "Key pose");
    this.note = element("div", { class: "hint", id: "live-note" });
    const row = element("div", { class: "row" });
    row.append(this.figures, this.record, this.keyPose);
    this.record.addEventListener("click", () => this.toggleRecord());
    this.keyPose.addEventListener("click", () => {
      const chain = this.chainDofs();
      app.request({ op: "key_pose", figure: this.figures.value, at: app.model.time,
        dofs: chain.length ? chain : app.model.selected.length ? app.model.selected : null });
    });
    container.replaceChildren(row, this.note, this.walking(), this.ik());
  }

  walking() {
    const box = element("div", { id: "walking-controls" });
    const node = element("input", { id: "walking-node", value: "walking", size: 10, title: "the node of `track run walking`" });
    const head = element("div", { class: "row" });
    head.append(element("b", {}, "walking"), node);
    box.append(head);
    for (const param of this.description.controls.walking || []) {
      const label = element("label", { title: param.help });
      const slider = element("input", { type: "range", min: param.low, max: param.high, step: (param.high - param.low) / 200,
        value: param.default, "data-param": param.name });
      const shown = element("span", {}, String(param.default));
      let last = 0;
      slider.addEventListener("input", () => {
        shown.textContent = Number(slider.value).toFixed(2);
        const now = performance.now();
        if (now - last < CONTROL_PERIOD) return;
        last = now;
        this.control(node.value, "walking", { [param.name]: Number(slider.value) });
      });
      slider.addEventListener("change", () => this.control(node.value, "walking", { [param.name]: Number(slider.value) }));
      label.append(element("span", {}, `${param.name}${param.unit ? ` (${param.unit})` : ""}`), slider, shown);
      box.append(label);
    }
    return box;
  }

  ik() {
    const box = element("div", { id: "ik-controls" });
    this.ikNode = element("input", { id: "ik-node", value: "ik", size: 6, title: "the node of `track run ik`" });
    this.root = element("input", { id: "ik-root", size: 10, placeholder: "root" });
    this.end = element("input", { id: "ik-end", size: 10, placeholder: "end" });
    const pick = (input, what) => {
      const button = element("button", { id: `pick-ik-${what}` }, "pick");
      button.addEventListener("click", () => {
        button.classList.add("active");
        this.app.pick(`ik ${what}`, (node) => {
          input.value = node || "";
          this.app.highlightPicks([this.root.value, this.end.value].filter(Boolean));
          return false;
        }, () => button.classList.remove("active"));
      });
      return button;
    };
    const send = element("button", { id: "ik-send", title: "make the IK generator drive this chain" }, "Use chain");
    send.addEventListener("click", () => this.control(this.ikNode.value, "ik", { root: this.root.value, end: this.end.value }));
    const place = element("button", { id: "ik-place", title: "click in the 3D view: on a joint, or on the floor" },
      "place target");
    place.addEventListener("click", () => {
      place.classList.add("active");
      this.app.pick("ik target", (node, floorPoint) => {
        const point = node ? this.app.worldOf(node) : floorPoint;
        if (!point) return true;
        this.control(this.ikNode.value, "ik", { goal: point });
        return false;
      }, () => place.classList.remove("active"));
    });
    this.app.view.markers = () => this.markers();
    const rows = [element("div", { class: "row" }), element("div", { class: "row" })];
    rows[0].append(element("b", {}, "IK"), this.ikNode, send, place);
    rows[1].append(this.root, pick(this.root, "root"), this.end, pick(this.end, "end"));
    box.append(...rows, element("div", { class: "hint" },
      "a Spaceball through `track devices`, or Ctrl-drag in the 3D view, moves the target; Key pose keys the chain"));
    return box;
  }

  chainDofs() {
    return this.chain || [];
  }

  /** The live IK figure's end node (cyan), which follows the target (drawn white with its axes, as the IK
   * generator publishes it with each frame). */
  markers() {
    const out = [];
    const figure = this.app.view.live.get(this.ikNode.value), end = this.end.value || "r_hand";
    if (figure && figure.drawn && figure.node(end) >= 0) out.push({ position: figure.position(figure.node(end)), color: [0.3, 0.9, 1] });
    return out;
  }

  async control(node, generator, values) {
    const reply = await this.app.request({ op: "control", node, generator, set: values });
    if (reply && generator === "ik") this.chain = reply.dofs || [];
  }

  async toggleRecord() {
    const recording = this.state.recording;
    if (recording) {
      await this.app.request({ op: "record", action: "stop" });
    } else if (!this.figures.value) {
      this.app.error("no figure on the bus to record");
    } else {
      const reply = await this.app.request({ op: "record", action: "start", figure: this.figures.value,
        at: this.app.model.time });
      const left = reply ? reply.left_out : [];
      this.leftOut = left.length ? ` (${reply.dofs} DOFs; not in this figure, left out: ${left.slice(0, 4).join(", ")}`
        + `${left.length > 4 ? `, ... ${left.length} in all` : ""})` : "";
    }
  }

  /** A bus message relayed by the server: live figures' skeletons and frames. */
  busMessage(kind, name, fields) {
    if (name === this.app.model.figure) return;
    const view = this.app.view;
    if (kind === "skeleton") {
      view.addLive(fields);
      this.listFigures();
    } else if (kind === "frame") {
      const figure = view.live.get(name);
      if (figure && figure.receive(fields)) view.changed = true;
    }
  }

  listFigures() {
    const names = [...this.app.view.live.keys()], chosen = this.figures.value;
    this.figures.replaceChildren(...names.map((n) => new Option(n, n)));
    if (names.includes(chosen)) this.figures.value = chosen;
  }

  /** The server's `studio/live` status. */
  status(fields) {
    this.state = fields;
    this.record.textContent = fields.recording ? `Stop (${fields.recording.frames} frames)` : "Record";
    this.record.classList.toggle("active", Boolean(fields.recording));
    this.note.textContent = fields.recording ? `recording ${fields.recording.figure}${this.leftOut || ""}` : "";
  }

  /** The play head moved: the server publishes the edited motion there (at most once per drawing). */
  playhead(t) {
    if (t === this.lastPlayhead) return;
    this.lastPlayhead = t;
    this.app.send({ op: "playhead", t });
  }

  statusItems() {
    const alive = Object.entries(this.state.nodes || {}).filter(([, n]) => n.age < 3).map(([name]) => name);
    return [["bus", this.state.bus ? "connected" : "down"], ["published", String(this.state.published || 0)],
      ["nodes", alive.join(", ") || "-"]];
  }
}
