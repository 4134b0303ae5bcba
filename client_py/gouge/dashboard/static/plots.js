// Small canvas plots: no library, nothing fetched at run time. A plot holds
// series of (x, y) points (kept below MAX_POINTS by dropping every other old
// point) and redraws itself at most once per animation frame.
"use strict";

const MAX_POINTS = 4000;

class Plot {
  // options: title, xlabel, ylabel, logy, scatter, series: [{name, colour}]
  constructor(canvas, options) {
    this.canvas = canvas;
    this.ctx = canvas.getContext("2d");
    this.o = options;
    this.data = options.series.map(() => []);
    this.dirty = false;
  }

  add(index, x, y, colour) {
    if (!Number.isFinite(x) || !Number.isFinite(y)) return;
    if (this.o.logy && !(y > 0)) return;
    const d = this.data[index];
    d.push([x, y, colour]);
    if (d.length > MAX_POINTS) this.data[index] = d.filter((_, i) => i % 2 === 0 || i > d.length - 500);
    this.schedule();
  }

  schedule() {
    if (this.dirty) return;
    this.dirty = true;
    requestAnimationFrame(() => { this.dirty = false; this.draw(); });
  }

  range(values, log) {
    let lo = Infinity, hi = -Infinity;
    for (const v of values) { const w = log ? Math.log10(v) : v; if (w < lo) lo = w; if (w > hi) hi = w; }
    if (!Number.isFinite(lo)) return [0, 1];
    if (hi - lo < 1e-12 * Math.max(1, Math.abs(hi))) { const pad = log ? 0.5 : Math.abs(hi) * 0.05 || 1; lo -= pad; hi += pad; }
    return [lo, hi];
  }

  draw() {
    const c = this.ctx, W = this.canvas.width, H = this.canvas.height;
    const L = 62, R = 8, T = 18, B = 28;
    c.clearRect(0, 0, W, H);
    const all = this.data.flat();
    const [x0, x1] = this.range(all.map(p => p[0]), false);
    const [y0, y1] = this.range(all.map(p => p[1]), this.o.logy);
    const X = x => L + (x - x0) / (x1 - x0) * (W - L - R);
    const Y = y => T + (1 - ((this.o.logy ? Math.log10(y) : y) - y0) / (y1 - y0)) * (H - T - B);
    c.strokeStyle = "#999"; c.strokeRect(L, T, W - L - R, H - T - B);
    c.fillStyle = "#222"; c.font = "11px sans-serif";
    c.fillText(this.o.title, L, 12);
    c.fillText(this.o.xlabel, W - R - c.measureText(this.o.xlabel).width, H - 4);
    for (let k = 0; k <= 4; k++) {
      const yv = y0 + (y1 - y0) * k / 4, yp = T + (1 - k / 4) * (H - T - B);
      const label = this.o.logy ? "1e" + yv.toFixed(1) : fmt(yv);
      c.fillText(label, 2, yp + 4);
      const xv = x0 + (x1 - x0) * k / 4;
      c.fillText(fmt(xv), L + k / 4 * (W - L - R) - 12, H - 16);
    }
    this.o.series.forEach((s, i) => {
      const d = this.data[i];
      c.strokeStyle = s.colour; c.fillStyle = s.colour;
      if (this.o.scatter) {
        for (const p of d) { c.fillStyle = p[2] || s.colour; c.fillRect(X(p[0]) - 1.5, Y(p[1]) - 1.5, 3, 3); }
      } else {
        c.beginPath();
        d.forEach((p, k) => (k ? c.lineTo(X(p[0]), Y(p[1])) : c.moveTo(X(p[0]), Y(p[1]))));
        c.stroke();
      }
      c.fillStyle = s.colour;
      c.fillText(s.name, L + 6 + i * 130, T + 12);
    });
    if (this.o.ylabel) { c.fillStyle = "#555"; c.fillText(this.o.ylabel, L + 4, H - B - 4); }
  }
}

function fmt(v) {
  const a = Math.abs(v);
  if (a === 0) return "0";
  if (a >= 1e4 || a < 1e-2) return v.toExponential(1);
  return v.toPrecision(3);
}
