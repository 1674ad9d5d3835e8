// The hierarchy graph (the paper's Fig. 2a): the node_3D tree drawn top-down in SVG, one glyph per
// node type. Clicking a node picks it: a JOINT selects its track, a NEUTRAL its joint's tracks.

const SVG = "http://www.w3.org/2000/svg";
const DX = 84, DY = 13, PAD = 12;
const TYPES = {
  NEUTRAL: "hollow circle: a fixed offset",
  JOINT: "one DOF: a filled circle rotates, a square translates",
  FREE: "diamond: a free rigid transform",
  FIGURE: "triangle: a mesh",
  CAMERA: "rectangle: a camera",
};

function element(name, attributes, parent) {
  const out = document.createElementNS(SVG, name);
  for (const [key, value] of Object.entries(attributes)) out.setAttribute(key, value);
  if (parent) parent.append(out);
  return out;
}

function glyph(node, parent) {
  if (node.type === "JOINT" && node.kind === "translational") return element("rect", { x: -4, y: -4, width: 8, height: 8 }, parent);
  if (node.type === "JOINT") return element("circle", { r: 4 }, parent);
  if (node.type === "FREE") return element("path", { d: "M0,-5L5,0L0,5L-5,0Z" }, parent);
  if (node.type === "FIGURE") return element("path", { d: "M0,-5L5,4L-5,4Z" }, parent);
  if (node.type === "CAMERA") return element("rect", { x: -5, y: -3, width: 10, height: 6 }, parent);
  return element("circle", { r: 3.5, class: "hollow" }, parent);
}

export class HierarchyGraph {
  constructor(container, onClick) {
    this.container = container;
    this.onClick = onClick;
    this.nodes = new Map();  // name -> <g>
  }

  /** Lay out and draw the hierarchy of a skeleton message. */
  show(hierarchy) {
    const nodes = hierarchy.nodes, index = new Map(nodes.map((n, i) => [n.name, i]));
    const children = nodes.map(() => []);
    nodes.forEach((n, i) => { if (n.parent !== null && n.parent !== undefined) children[index.get(n.parent)].push(i); });
    const heads = new Map();
    for (const group of hierarchy.groups || []) heads.set(group.nodes[0], group.name);
    const x = new Float64Array(nodes.length), depth = new Int32Array(nodes.length);
    let leaves = 0;
    const place = (i, d) => {
      depth[i] = d;
      if (!children[i].length) { x[i] = leaves++; return; }
      for (const c of children[i]) place(c, d + 1);
      x[i] = (x[children[i][0]] + x[children[i][children[i].length - 1]]) / 2;
    };
    nodes.forEach((n, i) => { if (n.parent === null || n.parent === undefined) place(i, 0); });
    const width = PAD * 2 + Math.max(1, leaves) * DX + 80, height = PAD * 2 + (Math.max(...depth) + 1) * DY;
    const svg = element("svg", { width, height, viewBox: `0 0 ${width} ${height}` });
    const at = (i) => [PAD + 10 + x[i] * DX, PAD + depth[i] * DY];
    const edges = element("g", { class: "edges" }, svg);
    nodes.forEach((n, i) => {
      if (n.parent === null || n.parent === undefined) return;
      const [x0, y0] = at(index.get(n.parent)), [x1, y1] = at(i);
      element("path", { d: `M${x0},${y0}L${x1},${y1}` }, edges);
    });
    this.nodes.clear();
    nodes.forEach((node, i) => {
      const [px, py] = at(i);
      const g = element("g", { class: `node type-${node.type}`, transform: `translate(${px},${py})`, "data-node": node.name }, svg);
      glyph(node, g);
      const title = element("title", {}, g);
      title.textContent = `${node.name} (${node.type}${node.kind ? `, ${node.kind}` : ""})`;
      if (heads.has(i) || !children[i].length) {
        const label = element("text", { x: 7, y: 3 }, g);
        label.textContent = heads.get(i) || node.name;
      }
      g.addEventListener("click", (event) => this.onClick(node.name, event));
      this.nodes.set(node.name, g);
    });
    const legend = document.createElement("div");
    legend.className = "legend";
    legend.textContent = Object.keys(TYPES).join(" \u00b7 ");
    legend.title = Object.entries(TYPES).map(([k, v]) => `${k}: ${v}`).join("\n");
    this.container.replaceChildren(legend, svg);
  }

  /** Mark the nodes whose names are in `names` (a Set) as selected. */
  mark(names) {
    for (const [name, g] of this.nodes) g.classList.toggle("selected", names.has(name));
  }
}
