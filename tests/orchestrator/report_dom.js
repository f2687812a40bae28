// Runs the script of a report.html (argv[2]) on a minimal DOM of our own, then, for each chart:
// the number of SVG paths drawn, the hover text at the middle of the plot, and the x tick
// labels before and after one wheel step (zoom in). Prints them as JSON.
"use strict";
const fs = require("fs");
const page = fs.readFileSync(process.argv[2], "utf8");
const script = page.slice(page.indexOf("<script>") + 8, page.lastIndexOf("</script>"));

class Node {
  constructor(tag) { this.tag = tag; this.attrs = {}; this.children = []; this.listeners = {};
                     this.textContent = ""; this.style = {}; }
  setAttribute(k, v) { this.attrs[k] = String(v); }
  appendChild(c) { this.children.push(c); c.parent = this; return c; }
  removeChild(c) { this.children = this.children.filter(x => x !== c); }
  get firstChild() { return this.children[0] || null; }
  addEventListener(type, fn) { this.listeners[type] = fn; }
  getBoundingClientRect() { return {left: 0, top: 0, width: 720, height: 300}; }
  all(tag) { return this.children.flatMap(c => (c.tag === tag ? [c] : []).concat(c.all(tag))); }
}
const figures = {};
global.document = {
  createElementNS: (_ns, tag) => new Node(tag),
  createElement: tag => new Node(tag),
  getElementById: id => (figures[id] = figures[id] || new Node("div")),
};
global.window = {addEventListener: () => {}};
new Function(script)();

const out = {};
for (const id in figures) {
  const figure = figures[id];
  const svg = figure.children.find(c => c.tag === "svg");
  const tip = figure.children.find(c => c.tag === "pre");
  const ticks = () => svg.all("text").filter(t => t.attrs.class === "tick" &&
                                              t.attrs["text-anchor"] === "middle")
                                     .map(t => t.textContent);
  const before = ticks();
  svg.listeners.mousemove({clientX: 391, clientY: 127});
  const text = tip.textContent;
  svg.listeners.wheel({clientX: 391, clientY: 127, deltaY: -1, preventDefault: () => {}});
  out[id] = {paths: svg.all("path").length, tip: text, ticks: before, zoomed_ticks: ticks()};
}
console.log(JSON.stringify(out));
