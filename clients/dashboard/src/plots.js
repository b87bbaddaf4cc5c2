// uPlot charts: time series on a shared x (series with their own x grids are merged), x-y paths
// with equal axis scales, and bar charts. uPlot is the global of uPlot.iife.min.js.

import { h, num, extent, dateTime } from './util.js';

export const PALETTE = ['#1f6fd1', '#d1342f', '#2b9a3e', '#8a4fd1', '#e07b00', '#0f9fb5', '#b8327a', '#6b7d1a'];
export const GREY = '#7a8190';
export const MARKER = '#b8327a';  // the certificate's time

// Every chart made, so pages can destroy them and tests can find them.
const live = new Set();

export function destroyCharts(root) {
  for (const u of [...live]) {
    if (!root || root.contains(u.root) || !u.root.isConnected) {
      u.destroy();
      live.delete(u);
    }
  }
}

// Destroys the charts no longer in the document.
export function pruneCharts() {
  for (const u of [...live]) {
    if (!u.root.isConnected) {
      u.destroy();
      live.delete(u);
    }
  }
}

// A figure: title, caption and the chart's box; `id` becomes data-plot for tests.
export function figure(id, title, caption) {
  const box = h('div.chart');
  const fig = h('figure.plot', { dataset: { plot: id } }, h('figcaption', h('h3', title), caption ? h('p.muted', caption) : null), box);
  return { fig, box };
}

function widthOf(box) {
  const w = box.clientWidth || box.parentElement?.clientWidth || 640;
  return Math.max(280, Math.floor(w));
}

function track(u, box, height, aspect, fit = (w) => w) {
  live.add(u);
  if (typeof ResizeObserver !== 'undefined') {
    let last = fit(widthOf(box));
    const ro = new ResizeObserver(() => {
      const w = fit(widthOf(box));
      if (w !== last && u.root.isConnected) {
        last = w;
        u.setSize({ width: w, height: aspect ? aspectHeight(w, aspect, height) : height });
      }
    });
    ro.observe(box);
    const destroy = u.destroy.bind(u);
    u.destroy = () => {
      ro.disconnect();
      destroy();
    };
  }
  return u;
}

function aspectHeight(w, aspect, max) {
  return Math.round(Math.min(max, Math.max(220, w / aspect)));
}

function axis(label, extra = {}) {
  return {
    label,
    stroke: '#39404d',
    labelSize: 22,
    labelFont: '600 12px system-ui, sans-serif',
    font: '11px system-ui, sans-serif',
    grid: { stroke: '#e6e8ec', width: 1 },
    ticks: { stroke: '#c9cdd4', width: 1, size: 4 },
    ...extra,
  };
}

// Rounds an x value so that grids computed separately (0.075 and 0.07500000000000001) meet.
const key = (x) => Math.round(x * 1e9) / 1e9;

// Merges series with their own x arrays onto one sorted x; each gets nulls where it has no point.
export function mergeSeries(list) {
  const xs = new Set();
  for (const s of list) for (const x of s.x) if (Number.isFinite(x)) xs.add(key(x));
  const x = [...xs].sort((a, b) => a - b);
  const at = new Map(x.map((v, i) => [v, i]));
  const data = [x];
  for (const s of list) {
    const y = new Array(x.length).fill(null);
    s.x.forEach((xv, i) => {
      const v = s.y[i];
      if (Number.isFinite(xv) && v != null && Number.isFinite(v)) y[at.get(key(xv))] = v;
    });
    data.push(y);
  }
  return data;
}

// A series description for lineChart:
//   {label, x, y, color, width, dash, points, stepped, fill}
function seriesOpts(s) {
  const out = {
    label: s.label,
    stroke: s.color,
    width: s.width ?? 1.5,
    spanGaps: true,
    points: s.points ? { show: true, size: s.pointSize ?? 5, width: 1, fill: '#fff', stroke: s.color } : { show: false },
    value: (u, v) => (v == null ? '—' : num(v, 4)),
  };
  if (s.dash) out.dash = s.dash;
  if (s.stepped) out.paths = uPlot.paths.stepped({ align: 1 });
  if (s.bars) out.paths = uPlot.paths.bars({ size: [0.6, 80] });
  if (s.fill) out.fill = s.fill;
  if (s.noLine) out.paths = () => null;
  if (s.show === false) out.show = false;
  return out;
}

// Tick labels of a time axis (x in Unix seconds) on the 24-hour clock in local time, as the
// tables show times (util.dateTime): "21:58" or "21:58:07", the date under the first tick of
// each day; whole dates when the ticks are days apart.
export function clockTicks(u, splits, axisIdx, space, incr) {
  const p = (n) => String(n).padStart(2, '0');
  let lastDay = null;
  return splits.map((v) => {
    const d = new Date(v * 1000);
    const day = `${d.getFullYear()}-${p(d.getMonth() + 1)}-${p(d.getDate())}`;
    const clock = incr < 60 ? `${p(d.getHours())}:${p(d.getMinutes())}:${p(d.getSeconds())}` : `${p(d.getHours())}:${p(d.getMinutes())}`;
    const label = incr >= 86400 ? day : day !== lastDay ? `${clock}\n${day}` : clock;
    lastDay = day;
    return label;
  });
}

// The legend's x entry ("time (s): 0.42") only while the cursor is over the chart; idle, every
// legend would otherwise start with "time (s): —".
function hideIdleX(u) {
  const first = u.root.querySelector('.u-legend .u-series');
  if (first) first.style.display = u.legend.idx == null ? 'none' : '';
}

// Vertical lines at given x values, each with a short label at the top (e.g. the time at which
// the certificate says the payload is limited): opts.markers [{x, label, color}].
// A label that would run into one already drawn goes one line lower (a walking biped's phases
// start 0.1 s apart on a 1 s axis).
function markerHook(markers) {
  return (u) => {
    const ctx = u.ctx;
    const dpr = window.devicePixelRatio || 1;
    const drawn = [];  // [left, right, line] of every label so far, canvas pixels
    for (const m of markers) {
      const x = u.valToPos(m.x, 'x', true);
      if (!Number.isFinite(x) || x < u.bbox.left - 1 || x > u.bbox.left + u.bbox.width + 1) continue;
      ctx.save();
      ctx.strokeStyle = m.color || MARKER;
      ctx.fillStyle = m.color || MARKER;
      ctx.lineWidth = 1.5 * dpr;
      ctx.setLineDash([3 * dpr, 3 * dpr]);
      ctx.beginPath();
      ctx.moveTo(x, u.bbox.top);
      ctx.lineTo(x, u.bbox.top + u.bbox.height);
      ctx.stroke();
      ctx.setLineDash([]);
      ctx.font = `${11 * dpr}px system-ui, sans-serif`;
      const w = ctx.measureText(m.label).width;
      const right = x + 4 * dpr + w <= u.bbox.left + u.bbox.width;
      const from = right ? x + 4 * dpr : x - 4 * dpr - w;
      let line = 0;
      while (drawn.some(([a, b, l]) => l === line && from < b + 4 * dpr && from + w > a - 4 * dpr)) line++;
      drawn.push([from, from + w, line]);
      ctx.textAlign = 'left';
      ctx.fillText(m.label, from, u.bbox.top + (12 + 13 * line) * dpr);
      ctx.restore();
    }
  };
}

// A line chart of several series on a common x. opts: {xLabel, yLabel, height, xValues,
// yRange, time, bands, legend, markers}
export function lineChart(box, series, opts = {}) {
  const data = mergeSeries(series);
  const height = opts.height || 280;
  const o = {
    width: widthOf(box),
    height,
    scales: {
      x: { time: !!opts.time, ...(opts.xRange ? { range: opts.xRange } : {}) },
      y: opts.yRange ? { range: opts.yRange } : {},
    },
    legend: { live: opts.legendLive !== false },
    cursor: { drag: { x: true, y: false }, points: { size: 6 } },
    series: [
      { label: opts.xLabel || 'x', value: opts.time ? (u, v) => (v == null ? '—' : dateTime(new Date(v * 1000).toISOString())) : (u, v) => (v == null ? '—' : num(v, 4)) },
      ...series.map(seriesOpts),
    ],
    hooks: {
      ready: [hideIdleX],
      setLegend: [hideIdleX],
      ...(opts.markers?.length ? { draw: [markerHook(opts.markers)] } : {}),
    },
    axes: [
      axis(opts.xLabel, {
        ...(opts.time ? { values: clockTicks, ...(opts.xAxisSize ? {} : { size: 52 }) } : opts.xValues ? { values: opts.xValues, splits: opts.xSplits } : {}),
        ...(opts.xAxisSize ? { size: opts.xAxisSize } : {}),
      }),
      axis(opts.yLabel, { size: 62 }),
    ],
    bands: opts.bands,
  };
  if (opts.xSplits && !opts.xValues) o.axes[0].splits = opts.xSplits;
  const u = new uPlot(o, data, box);
  if (opts.markers?.length) box.dataset.markers = opts.markers.map((m) => `${m.label}@${m.x}`).join(' | ');
  return track(u, box, height);
}

// Equal-scale ranges for an x-y plot of extents ex, ey inside a w x h box (css px).
function equalRanges(ex, ey, w, h) {
  const dx = Math.max(ex[1] - ex[0], 1e-9);
  const dy = Math.max(ey[1] - ey[0], 1e-9);
  const s = Math.max(dx / w, dy / h) * 1.12;
  const cx = (ex[0] + ex[1]) / 2;
  const cy = (ey[0] + ey[1]) / 2;
  return { x: [cx - (s * w) / 2, cx + (s * w) / 2], y: [cy - (s * h) / 2, cy + (s * h) / 2] };
}

// Draws an x-y series in data order (uPlot's own paths assume x sorted); markers as circles.
function xyPath(marker) {
  return (u, si) => {
    const s = u.series[si];
    const [xs, ys] = u.data[si];
    const path = new Path2D();
    const xk = s.facets[0].scale;
    const yk = s.facets[1].scale;
    const r = marker * (window.devicePixelRatio || 1);
    let pen = false;
    for (let i = 0; i < xs.length; i++) {
      if (xs[i] == null || ys[i] == null) {
        pen = false;
        continue;
      }
      const cx = u.valToPos(xs[i], xk, true);
      const cy = u.valToPos(ys[i], yk, true);
      if (pen) path.lineTo(cx, cy);
      else path.moveTo(cx, cy);
      pen = true;
    }
    if (marker) {
      for (let i = 0; i < xs.length; i++) {
        if (xs[i] == null || ys[i] == null) continue;
        const cx = u.valToPos(xs[i], xk, true);
        const cy = u.valToPos(ys[i], yk, true);
        path.moveTo(cx + r, cy);
        path.arc(cx, cy, r, 0, 2 * Math.PI);
      }
    }
    return { stroke: path, fill: null, clip: null, band: null, gaps: null, flags: 0 };
  };
}

// An x-y plot (paths in a plane) with equal scales on both axes.
// series: [{label, x, y, color, width, dash, marker}]
export function xyChart(box, series, opts = {}) {
  const ex = extent(...series.map((s) => s.x));
  const ey = extent(...series.map((s) => s.y));
  const maxHeight = opts.height || 420;
  const aspect = ex && ey ? Math.min(3, Math.max(0.9, (ex[1] - ex[0] || 1) / (ey[1] - ey[0] || 1))) : 1.6;
  // As wide as the path needs at the largest height (plus room for the axes), not wider.
  const fit = (w) => Math.min(w, Math.round(maxHeight * aspect * 1.25 + 120));
  const w0 = fit(widthOf(box));
  const h0 = aspectHeight(w0, aspect, maxHeight);
  const ranges = (u) => {
    const w = u.bbox?.width ? u.bbox.width : w0 - 80;
    const hh = u.bbox?.height ? u.bbox.height : h0 - 80;
    return equalRanges(ex || [0, 1], ey || [0, 1], w, hh);
  };
  const o = {
    mode: 2,
    width: w0,
    height: h0,
    legend: { live: false },
    cursor: { drag: { x: false, y: false }, points: { show: false } },
    scales: {
      x: { time: false, auto: false, range: (u) => ranges(u).x },
      y: { auto: false, range: (u) => ranges(u).y },
    },
    series: [
      {},
      ...series.map((s) => ({
        label: s.label,
        stroke: s.color,
        width: s.width ?? 1.5,
        dash: s.dash,
        facets: [
          { scale: 'x', auto: false },
          { scale: 'y', auto: false },
        ],
        paths: xyPath(s.marker || 0),
        points: { show: false },
      })),
    ],
    axes: [axis(opts.xLabel), axis(opts.yLabel, { size: 62 })],
    hooks: { setSize: [(u) => equalize(u, ranges)] },
  };
  const data = [null, ...series.map((s) => [s.x, s.y])];
  const u = new uPlot(o, data, box);
  equalize(u, ranges);
  return track(u, box, maxHeight, aspect, fit);
}

// Sets the scales of an equal-scale plot to its ranges for the current size; a size change
// caused by the new scales (wider tick labels) comes back here and stops once nothing changes.
function equalize(u, ranges) {
  if (u._equalizing) return;
  const r = ranges(u);
  const same = (k, [lo, hi]) => {
    const s = u.scales[k];
    const tol = 1e-9 * Math.max(1e-12, hi - lo);
    return s && Math.abs(s.min - lo) <= tol && Math.abs(s.max - hi) <= tol;
  };
  if (same('x', r.x) && same('y', r.y)) return;
  u._equalizing = true;
  try {
    u.batch(() => {
      u.setScale('x', { min: r.x[0], max: r.x[1] });
      u.setScale('y', { min: r.y[0], max: r.y[1] });
    });
  } finally {
    u._equalizing = false;
  }
}

// A bar chart with labelled categories. bars: [{label, values (per category, null to skip),
// color}]; lines: [{label, value, color, dash}] drawn across.
export function barChart(box, categories, bars, opts = {}) {
  const n = categories.length;
  const x = categories.map((_, i) => i);
  const series = bars.map((b) => ({ label: b.label, x, y: b.values, color: b.color, fill: b.fill || `${b.color}cc`, bars: true, width: 1 }));
  for (const l of opts.lines || []) {
    series.push({ label: l.label, x, y: x.map(() => l.value), color: l.color, dash: l.dash || [6, 4], width: 1.5 });
  }
  const allY = extent(...bars.map((b) => b.values), ...(opts.lines || []).map((l) => [l.value]));
  const top = allY ? allY[1] : 1;
  const yRange = opts.yRange || ((u, min, max) => [0, (Math.max(top, max || 0) || 1) * 1.15]);
  return lineChart(box, series, {
    ...opts,
    xRange: () => [-0.5, n - 0.5],
    yRange,
    xSplits: () => x,
    xValues: (u, splits) => splits.map((v) => (Number.isInteger(v) && categories[v] != null ? categories[v] : '')),
    legendLive: false,
  });
}

// A scatter plot (mode 2, each series its own x): markers only, ranges padded around the data.
// series: [{label, x, y, color}]
export function scatterChart(box, series, opts = {}) {
  const ex = extent(...series.map((s) => s.x)) || [0, 1];
  const ey = extent(...series.map((s) => s.y)) || [0, 1];
  const pad = (e, lo0) => {
    const d = e[1] - e[0] || Math.abs(e[1]) || 1;
    return [lo0 && e[0] >= 0 ? 0 : e[0] - 0.08 * d, e[1] + 0.08 * d];
  };
  const rx = pad(ex, false);
  const ry = pad(ey, true);
  const height = opts.height || 280;
  const o = {
    mode: 2,
    width: widthOf(box),
    height,
    legend: { live: false },
    cursor: { drag: { x: false, y: false }, points: { show: false } },
    scales: { x: { time: false, auto: false, range: () => rx }, y: { auto: false, range: () => ry } },
    series: [
      {},
      ...series.map((s) => ({
        label: s.label,
        stroke: s.color,
        width: 1.5,
        facets: [
          { scale: 'x', auto: false },
          { scale: 'y', auto: false },
        ],
        paths: markersOnly(s.marker || 4),
        points: { show: false },
      })),
    ],
    axes: [axis(opts.xLabel), axis(opts.yLabel, { size: 62 })],
  };
  const u = new uPlot(o, [null, ...series.map((s) => [s.x, s.y])], box);
  return track(u, box, height);
}

function markersOnly(size) {
  return (u, si) => {
    const s = u.series[si];
    const [xs, ys] = u.data[si];
    const path = new Path2D();
    const r = size * (window.devicePixelRatio || 1);
    for (let i = 0; i < xs.length; i++) {
      if (xs[i] == null || ys[i] == null) continue;
      const cx = u.valToPos(xs[i], s.facets[0].scale, true);
      const cy = u.valToPos(ys[i], s.facets[1].scale, true);
      path.moveTo(cx + r, cy);
      path.arc(cx, cy, r, 0, 2 * Math.PI);
    }
    return { stroke: path, fill: null, clip: null, band: null, gaps: null, flags: 0 };
  };
}

// Splits at whole numbers only (iteration axes).
export function integerSplits(u, axisIdx, min, max) {
  const lo = Math.ceil(min);
  const hi = Math.floor(max);
  const step = Math.max(1, Math.ceil((hi - lo + 1) / 12));
  const out = [];
  for (let v = lo; v <= hi; v += step) out.push(v);
  return out;
}

// A range with some room on both sides, so lines at the extremes are not drawn on the frame.
export function padRange(u, min, max) {
  if (min == null || max == null) return [0, 1];
  const d = max - min || Math.abs(max) || 1;
  return [min - 0.06 * d, max + 0.06 * d];
}
