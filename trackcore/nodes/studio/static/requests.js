// Requests to the studio server: each gets an id and a promise of its reply. A drag has at most two
// requests on their way (the server answers in order, so the second is applied as soon as the first is
// done); beyond that only the newest position waits, so the server is never behind the pointer by more
// than a couple of edits, however fast the pointer moves.

const IN_FLIGHT = 2;

export class Requests {
  constructor(connection) {
    this.connection = connection;
    this.next = 1;
    this.waiting = new Map();  // id -> {resolve, reject, drag}
    this.drags = new Map();  // drag id -> {busy, pending}
    this.onError = () => {};
  }

  /** Send `{op, ...fields}`; resolves with the reply (an update, a result...), rejects with an error message. */
  send(fields, drag = null) {
    const id = this.next++;
    const request = { id, ...fields };
    if (drag !== null) request.drag = drag;
    return new Promise((resolve, reject) => {
      if (!this.connection.send(request)) {
        reject(new Error("not connected to the studio"));
        return;
      }
      this.waiting.set(id, { resolve, reject, drag });
    });
  }

  /** One step of drag `drag`: sent now if nothing of this drag is on its way, else kept as the newest.
   * `hooks.sent()` is called when it goes, `hooks.replied()` when its answer is in. */
  drag(drag, fields, hooks = {}) {
    const state = this.drags.get(drag) || { busy: 0, pending: null };
    this.drags.set(drag, state);
    if (state.busy >= IN_FLIGHT) {
      state.pending = { fields, hooks };
      return;
    }
    state.busy++;
    const token = hooks.sent ? hooks.sent() : null;
    const done = () => {
      state.busy--;
      if (hooks.replied) hooks.replied(token);
      const pending = state.pending;
      state.pending = null;
      if (pending) this.drag(drag, pending.fields, pending.hooks);
      else if (state.ended && !state.busy) this.drags.delete(drag);
    };
    this.send(fields, drag).then(done, (error) => { this.onError(error.message); done(); });
  }

  /** The drag is over (its last step may still be on its way). */
  end(drag) {
    const state = this.drags.get(drag);
    if (!state) return;
    state.ended = true;
    if (!state.busy && !state.pending) this.drags.delete(drag);
  }

  /** Idle: no request is waiting for its reply. */
  get idle() {
    return this.waiting.size === 0 && ![...this.drags.values()].some((d) => d.busy || d.pending);
  }

  /** A message from the server: settles the request it answers (`reply`); false when it answers none. */
  settle(kind, fields) {
    const reply = fields.reply;
    if (reply === null || reply === undefined || !this.waiting.has(reply)) return false;
    const { resolve, reject } = this.waiting.get(reply);
    this.waiting.delete(reply);
    if (kind === "error") reject(new Error(fields.message));
    else resolve(fields);
    return true;
  }

  /** The connection closed: everything waiting fails. */
  fail() {
    for (const { reject } of this.waiting.values()) reject(new Error("the studio closed the connection"));
    this.waiting.clear();
    this.drags.clear();
  }
}
