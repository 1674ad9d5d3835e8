// The track browser: every DOF (and scalar track) by name with its key count; type to filter, Enter
// selects what is listed; a click selects one track, Ctrl-click adds or removes, Shift-click a range.

export class TrackBrowser {
  constructor(search, list, model, onSelect) {
    this.search = search;
    this.list = list;
    this.model = model;
    this.onSelect = onSelect;
    this.items = new Map();
    this.anchor = null;
    this.shownVersion = -1;
    search.addEventListener("input", () => this.filter());
    search.addEventListener("keydown", (event) => {
      if (event.key === "Enter") {
        event.preventDefault();
        const names = this.visible();
        if (names.length) this.onSelect(names, false);
      } else if (event.key === "Escape") {
        search.value = "";
        this.filter();
        search.blur();
      }
    });
  }

  /** Build the list for a new session. */
  fill() {
    this.items = new Map();
    this.shownVersion = -1;
    const rows = this.model.names().map((name) => {
      const row = document.createElement("div");
      row.className = "track";
      row.dataset.dof = name;
      const label = document.createElement("span");
      label.textContent = name;
      const count = document.createElement("span");
      count.className = "count";
      row.append(label, count);
      row.addEventListener("click", (event) => this.click(name, event));
      this.items.set(name, { row, count });
      return row;
    });
    this.list.replaceChildren(...rows);
    this.filter();
    this.refresh();
  }

  click(name, event) {
    const names = this.visible();
    if (event.shiftKey && this.anchor && names.includes(this.anchor)) {
      const [a, b] = [names.indexOf(this.anchor), names.indexOf(name)].sort((p, q) => p - q);
      this.onSelect(names.slice(a, b + 1), event.ctrlKey || event.metaKey);
      return;
    }
    this.anchor = name;
    if (event.ctrlKey || event.metaKey) this.onSelect([name], "toggle");
    else this.onSelect([name], false);
  }

  visible() {
    return [...this.items].filter(([, item]) => !item.row.hidden).map(([name]) => name);
  }

  filter() {
    const words = this.search.value.toLowerCase().split(/\s+/).filter(Boolean);
    for (const [name, item] of this.items) {
      const lower = name.toLowerCase();
      item.row.hidden = !words.every((w) => lower.includes(w));
    }
  }

  /** Key counts and the selection, as they are now. */
  refresh() {
    if (this.shownVersion !== this.model.timing) {
      for (const [name, item] of this.items) {
        const track = this.model.tracks.get(name);
        item.count.textContent = track ? String(track.t.length) : "-";
      }
      this.shownVersion = this.model.timing;
    }
    const selected = new Set(this.model.selected);
    for (const [name, item] of this.items) item.row.classList.toggle("selected", selected.has(name));
  }

  reveal(name) {
    const item = this.items.get(name);
    if (item && !item.row.hidden) item.row.scrollIntoView({ block: "nearest" });
  }
}
