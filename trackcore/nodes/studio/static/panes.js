// Resizable panes: dragging a splitter sets the size of the pane beside it that does not grow.

export function attachSplitters(root, onResize) {
  for (const splitter of root.querySelectorAll(".splitter")) {
    const vertical = splitter.classList.contains("v");
    const previous = splitter.previousElementSibling, next = splitter.nextElementSibling;
    const pane = splitter.dataset.resize === "next" || previous.classList.contains("grow") ? next : previous;
    const sign = pane === previous ? 1 : -1;
    splitter.addEventListener("pointerdown", (event) => {
      event.preventDefault();
      splitter.setPointerCapture(event.pointerId);
      splitter.classList.add("dragging");
      const start = vertical ? event.clientX : event.clientY;
      const size = vertical ? pane.getBoundingClientRect().width : pane.getBoundingClientRect().height;
      const move = (e) => {
        const delta = ((vertical ? e.clientX : e.clientY) - start) * sign;
        pane.style.flex = `0 0 ${Math.max(60, size + delta)}px`;
        onResize();
      };
      const up = () => {
        splitter.classList.remove("dragging");
        splitter.removeEventListener("pointermove", move);
        splitter.removeEventListener("pointerup", up);
      };
      splitter.addEventListener("pointermove", move);
      splitter.addEventListener("pointerup", up);
    });
  }
}
