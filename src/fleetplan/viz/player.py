"""The HTML player's page: its style sheet, markup and script, as text (no network, no build).

The script reads the fleet from the page's ``<script type="application/json" id="fleet-data">``
(written by :mod:`fleetplan.viz.html`) and draws it on a canvas: the static scene (map picture,
workspace, obstacles and their inflated outlines, start and goal markers) once into an offscreen
canvas, then per animation frame that background, the fading trails, the bodies (discs, or
rectangles turned to the heading) with their headings and ids, and a red line between any pair
too close (:mod:`fleetplan.viz.frames`).
Simulated time advances by ``speed`` times the wall-clock time between browser frames
(``requestAnimationFrame``), and positions are interpolated linearly between the data frames, so
the page plays at real time x speed whatever the display's refresh rate. A link may name the
instant to show first: ``page.html#t=4.5``.
"""

from __future__ import annotations

__all__ = ["PAGE", "PLAYER_CSS", "PLAYER_JS", "SPEEDS"]

#: The speed selector's choices (simulated seconds per real second); the animation's own speed
#: is added when it is not one of them.
SPEEDS = (0.25, 0.5, 1.0, 2.0, 4.0, 8.0)

PLAYER_CSS = """
body { font-family: system-ui, sans-serif; margin: 16px; color: #222; background: #fff; }
h1 { font-size: 20px; margin: 0 0 2px 0; }
#subtitle { margin: 0 0 6px 0; color: #555; font-size: 14px; }
#hint { margin: 0 0 8px 0; padding: 4px 8px; background: #fff6d5; border: 1px solid #e5c55a;
        border-radius: 4px; display: inline-block; font-size: 14px; }
#layout { display: flex; align-items: flex-start; gap: 14px; }
#scene { border: 1px solid #bbb; display: block; cursor: pointer; }
#controls { display: flex; flex-wrap: wrap; align-items: center; gap: 6px 14px; margin-top: 4px;
            font-size: 14px; }
#controls button { font-size: 15px; min-width: 84px; padding: 3px 8px; }
#time { display: block; width: 100%; margin: 8px 0 0 0; box-sizing: border-box; }
#clock { font-family: ui-monospace, monospace; min-width: 112px; }
#legend { font-size: 13px; line-height: 1.25; min-width: 150px; }
#legend h2 { font-size: 14px; margin: 0 0 4px 0; }
#legend div { display: flex; align-items: center; gap: 6px; margin: 2px 0; }
#legend canvas { flex: none; }
"""

PAGE = """<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>{title}</title>
<style>{css}</style>
</head>
<body>
<h1>{title}</h1>
<p id="subtitle">{subtitle}</p>
<p id="hint">&#9654; This is an animation: press <b>Play</b> (or the space bar) to run it.
Drag the slider to scrub; the speed is a multiple of real time.</p>
<div id="layout">
<div id="player">
<canvas id="scene" width="800" height="600" aria-label="fleet animation"></canvas>
<input id="time" type="range" min="0" max="{last_frame}" step="1" value="0"
 aria-label="time">
<div id="controls">
<button id="play" type="button">&#9654; Play</button>
<span id="clock"></span>
<label>speed <select id="speed">{speed_options}</select></label>
<label><input id="loop" type="checkbox"> loop</label>
</div>
</div>
<div id="legend"><h2>Legend</h2></div>
</div>
<script type="application/json" id="fleet-data">{data}</script>
<script>{script}</script>
</body>
</html>
"""

PLAYER_JS = r"""
(function () {
  "use strict";
  const D = JSON.parse(document.getElementById("fleet-data").textContent);
  const S = D.scale;  // data integers per metre (and per radian)
  const T = D.t, F = T.length, V = D.vehicles.length, END = T[F - 1];
  const veh = D.vehicles.map(function (v) {
    return {id: v.id, color: v.color, r: v.radius, fp: v.footprint || null,
      start: v.start, goal: v.goal,
      x: Float64Array.from(v.x, function (q) { return q / S; }),
      y: Float64Array.from(v.y, function (q) { return q / S; }),
      h: Float64Array.from(v.heading, function (q) { return q / S; })};
  });
  const closeAt = new Map();
  D.close.forEach(function (c) {
    if (!closeAt.has(c[0])) { closeAt.set(c[0], []); }
    closeAt.get(c[0]).push([c[1], c[2]]);
  });

  // -- world to canvas: equal aspect, y up, room for the axis labels
  const canvas = document.getElementById("scene");
  const ctx = canvas.getContext("2d");
  const E = D.extent, dx = E[2] - E[0], dy = E[3] - E[1];
  const M = {left: 56, right: 12, top: 12, bottom: 34};
  const maxW = Math.max(360, Math.min(900, window.innerWidth - 230));
  const maxH = Math.max(380, Math.min(760, window.innerHeight - 170));
  const k = Math.min((maxW - M.left - M.right) / dx, (maxH - M.top - M.bottom) / dy);
  const W = Math.round(dx * k + M.left + M.right), H = Math.round(dy * k + M.top + M.bottom);
  const ratio = window.devicePixelRatio || 1;
  canvas.width = Math.round(W * ratio); canvas.height = Math.round(H * ratio);
  canvas.style.width = W + "px"; canvas.style.height = H + "px";
  document.getElementById("player").style.width = Math.max(W, 400) + "px";
  function X(x) { return M.left + (x - E[0]) * k; }
  function Y(y) { return M.top + (E[3] - y) * k; }

  function ring(c, pts) {
    c.beginPath();
    pts.forEach(function (p, i) { if (i) { c.lineTo(X(p[0]), Y(p[1])); } else { c.moveTo(X(p[0]), Y(p[1])); } });
    c.closePath();
  }
  function arrow(c, x, y, h, len, color, hollow) {
    const px = X(x), py = Y(y), L = Math.max(len * k, 14), hw = 0.22 * L, hl = 0.35 * L;
    const ex = px + L * Math.cos(h), ey = py - L * Math.sin(h);
    const bx = ex - hl * Math.cos(h), by = ey + hl * Math.sin(h);
    c.strokeStyle = color; c.fillStyle = color; c.lineWidth = hollow ? 1.4 : 2;
    c.beginPath(); c.moveTo(px, py); c.lineTo(bx, by); c.stroke();
    c.beginPath(); c.moveTo(ex, ey);
    c.lineTo(bx + hw * Math.sin(h), by + hw * Math.cos(h));
    c.lineTo(bx - hw * Math.sin(h), by - hw * Math.cos(h)); c.closePath();
    if (hollow) { c.stroke(); } else { c.fill(); }
  }
  // A vehicle's body at pose (x, y, h) as the current path: its rectangle [front, rear, width]
  // turned to h, else its disc (at least minR pixels across, so a point vehicle shows).
  function body(c, v, x, y, h, minR) {
    if (v.fp) {
      const f = v.fp[0], b = v.fp[1], w = v.fp[2] / 2, ch = Math.cos(h), sh = Math.sin(h);
      ring(c, [[f, -w], [f, w], [-b, w], [-b, -w]].map(function (q) {
        return [x + ch * q[0] - sh * q[1], y + sh * q[0] + ch * q[1]];
      }));
    } else {
      c.beginPath(); c.arc(X(x), Y(y), Math.max(v.r * k, minR), 0, 2 * Math.PI);
    }
  }
  function reach(v) { return v.fp ? Math.hypot(Math.max(v.fp[0], v.fp[1]), v.fp[2] / 2) : v.r; }
  function niceStep(span) {
    const raw = span / 8, p = Math.pow(10, Math.floor(Math.log10(raw))), m = raw / p;
    return p * (m < 1.5 ? 1 : m < 3.5 ? 2 : m < 7.5 ? 5 : 10);
  }
  function axes(c) {
    c.fillStyle = "#444"; c.strokeStyle = "#999"; c.lineWidth = 1; c.font = "11px sans-serif";
    c.strokeRect(M.left, M.top, dx * k, dy * k);
    const sx = niceStep(dx), sy = niceStep(dy);
    c.textAlign = "center"; c.textBaseline = "top";
    for (let x = Math.ceil(E[0] / sx) * sx; x <= E[2] + 1e-9; x += sx) {
      c.beginPath(); c.moveTo(X(x), Y(E[1])); c.lineTo(X(x), Y(E[1]) + 4); c.stroke();
      c.fillText(+x.toFixed(6) + "", X(x), Y(E[1]) + 6);
    }
    c.textAlign = "right"; c.textBaseline = "middle";
    for (let y = Math.ceil(E[1] / sy) * sy; y <= E[3] + 1e-9; y += sy) {
      c.beginPath(); c.moveTo(M.left - 4, Y(y)); c.lineTo(M.left, Y(y)); c.stroke();
      c.fillText(+y.toFixed(6) + "", M.left - 6, Y(y));
    }
    c.textAlign = "center"; c.textBaseline = "bottom"; c.fillText("x (m)", M.left + dx * k / 2, H);
    c.save(); c.translate(11, M.top + dy * k / 2); c.rotate(-Math.PI / 2);
    c.textBaseline = "middle"; c.fillText("y (m)", 0, 0); c.restore();
  }

  // -- the static scene, drawn once into an offscreen canvas
  const bg = document.createElement("canvas");
  bg.width = canvas.width; bg.height = canvas.height;
  let mapImage = null;
  function drawScene() {
    const c = bg.getContext("2d");
    c.setTransform(ratio, 0, 0, ratio, 0, 0);
    c.fillStyle = "#fff"; c.fillRect(0, 0, W, H);
    c.save(); c.beginPath(); c.rect(M.left, M.top, dx * k, dy * k); c.clip();
    if (mapImage) {
      const m = D.map.extent;
      c.imageSmoothingEnabled = false;  // one block of pixels per cell: walls stay sharp
      c.drawImage(mapImage, X(m[0]), Y(m[3]), (m[2] - m[0]) * k, (m[3] - m[1]) * k);
    }
    if (D.workspace) {
      const w = D.workspace;
      c.strokeStyle = "#333"; c.lineWidth = 1.5;
      c.strokeRect(X(w[0]), Y(w[3]), (w[2] - w[0]) * k, (w[3] - w[1]) * k);
    }
    c.fillStyle = "#8c8c8c"; c.strokeStyle = "#4d4d4d"; c.lineWidth = 1;
    D.circles.forEach(function (o) {
      c.beginPath(); c.arc(X(o[0]), Y(o[1]), o[2] * k, 0, 2 * Math.PI); c.fill(); c.stroke();
    });
    D.polygons.forEach(function (p) { ring(c, p); c.fill(); c.stroke(); });
    c.strokeStyle = "rgba(191,77,0,0.9)"; c.lineWidth = 1;
    D.map_outlines.forEach(function (p) { ring(c, p); c.stroke(); });
    c.strokeStyle = "#595959"; c.setLineDash([5, 4]);
    D.inflated.forEach(function (p) { ring(c, p); c.stroke(); });
    c.setLineDash([]);
    veh.forEach(function (v) {
      c.fillStyle = v.color;
      c.fillRect(X(v.start[0]) - 4, Y(v.start[1]) - 4, 8, 8);
      arrow(c, v.goal[0], v.goal[1], v.goal[2], D.arrow, v.color, true);
      if (v.fp || v.r > 0) {
        c.setLineDash([2, 3]); c.strokeStyle = v.color; c.lineWidth = 1;
        body(c, v, v.goal[0], v.goal[1], v.goal[2], 0); c.stroke();
        c.setLineDash([]);
      }
    });
    c.restore();
    axes(c);
  }

  // -- the fleet at simulated time t
  function frameAt(t) {  // the last data frame at or before t
    let lo = 0, hi = F - 1;
    while (lo < hi) { const mid = (lo + hi + 1) >> 1; if (T[mid] <= t) { lo = mid; } else { hi = mid - 1; } }
    return lo;
  }
  function at(arr, i, a) { return i + 1 < F ? arr[i] + a * (arr[i + 1] - arr[i]) : arr[i]; }
  function pose(v, t) {
    const i = frameAt(t), a = i + 1 < F ? (t - T[i]) / (T[i + 1] - T[i]) : 0;
    return [at(v.x, i, a), at(v.y, i, a), at(v.h, i, a)];
  }
  function trail(c, v, t) {
    if (D.trail <= 0) { return; }
    const t0 = Math.max(0, t - D.trail);
    let prev = pose(v, t0);
    const steps = [];
    for (let j = frameAt(t0) + 1; j < F && T[j] < t; j++) { steps.push(T[j]); }
    steps.push(t);
    c.strokeStyle = v.color; c.lineWidth = 2.5; c.lineCap = "butt";
    steps.forEach(function (tj) {
      const p = pose(v, tj);
      c.globalAlpha = 0.8 * Math.max(0, 1 - (t - tj) / D.trail);
      c.beginPath(); c.moveTo(X(prev[0]), Y(prev[1])); c.lineTo(X(p[0]), Y(p[1])); c.stroke();
      prev = p;
    });
    c.globalAlpha = 1;
  }
  function label(c, text, x, y, color) {
    c.font = "bold 13px sans-serif"; c.textAlign = "left"; c.textBaseline = "bottom";
    c.lineWidth = 3; c.strokeStyle = "rgba(255,255,255,0.85)"; c.strokeText(text, x, y);
    c.fillStyle = color; c.fillText(text, x, y);
  }
  const RED = "rgb(217,0,0)", MAX_GAP_MS = 250;
  let t = 0, playing = false, started = false, last = null;
  function render() {
    ctx.setTransform(1, 0, 0, 1, 0, 0);
    ctx.drawImage(bg, 0, 0);
    ctx.setTransform(ratio, 0, 0, ratio, 0, 0);
    ctx.save(); ctx.beginPath(); ctx.rect(M.left, M.top, dx * k, dy * k); ctx.clip();
    const poses = veh.map(function (v) { return pose(v, t); });
    const close = closeAt.get(Math.min(F - 1, frameAt(t + 1e-9))) || [];
    const flash = new Set();
    close.forEach(function (p) { flash.add(p[0]); flash.add(p[1]); });
    veh.forEach(function (v) { trail(ctx, v, t); });
    veh.forEach(function (v, i) {
      const p = poses[i], color = flash.has(i) ? RED : v.color;
      body(ctx, v, p[0], p[1], p[2], 5);
      ctx.globalAlpha = 0.5; ctx.fillStyle = color; ctx.fill();
      ctx.globalAlpha = 1; ctx.strokeStyle = color; ctx.lineWidth = 1.5; ctx.stroke();
      arrow(ctx, p[0], p[1], p[2], Math.max(v.fp ? 1.25 * v.fp[0] : 1.6 * v.r, D.arrow), "#000", false);
    });
    ctx.strokeStyle = RED; ctx.lineWidth = 2;
    close.forEach(function (q) {
      const a = poses[q[0]], b = poses[q[1]];
      ctx.beginPath(); ctx.moveTo(X(a[0]), Y(a[1])); ctx.lineTo(X(b[0]), Y(b[1])); ctx.stroke();
    });
    veh.forEach(function (v, i) {
      const p = poses[i], r = Math.max(reach(v) * k, 5);
      label(ctx, v.id, X(p[0]) + 0.7 * r + 3, Y(p[1]) - 0.7 * r - 2, v.color);
    });
    ctx.restore();
    ctx.font = "14px ui-monospace, monospace"; ctx.textAlign = "left"; ctx.textBaseline = "top";
    ctx.fillStyle = "rgba(255,255,255,0.85)"; ctx.fillRect(M.left + 6, M.top + 6, 118, 22);
    ctx.fillStyle = "#000"; ctx.fillText("t = " + t.toFixed(2) + " s", M.left + 12, M.top + 10);
    if (!started) {
      const cx = M.left + dx * k / 2, cy = M.top + dy * k / 2;
      ctx.fillStyle = "rgba(0,0,0,0.55)"; ctx.fillRect(cx - 170, cy - 26, 340, 52);
      ctx.fillStyle = "#fff"; ctx.font = "bold 18px sans-serif"; ctx.textAlign = "center";
      ctx.textBaseline = "middle"; ctx.fillText("\u25B6  Press Play to run the animation", cx, cy);
    }
    slider.value = frameAt(t + 1e-9);
    clock.textContent = t.toFixed(2) + " / " + END.toFixed(2) + " s";
  }

  // -- controls
  const button = document.getElementById("play"), slider = document.getElementById("time");
  const clock = document.getElementById("clock"), speed = document.getElementById("speed");
  const loop = document.getElementById("loop");
  function show() { button.innerHTML = playing ? "&#10074;&#10074; Pause" : "&#9654; Play"; }
  function tick(now) {
    if (!playing) { return; }
    // Real time x speed; a gap over MAX_GAP_MS (a hidden tab, whose frames the browser
    // stops) counts as one ordinary frame instead of jumping ahead.
    if (last !== null) { t += Math.min(now - last, MAX_GAP_MS) / 1000 * parseFloat(speed.value); }
    last = now;
    if (t >= END) {
      if (loop.checked && END > 0) { t = t % END; } else { t = END; playing = false; show(); }
    }
    render();
    if (playing) { requestAnimationFrame(tick); }
  }
  function toggle() {
    if (!playing && t >= END) { t = 0; }
    playing = !playing; started = true; last = null; show(); render();
    if (playing) { requestAnimationFrame(tick); }
  }
  button.addEventListener("click", toggle);
  canvas.addEventListener("click", toggle);
  slider.addEventListener("input", function () {
    t = T[parseInt(slider.value, 10)]; started = true; render();
  });
  document.addEventListener("keydown", function (e) {
    if (e.target.tagName === "SELECT" || e.target.tagName === "INPUT" && e.target.type !== "range") { return; }
    if (e.key === " ") { e.preventDefault(); toggle(); }
  });

  // -- legend: the same symbols as the scene, each on a small canvas
  function entry(text, draw) {
    const row = document.createElement("div"), c = document.createElement("canvas");
    c.width = 26 * ratio; c.height = 16 * ratio; c.style.width = "26px"; c.style.height = "16px";
    const g = c.getContext("2d"); g.setTransform(ratio, 0, 0, ratio, 0, 0); draw(g);
    const span = document.createElement("span"); span.textContent = text;
    row.appendChild(c); row.appendChild(span); document.getElementById("legend").appendChild(row);
  }
  const shown = veh.slice(0, D.legend_max);
  shown.forEach(function (v) {
    entry(v.id, function (g) {
      g.beginPath();
      if (v.fp) { g.rect(5, 4, 16, 8); } else { g.arc(13, 8, 6, 0, 2 * Math.PI); }
      g.globalAlpha = 0.5; g.fillStyle = v.color;
      g.fill(); g.globalAlpha = 1; g.strokeStyle = v.color; g.lineWidth = 1.5; g.stroke();
    });
  });
  if (V > shown.length) { entry("+" + (V - shown.length) + " more vehicles", function () {}); }
  entry("start", function (g) { g.fillStyle = "#555"; g.fillRect(9, 4, 8, 8); });
  entry("goal", function (g) {
    g.strokeStyle = "#555"; g.lineWidth = 1.4; g.beginPath(); g.moveTo(3, 8); g.lineTo(15, 8); g.stroke();
    g.beginPath(); g.moveTo(23, 8); g.lineTo(15, 3); g.lineTo(15, 13); g.closePath(); g.stroke();
  });
  entry("heading", function (g) {
    g.strokeStyle = "#000"; g.fillStyle = "#000"; g.lineWidth = 2; g.beginPath(); g.moveTo(3, 8);
    g.lineTo(15, 8); g.stroke(); g.beginPath(); g.moveTo(23, 8); g.lineTo(15, 3); g.lineTo(15, 13); g.fill();
  });
  entry("too close", function (g) {
    g.strokeStyle = RED; g.lineWidth = 2; g.beginPath(); g.moveTo(3, 8); g.lineTo(23, 8); g.stroke();
  });
  if (D.workspace) { entry("workspace", function (g) { g.strokeStyle = "#333"; g.lineWidth = 1.5; g.strokeRect(4, 3, 18, 10); }); }
  if (D.circles.length || D.polygons.length) {
    entry("obstacle", function (g) { g.fillStyle = "#8c8c8c"; g.strokeStyle = "#4d4d4d"; g.fillRect(4, 3, 18, 10); g.strokeRect(4, 3, 18, 10); });
  }
  if (D.inflated.length) {
    entry("inflated by " + D.inflate + " m", function (g) { g.setLineDash([5, 4]); g.strokeStyle = "#595959"; g.strokeRect(4, 3, 18, 10); });
  }
  if (D.map) {
    entry("map: occupied", function (g) { g.fillStyle = "rgb(40,40,40)"; g.fillRect(4, 3, 18, 10); });
    entry("map: unknown", function (g) { g.fillStyle = "rgb(205,205,205)"; g.fillRect(4, 3, 18, 10); });
    entry("map obstacle", function (g) { g.strokeStyle = "rgba(191,77,0,0.9)"; g.strokeRect(4, 3, 18, 10); });
  }

  // A link may name the instant to show: page.html#t=4.5 (seconds).
  const asked = /t=([0-9.]+)/.exec(window.location.hash);
  if (asked) { t = Math.min(END, parseFloat(asked[1]) || 0); started = true; }
  show();
  if (D.map) {
    mapImage = new Image();
    mapImage.onload = function () { drawScene(); render(); };
    mapImage.src = D.map.image;
  }
  drawScene(); render();
})();
"""
