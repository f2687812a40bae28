// The charts of report.html: each chart's data is in the page (CHARTS), drawn as inline SVG.
// Wheel: zoom around the cursor; drag: pan; double-click: the whole run again;
// hover: the values of every series at the nearest sample.
(function () {
  "use strict";
  const NS = "http://www.w3.org/2000/svg";
  const W = 720, H = 300, M = {l: 62, r: 12, t: 10, b: 36};
  const COLORS = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b"];

  function el(name, attrs, parent) {
    const node = document.createElementNS(NS, name);
    for (const key in attrs) node.setAttribute(key, attrs[key]);
    if (parent) parent.appendChild(node);
    return node;
  }

  function extent(chart) {
    let x0 = Infinity, x1 = -Infinity, y0 = Infinity, y1 = -Infinity;
    for (const s of chart.series) {
      for (const v of s.x) { if (v < x0) x0 = v; if (v > x1) x1 = v; }
      for (const v of s.y) { if (v < y0) y0 = v; if (v > y1) y1 = v; }
    }
    if (x1 <= x0) x1 = x0 + 1;
    if (y1 <= y0) { y0 -= 0.5; y1 += 0.5; }
    const pad = 0.04 * (y1 - y0);
    const view = {x0: x0, x1: x1, y0: y0 - pad, y1: y1 + pad};
    return chart.equal ? equalize(view) : view;
  }

  function equalize(v) {   // one metre the same length on both axes
    const sx = (v.x1 - v.x0) / (W - M.l - M.r), sy = (v.y1 - v.y0) / (H - M.t - M.b);
    const s = Math.max(sx, sy), cx = (v.x0 + v.x1) / 2, cy = (v.y0 + v.y1) / 2;
    const hw = s * (W - M.l - M.r) / 2, hh = s * (H - M.t - M.b) / 2;
    return {x0: cx - hw, x1: cx + hw, y0: cy - hh, y1: cy + hh};
  }

  function ticks(a, b) {
    const raw = (b - a) / 6, mag = Math.pow(10, Math.floor(Math.log10(raw)));
    const step = [1, 2, 5, 10].map(m => m * mag).find(s => s >= raw);
    const out = [];
    for (let v = Math.ceil(a / step) * step; v <= b; v += step) out.push(+v.toPrecision(12));
    return out;
  }

  function render(box) {
    const chart = box.chart, v = box.view, svg = box.svg;
    while (svg.firstChild) svg.removeChild(svg.firstChild);
    const px = x => M.l + (x - v.x0) / (v.x1 - v.x0) * (W - M.l - M.r);
    const py = y => H - M.b - (y - v.y0) / (v.y1 - v.y0) * (H - M.t - M.b);
    box.px = px; box.py = py;
    el("rect", {x: M.l, y: M.t, width: W - M.l - M.r, height: H - M.t - M.b,
                fill: "white", stroke: "#999"}, svg);
    for (const t of ticks(v.x0, v.x1)) {
      el("line", {x1: px(t), x2: px(t), y1: M.t, y2: H - M.b, stroke: "#eee"}, svg);
      el("text", {x: px(t), y: H - M.b + 14, "text-anchor": "middle", class: "tick"}, svg)
        .textContent = t;
    }
    for (const t of ticks(v.y0, v.y1)) {
      el("line", {x1: M.l, x2: W - M.r, y1: py(t), y2: py(t), stroke: "#eee"}, svg);
      el("text", {x: M.l - 4, y: py(t) + 4, "text-anchor": "end", class: "tick"}, svg)
        .textContent = t;
    }
    el("text", {x: (W + M.l) / 2, y: H - 4, "text-anchor": "middle"}, svg).textContent =
      chart.xlabel;
    el("text", {x: 12, y: H / 2, transform: `rotate(-90 12 ${H / 2})`,
                "text-anchor": "middle"}, svg).textContent = chart.ylabel;
    el("clipPath", {id: chart.id + "-clip"}, svg).appendChild(
      el("rect", {x: M.l, y: M.t, width: W - M.l - M.r, height: H - M.t - M.b}));
    const plot = el("g", {"clip-path": `url(#${chart.id}-clip)`}, svg);
    chart.series.forEach((s, i) => {
      let d = "";
      for (let k = 0; k < s.x.length; k++) d += (k ? "L" : "M") + px(s.x[k]).toFixed(1) +
        "," + py(s.y[k]).toFixed(1);
      el("path", {d: d, fill: "none", stroke: s.color || COLORS[i % COLORS.length],
                  "stroke-width": 1.4, "stroke-dasharray": s.dash ? "5,3" : "none"}, plot);
    });
    box.cursor = el("g", {}, svg);
  }

  function hover(box, event) {
    const rect = box.svg.getBoundingClientRect();
    const mx = (event.clientX - rect.left) / rect.width * W;
    const my = (event.clientY - rect.top) / rect.height * H;
    const v = box.view, chart = box.chart;
    const x = v.x0 + (mx - M.l) / (W - M.l - M.r) * (v.x1 - v.x0);
    const y = v.y0 + (H - M.b - my) / (H - M.t - M.b) * (v.y1 - v.y0);
    while (box.cursor.firstChild) box.cursor.removeChild(box.cursor.firstChild);
    const lines = [];
    let k = nearest(chart, x, y);
    chart.series.forEach((s, i) => {
      const j = chart.equal ? k : nearestX(s.x, x);
      if (j < 0 || j >= s.x.length) return;
      el("circle", {cx: box.px(s.x[j]), cy: box.py(s.y[j]), r: 3,
                    fill: s.color || COLORS[i % COLORS.length]}, box.cursor);
      const when = s.t ? ` at t = ${s.t[j].toFixed(2)} s` : "";
      lines.push(`${s.name}: ${chart.equal ? "(" + s.x[j].toPrecision(5) + ", " : ""}` +
                 `${s.y[j].toPrecision(5)}${chart.equal ? ")" : ""}${when}`);
    });
    const head = chart.equal ? "" : `${chart.xlabel} ${x.toPrecision(5)}\n`;
    box.tip.textContent = head + lines.join("\n");
  }

  function nearestX(xs, x) {   // xs ascending
    let lo = 0, hi = xs.length - 1;
    while (hi - lo > 1) { const mid = (lo + hi) >> 1; if (xs[mid] < x) lo = mid; else hi = mid; }
    return Math.abs(xs[lo] - x) <= Math.abs(xs[hi] - x) ? lo : hi;
  }

  function nearest(chart, x, y) {   // a plan view: the sample of the first series nearest
    if (!chart.equal) return -1;
    const s = chart.series[chart.series.length - 1];
    let best = 0, bestD = Infinity;
    for (let k = 0; k < s.x.length; k++) {
      const d = (s.x[k] - x) ** 2 + (s.y[k] - y) ** 2;
      if (d < bestD) { bestD = d; best = k; }
    }
    return best;
  }

  function attach(box) {
    const svg = box.svg;
    svg.addEventListener("wheel", e => {
      e.preventDefault();
      const rect = svg.getBoundingClientRect(), v = box.view;
      const fx = ((e.clientX - rect.left) / rect.width * W - M.l) / (W - M.l - M.r);
      const fy = (H - M.b - (e.clientY - rect.top) / rect.height * H) / (H - M.t - M.b);
      const z = e.deltaY > 0 ? 1.25 : 0.8, cx = v.x0 + fx * (v.x1 - v.x0),
        cy = v.y0 + fy * (v.y1 - v.y0);
      box.view = {x0: cx - (cx - v.x0) * z, x1: cx + (v.x1 - cx) * z,
                  y0: cy - (cy - v.y0) * z, y1: cy + (v.y1 - cy) * z};
      render(box);
    }, {passive: false});
    let drag = null;
    svg.addEventListener("mousedown", e => { drag = {x: e.clientX, y: e.clientY, v: box.view}; });
    window.addEventListener("mouseup", () => { drag = null; });
    svg.addEventListener("mousemove", e => {
      if (drag) {
        const rect = svg.getBoundingClientRect(), v = drag.v;
        const dx = (e.clientX - drag.x) / rect.width * W / (W - M.l - M.r) * (v.x1 - v.x0);
        const dy = (e.clientY - drag.y) / rect.height * H / (H - M.t - M.b) * (v.y1 - v.y0);
        box.view = {x0: v.x0 - dx, x1: v.x1 - dx, y0: v.y0 + dy, y1: v.y1 + dy};
        render(box);
      } else hover(box, e);
    });
    svg.addEventListener("dblclick", () => { box.view = extent(box.chart); render(box); });
  }

  for (const chart of CHARTS) {
    const figure = document.getElementById(chart.id);
    const svg = el("svg", {viewBox: `0 0 ${W} ${H}`, class: "chart"}, figure);
    const legend = document.createElement("div");
    legend.className = "legend";
    chart.series.forEach((s, i) => {
      const item = document.createElement("span");
      item.style.color = s.color || COLORS[i % COLORS.length];
      item.textContent = (s.dash ? "- - " : "\u2014 ") + s.name;
      legend.appendChild(item);
    });
    figure.appendChild(legend);
    const tip = document.createElement("pre");
    tip.className = "tip";
    figure.appendChild(tip);
    const box = {chart: chart, svg: svg, tip: tip, view: extent(chart)};
    render(box);
    attach(box);
  }
})();
