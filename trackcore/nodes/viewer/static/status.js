// The status line: frames received and drawn per second over the last second, latency smoothed, links.

export class Rates {
  constructor() {
    this.counts = { received: 0, drawn: 0 };
    this.since = performance.now();
    this.smoothed = null;
    this.busy = 0;
  }

  /** Time spent building and drawing one picture, in milliseconds. */
  work(ms) {
    this.busy += ms;
  }

  count(what) {
    this.counts[what]++;
  }

  /** A publish-to-draw delay in milliseconds (bus stamps are wall-clock, like performance.timeOrigin). */
  latency(ms) {
    this.smoothed = this.smoothed === null ? ms : 0.9 * this.smoothed + 0.1 * ms;
  }

  /** Once a second, write the rates into `stats`. */
  update(now, stats) {
    const elapsed = (now - this.since) / 1000;
    if (elapsed < 1) return;
    stats.receivedPerSecond = this.counts.received / elapsed;
    stats.drawnPerSecond = this.counts.drawn / elapsed;
    stats.latencyMs = this.smoothed;
    stats.drawMsPerSecond = this.busy / elapsed;
    this.counts = { received: 0, drawn: 0 };
    this.busy = 0;
    this.since = now;
  }
}

/** Fill `element` with the status line of `stats`, the relay's last status message and the pause state. */
export function renderStatus(element, stats, relay, paused) {
  const latency = stats.latencyMs === null ? "-" : `${stats.latencyMs.toFixed(1)} ms`;
  const items = [
    ["figures", `${stats.figures.length}`],
    ["received", `${stats.receivedPerSecond.toFixed(0)}/s`],
    ["drawn", `${stats.drawnPerSecond.toFixed(0)}/s`],
    ["latency", latency],
    ["dropped", `${stats.dropped}`],
    ["bus", stats.bus, stats.bus === "connected" ? "ok" : "bad"],
    ["viewer", stats.relay, stats.relay === "connected" ? "ok" : "bad"],
  ];
  if (paused) items.push(["display", "paused", "bad"]);
  if (stats.inputSent) items.push(["trackball", `${stats.inputSent} events`]);
  const nodes = relay ? Object.keys(relay.nodes).filter((n) => relay.nodes[n].age < 3).join(", ") : "";
  if (nodes) items.push(["nodes", nodes]);
  element.replaceChildren(...items.map(([label, value, tone]) => {
    const span = document.createElement("span");
    const name = document.createElement("b");
    span.className = tone ? `item ${tone}` : "item";
    name.textContent = label;
    span.append(name, " ", value);
    return span;
  }));
}
