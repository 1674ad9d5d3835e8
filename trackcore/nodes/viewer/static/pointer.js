// Trackball emulation: with Ctrl held, drags and the wheel in the view are sent to the relay,
// which publishes them as input/trackball events (a drag rotates; Shift or the right button translates).

export function isTrackballEvent(event) {
  return event.ctrlKey;
}

/** Send Ctrl-drags on `element` through `send(object)`; `count()` is called for each event sent. */
export function attachTrackball(element, send, count) {
  let held = false;
  const message = (event, buttons, wheel = 0) => {
    const box = element.getBoundingClientRect();
    return {
      type: "pointer",
      x: (2 * (event.clientX - box.left)) / box.width - 1,
      y: 1 - (2 * (event.clientY - box.top)) / box.height,
      buttons, shift: event.shiftKey, wheel,
    };
  };
  const forward = (object) => { if (send(object)) count(); };
  element.addEventListener("pointerdown", (event) => {
    if (!isTrackballEvent(event)) return;
    held = true;
    element.setPointerCapture(event.pointerId);
    forward(message(event, event.buttons & 3));
  });
  element.addEventListener("pointermove", (event) => {
    if (held) forward(message(event, event.buttons & 3));
  });
  const release = (event) => {
    if (!held) return;
    held = false;
    forward(message(event, 0));
  };
  element.addEventListener("pointerup", release);
  element.addEventListener("pointercancel", release);
  element.addEventListener("wheel", (event) => {
    if (!isTrackballEvent(event)) return;
    event.preventDefault();
    forward(message(event, 0, -Math.sign(event.deltaY) * 0.1));
  }, { passive: false });
}
