// Rates for the status line: frames received and drawn per second over the last second, latency smoothed.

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
