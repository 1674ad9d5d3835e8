// The WebSocket to the relay, opened again by itself whenever it closes (viewer restarted, network blip).

export class Connection {
  /** `onFrame(ArrayBuffer)` for bus frames, `onJson(object)` for relay messages, `onState(bool)`. */
  constructor(url, { onFrame, onJson, onState }) {
    this.url = url;
    this.handlers = { onFrame, onJson, onState };
    this.delay = 250;
    this.socket = null;
    this.opened = 0;
    this.open();
  }

  open() {
    const socket = new WebSocket(this.url);
    socket.binaryType = "arraybuffer";
    socket.onopen = () => {
      this.delay = 250;
      this.opened++;
      this.handlers.onState(true);
    };
    socket.onmessage = (event) => {
      if (typeof event.data === "string") this.handlers.onJson(JSON.parse(event.data));
      else this.handlers.onFrame(event.data);
    };
    socket.onclose = () => {
      this.handlers.onState(false);
      setTimeout(() => this.open(), this.delay);
      this.delay = Math.min(2000, this.delay * 2);
    };
    this.socket = socket;
  }

  get connected() {
    return this.socket !== null && this.socket.readyState === WebSocket.OPEN;
  }

  /** Send an object as JSON; false when not connected. */
  send(object) {
    if (!this.connected) return false;
    this.socket.send(JSON.stringify(object));
    return true;
  }
}
