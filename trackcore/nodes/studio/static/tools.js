// The tool panel: history, key inspector and slope modes, compress (previewed), Euler filter, correct
// (constraints by numbers or placed in the 3D view, effectors picked), concat and blend, retime by
// numbers. Each tool sends its numbers; the server runs the core function and answers.

const $ = (id) => document.getElementById(id);

const FIELDS = {
  floor: [["height", 1]],
  plane: [["point", 3], ["normal", 3]],
  sphere: [["center", 3], ["radius", 1]],
  cylinder: [["point", 3], ["axis", 3], ["radius", 1]],
};
const DEFAULTS = { floor: { height: [0] }, plane: { point: [0, 0, 0], normal: [0, 1, 0] },
  sphere: { center: [0, 1, 0], radius: [0.2] }, cylinder: { point: [0, 0, 0], axis: [0, 1, 0], radius: [0.2] } };

function number(text) {
  const value = Number(String(text).trim());
  return String(text).trim() === "" ? NaN : value;
}

function fixed(x, digits = 4) {
  return x === null || x === undefined ? "-" : Number(x.toPrecision(digits)).toString();
}

/** The figures of a compress or correct preview, as lines a person reads. */
export function describe(result) {
  if (result.tool === "compress") {
    const lines = [`${result.label || "compress"}: ${result.keys_after} of ${result.keys_before} keys kept ` +
      `(${(100 * result.kept_ratio).toFixed(1)} %)`];
    const errors = [];
    if (result.max_value_error_deg !== null) errors.push(`rotations ${fixed(result.max_value_error_deg)} deg`);
    if (result.max_value_error_units !== null) errors.push(`other tracks ${fixed(result.max_value_error_units)}`);
    if (result.max_position_error !== null) {
      errors.push(`joint positions ${fixed(result.max_position_error)} ` +
        `(${((100 * result.max_position_error) / result.body_height).toFixed(2)} % of the height)`);
    }
    lines.push(`largest error: ${errors.join(", ")}`);
    return lines.join("\n");
  }
  const unit = result.units || "units";
  const row = (label, r) => `${label}: ${r.violating_frames} violating frames, deepest penetration ` +
    `${fixed(r.deepest_penetration_units)} ${unit}, largest deviation ${fixed(r.largest_angle_deviation_rad)} rad` +
    (r.largest_angle_deviation_dof ? ` (${r.largest_angle_deviation_dof})` : "") +
    (r.largest_length_deviation_units ? `, ${fixed(r.largest_length_deviation_units)} ${unit}` : "");
  return [`${result.label || "correct"} on ${result.frames} frames`, row("before", result.before),
    row("after", result.after)].join("\n");
}

export class Tools {
  constructor(app) {
    this.app = app;
    this.constraints = [];
    this.pendingShown = false;
    this.modes();
    this.compress();
    this.correct();
    this.compose();
    this.retime();
    $("inspector").addEventListener("submit", (event) => { event.preventDefault(); this.setKey(); });
    $("euler").addEventListener("click", () => app.request({ op: "euler" }));
    $("apply").addEventListener("click", () => this.apply());
    $("discard").addEventListener("click", () => this.showPending(null));
  }

  // -- history and the selected key ------------------------------------------------------------------
  renderHistory() {
    const { history, position } = this.app.model;
    const shown = `${position}|${history.join("\n")}`;
    if (shown === this.historyShown) return;
    this.historyShown = shown;
    const list = $("history");
    list.replaceChildren(...history.map((label, i) => {
      const item = document.createElement("li");
      item.textContent = label;
      item.className = i === position ? "current" : i > position ? "undone" : "";
      item.addEventListener("click", () => this.app.request({ op: "go", position: i }));
      return item;
    }));
    list.children[position]?.scrollIntoView({ block: "nearest" });
  }

  renderKey() {
    const { model } = this.app, key = model.key;
    const track = key && model.tracks.get(key.dof);
    const fields = [$("key-t"), $("key-v"), $("key-s")];
    if (!track || key.index >= track.t.length) {
      this.keyShown = null;
      $("key-what").textContent = "no key selected";
      for (const field of fields) if (document.activeElement !== field) field.value = "";
      return;
    }
    const scale = model.scale(key.dof), mode = model.modes[track.m[key.index]];
    const values = [track.t[key.index], track.v[key.index] * scale, track.s[key.index] * scale];
    const shown = `${key.dof}#${key.index}|${values.join("|")}|${mode}`;
    if (shown === this.keyShown) return;
    this.keyShown = shown;
    fields.forEach((field, i) => { if (document.activeElement !== field) field.value = fixed(values[i], 7); });
    $("key-what").textContent = `${key.dof} #${key.index} (${model.unit(key.dof)}, ${mode})`;
    for (const button of $("modes").children) button.classList.toggle("active", button.dataset.mode === mode);
  }

  setKey() {
    const { model } = this.app, key = model.key;
    const track = key && model.tracks.get(key.dof);
    if (!track) return this.app.error("select a key first");
    const scale = model.scale(key.dof), fields = { op: "set_key", dof: key.dof, index: key.index };
    const current = [track.t[key.index], track.v[key.index] * scale, track.s[key.index] * scale];
    ["t", "v", "s"].forEach((name, i) => {
      const value = number($(`key-${name}`).value);
      if (Number.isNaN(value)) return;
      if (fixed(value, 7) !== fixed(current[i], 7)) fields[name] = i === 0 ? value : value / scale;
    });
    if (Object.keys(fields).length > 3) this.app.request(fields);
  }

  modes() {
    for (const mode of ["cardinal", "clamped", "flat", "linear", "free", "stepped"]) {
      const button = document.createElement("button");
      button.textContent = mode;
      button.dataset.mode = mode;
      button.addEventListener("click", () => {
        const keys = this.app.model.keys.length ? this.app.model.keys : this.app.model.key ? [this.app.model.key] : [];
        if (!keys.length) return this.app.error("select keys first");
        this.app.request({ op: "set_mode", mode, keys: keys.map(({ dof, index }) => ({ dof, index })) });
      });
      $("modes").append(button);
    }
  }

  // -- previews ------------------------------------------------------------------------------------
  showPending(result) {
    this.pendingShown = result !== null && !result.applied;
    $("pending").textContent = result === null ? "nothing to apply" : (result.applied ? "applied: " : "") + describe(result);
    $("apply").disabled = $("discard").disabled = !this.pendingShown;
  }

  async preview(fields) {
    $("pending").textContent = `${fields.op}: computing\u2026`;
    const result = await this.app.request({ ...fields, preview: true });
    if (result) this.showPending(result);
  }

  async apply() {
    $("apply").disabled = true;
    const result = await this.app.request({ op: "apply" });
    if (result) this.showPending(result);
  }

  compress() {
    const fields = () => ({ op: "compress", tolerance: $("compress-tolerance").value.trim(),
      metric: $("compress-metric").value, method: $("compress-method").value });
    let timer = null;
    const later = () => {
      clearTimeout(timer);
      timer = setTimeout(() => this.preview(fields()), 400);
    };
    $("compress").addEventListener("click", () => { clearTimeout(timer); this.preview(fields()); });
    $("compress-tolerance").addEventListener("input", later);
    $("compress-tolerance").addEventListener("keydown", (event) => {
      if (event.key === "Enter") { clearTimeout(timer); this.preview(fields()); }
    });
    for (const id of ["compress-metric", "compress-method"]) $(id).addEventListener("change", later);
  }

  // -- correct ---------------------------------------------------------------------------------------
  correct() {
    for (const kind of Object.keys(FIELDS)) {
      $(`add-${kind}`).addEventListener("click", () => this.addConstraint(kind));
    }
    $("pick-effectors").addEventListener("click", () => {
      const button = $("pick-effectors");
      if (button.classList.contains("active")) {
        this.app.pick(null);
        return;
      }
      button.classList.add("active");
      this.app.pick("effectors", (node) => {
        const names = this.names($("effectors").value);
        const at = names.indexOf(node);
        if (at >= 0) names.splice(at, 1); else names.push(node);
        $("effectors").value = names.join(", ");
        this.app.highlightPicks(names);
        return true;
      }, () => button.classList.remove("active"));
    });
    $("correct").addEventListener("click", () => {
      this.preview({ op: "correct", constraints: this.constraintValues(), effectors: this.names($("effectors").value),
        chains: this.names($("chains").value).length ? this.names($("chains").value) : null,
        thickness: number($("thickness").value) });
    });
  }

  names(text) {
    return text.split(",").map((n) => n.trim()).filter(Boolean);
  }

  addConstraint(kind, values = DEFAULTS[kind]) {
    const row = document.createElement("div");
    row.className = "constraint";
    row.dataset.kind = kind;
    const name = document.createElement("b");
    name.textContent = kind;
    row.append(name);
    for (const [field, size] of FIELDS[kind]) {
      const label = document.createElement("span");
      label.textContent = field;
      row.append(label);
      for (let i = 0; i < size; i++) {
        const input = document.createElement("input");
        input.dataset.field = field;
        input.value = values[field][i];
        input.addEventListener("input", () => this.showConstraints());
        row.append(input);
      }
    }
    if (kind === "sphere" || kind === "cylinder") {
      const inside = document.createElement("label");
      inside.innerHTML = '<input type="checkbox" data-field="inside"> inside';
      inside.addEventListener("change", () => this.showConstraints());
      row.append(inside);
    }
    const place = document.createElement("button");
    place.textContent = "place";
    place.title = "click in the 3D view: on a joint, or on the floor";
    place.addEventListener("click", () => {
      place.classList.add("active");
      this.app.pick("place", (node, floorPoint) => {
        const point = node ? this.app.worldOf(node) : floorPoint;
        if (!point) return false;
        const target = kind === "floor" ? [point[1]] : point;
        const field = kind === "floor" ? "height" : kind === "sphere" ? "center" : "point";
        [...row.querySelectorAll(`input[data-field="${field}"]`)].forEach((input, i) => { input.value = fixed(target[i], 6); });
        this.showConstraints();
        return false;
      }, () => place.classList.remove("active"));
    });
    const remove = document.createElement("button");
    remove.textContent = "\u00d7";
    remove.addEventListener("click", () => { row.remove(); this.showConstraints(); });
    row.append(place, remove);
    $("constraints").append(row);
    this.showConstraints();
  }

  constraintValues() {
    return [...$("constraints").children].map((row) => {
      const out = { kind: row.dataset.kind };
      for (const [field, size] of FIELDS[row.dataset.kind]) {
        const numbers = [...row.querySelectorAll(`input[data-field="${field}"]`)].map((input) => number(input.value));
        out[field] = size === 1 ? numbers[0] : numbers;
      }
      const inside = row.querySelector('input[data-field="inside"]');
      if (inside) out.inside = inside.checked;
      return out;
    });
  }

  showConstraints() {
    this.app.showConstraints(this.constraintValues().filter((c) =>
      Object.values(c).flat().every((v) => typeof v !== "number" || Number.isFinite(v))));
  }

  // -- concat, blend, retime ---------------------------------------------------------------------------
  compose() {
    $("concat").addEventListener("click", () => this.app.request({ op: "concat", file: $("second-file").value.trim(),
      mode: $("compose-mode").value, delay: number($("delay").value) }));
    $("blend").addEventListener("click", () => this.app.request({ op: "blend", file: $("second-file").value.trim(),
      mode: $("compose-mode").value, start: number($("blend-start").value), end: number($("blend-end").value) }));
  }

  retime() {
    $("retime").addEventListener("click", () => {
      const { model } = this.app, mode = $("retime-mode").value;
      const fields = { op: "retime", mode, at: number($("retime-at").value), to: number($("retime-to").value) };
      if (mode === "shift") fields.side = $("retime-side").value;
      if (mode === "squeeze-stretch") {
        const left = $("retime-left").value.trim() || (model.marks.left ?? ""), right = $("retime-right").value.trim() || (model.marks.right ?? "");
        if (String(left) !== "") fields.left = number(left);
        if (String(right) !== "") fields.right = number(right);
      }
      const selected = model.selected.filter((n) => model.tracks.has(n));
      if ($("retime-selected").checked) fields.dofs = selected;
      this.app.request(fields);
    });
  }
}
