// transpath playground: a map editor and side-by-side planner results.
// Talks to the JSON API of transpath.web.app; no libraries, no build step.
"use strict";

// The colours and the drawing rule of every grid picture: GET /palette serves
// transpath.palette (the figures of `transpath solve --plot` and the evaluations use it too).
let PAL = null;
const css = (rgb) => `rgb(${rgb[0]}, ${rgb[1]}, ${rgb[2]})`;

const state = {
  grid: null,        // Uint8Array, row-major, 1 = blocked
  rows: 0, cols: 0,
  start: null, goal: null,  // [row, col]
  tasks: [],         // [{start, goal, optimal_length}]
  mapName: "playground.map",
  lastRequest: null, lastResult: null,
  drawing: false, lastCell: null,
};

const $ = (id) => document.getElementById(id);

function setStatus(text, isError = false) {
  const s = $("status");
  s.textContent = text;
  s.className = isError ? "error" : "";
}

async function api(path, body, asBlob = false) {
  const opts = body === undefined ? {} : {
    method: "POST", headers: { "Content-Type": "application/json" }, body: JSON.stringify(body),
  };
  const resp = await fetch(path, opts);
  if (!resp.ok) {
    let msg = `${resp.status} ${resp.statusText}`;
    try { msg = (await resp.json()).error || msg; } catch (e) { /* not JSON */ }
    throw new Error(msg);
  }
  if (asBlob) return resp.blob();
  const type = resp.headers.get("content-type") || "";
  return type.includes("json") ? resp.json() : resp.text();
}

// ------------------------------------------------------------------ grid state
function gridRows() {
  const out = [];
  for (let r = 0; r < state.rows; r++) {
    let s = "";
    for (let c = 0; c < state.cols; c++) s += state.grid[r * state.cols + c] ? "1" : "0";
    out.push(s);
  }
  return out;
}

function setGrid(rows, tasks, name) {
  state.rows = rows.length;
  state.cols = rows[0].length;
  state.grid = new Uint8Array(state.rows * state.cols);
  rows.forEach((row, r) => {
    for (let c = 0; c < state.cols; c++) state.grid[r * state.cols + c] = row[c] === "1" ? 1 : 0;
  });
  state.tasks = tasks || [];
  state.mapName = name ? (name.endsWith(".map") ? name : name + ".map") : "playground.map";
  state.start = null;
  state.goal = null;
  fillTaskSelect();
  if (state.tasks.length) chooseTask(0);
  clearResults();
  drawEditor();
}

function fillTaskSelect() {
  const sel = $("task-select");
  sel.innerHTML = "";
  const none = document.createElement("option");
  none.value = "";
  none.textContent = state.tasks.length ? "(choose a task)" : "(none: place start and goal)";
  sel.appendChild(none);
  state.tasks.forEach((t, i) => {
    const o = document.createElement("option");
    o.value = String(i);
    o.textContent = `#${i}: (${t.start}) -> (${t.goal})${taskLength(t)}`;
    sel.appendChild(o);
  });
}

// The optimal length under the ticked move rule; when only the source's length is known
// (a .scen too large to re-check), it is shown with its rule named.
function taskLength(t) {
  const cc = $("corner-cutting").checked;
  if (t.lengths) {
    const v = t.lengths[cc ? "corner_cutting" : "no_corner_cutting"];
    return v == null ? ", no path under this rule" : `, optimal ${v.toFixed(2)}`;
  }
  if (t.optimal_length == null) return "";
  return `, optimal ${t.optimal_length.toFixed(2)} (.scen: no corner cutting)`;
}

function refreshTaskLengths() {
  const sel = $("task-select");
  const keep = sel.value;
  fillTaskSelect();
  sel.value = keep;
}

function chooseTask(i) {
  const t = state.tasks[i];
  if (!t) return;
  state.start = t.start.slice();
  state.goal = t.goal.slice();
  $("task-select").value = String(i);
  drawEditor();
}

// ------------------------------------------------------------------ drawing
// How a grid is drawn in at most `maxPx` CSS pixels: `cs` canvas pixels per cell (>= 1),
// and `k` canvas pixels per CSS pixel (> 1 when a large map is shown scaled down), which
// line widths and markers are multiplied by so that they keep their on-screen size.
function layout(maxPx) {
  const n = Math.max(state.rows, state.cols);
  const cs = Math.max(1, Math.floor(maxPx / n));
  const k = Math.max(1, (cs * n) / maxPx);
  return { cs, k };
}

function sizeCanvas(canvas, lay) {
  canvas.width = state.cols * lay.cs;
  canvas.height = state.rows * lay.cs;
  canvas.style.width = `${canvas.width / lay.k}px`;
  canvas.style.height = `${canvas.height / lay.k}px`;
}

// One cell's colour: transpath.palette.cell_colours, the same rule as the figures.
// `v`: the overlay value in [0, 1] or null; `exp`: expanded.
function cellColour(blocked, exp, v) {
  if (blocked) return PAL.blocked;
  let rgb = PAL.free;
  if (v != null) {
    const a = PAL.overlay_alpha * Math.min(1, Math.max(0, v));
    rgb = rgb.map((x, j) => (1 - a) * x + a * PAL.overlay[j]);
  }
  if (exp) {
    const a = PAL.expanded_alpha;
    rgb = rgb.map((x, j) => (1 - a) * x + a * PAL.expanded[j]);
  }
  return rgb;
}

// Paint the grid (and optionally an expanded mask / overlay) into a canvas at `lay.cs` px
// per cell.
function paint(canvas, lay, expanded, overlay) {
  sizeCanvas(canvas, lay);
  const small = document.createElement("canvas");
  small.width = state.cols;
  small.height = state.rows;
  const sctx = small.getContext("2d");
  const img = sctx.createImageData(state.cols, state.rows);
  for (let i = 0; i < state.grid.length; i++) {
    const rgb = cellColour(state.grid[i], expanded && expanded[i], overlay ? overlay[i] : null);
    img.data[4 * i] = rgb[0]; img.data[4 * i + 1] = rgb[1];
    img.data[4 * i + 2] = rgb[2]; img.data[4 * i + 3] = 255;
  }
  sctx.putImageData(img, 0, 0);
  const ctx = canvas.getContext("2d");
  ctx.imageSmoothingEnabled = false;
  ctx.drawImage(small, 0, 0, canvas.width, canvas.height);
  return ctx;
}

function drawMarkers(ctx, lay, start, goal) {
  const cs = lay.cs;
  const r = Math.max(6, cs * 0.9) * lay.k;
  const at = (cell) => [(cell[1] + 0.5) * cs, (cell[0] + 0.5) * cs];
  if (start) {
    const [x, y] = at(start);
    ctx.beginPath(); ctx.arc(x, y, r, 0, 2 * Math.PI);
    ctx.fillStyle = css(PAL.start); ctx.fill();
    ctx.lineWidth = 1.2 * lay.k; ctx.strokeStyle = css(PAL.marker_edge); ctx.stroke();
  }
  if (goal) {
    const [x, y] = at(goal);
    ctx.beginPath();
    for (let k = 0; k < 10; k++) {
      const rr = k % 2 ? r * 0.6 : r * 1.4;
      const ang = -Math.PI / 2 + k * Math.PI / 5;
      ctx.lineTo(x + rr * Math.cos(ang), y + rr * Math.sin(ang));
    }
    ctx.closePath();
    ctx.fillStyle = css(PAL.goal); ctx.fill();
    ctx.lineWidth = lay.k; ctx.strokeStyle = css(PAL.marker_edge); ctx.stroke();
  }
}

function drawPath(ctx, lay, path) {
  if (!path || path.length < 2) return;
  const cs = lay.cs;
  ctx.beginPath();
  path.forEach(([r, c], k) => {
    const x = (c + 0.5) * cs, y = (r + 0.5) * cs;
    if (k === 0) ctx.moveTo(x, y); else ctx.lineTo(x, y);
  });
  ctx.strokeStyle = css(PAL.path);
  ctx.lineWidth = Math.max(2, cs * 0.35) * lay.k;
  ctx.lineJoin = "round";
  ctx.stroke();
}

function drawEditor() {
  if (!state.grid) return;
  const canvas = $("editor");
  const lay = layout(448);
  const ctx = paint(canvas, lay, null, null);
  drawMarkers(ctx, lay, state.start, state.goal);
  const blocked = state.grid.reduce((a, b) => a + b, 0);
  $("editor-info").textContent =
    `${state.mapName}\n${state.rows} x ${state.cols} cells, ${blocked} blocked\n` +
    `start: ${state.start ? "(" + state.start + ")" : "-"}\n` +
    `goal: ${state.goal ? "(" + state.goal + ")" : "-"}`;
}

function eventCell(ev) {
  const canvas = $("editor");
  const rect = canvas.getBoundingClientRect();
  const c = Math.floor((ev.clientX - rect.left) / rect.width * state.cols);
  const r = Math.floor((ev.clientY - rect.top) / rect.height * state.rows);
  if (r < 0 || c < 0 || r >= state.rows || c >= state.cols) return null;
  return [r, c];
}

function tool() {
  return document.querySelector("input[name=tool]:checked").value;
}

function same(a, b) { return a && b && a[0] === b[0] && a[1] === b[1]; }

// Cells of the segment a..b (Bresenham), both ends included.
function lineCells(a, b) {
  const out = [];
  let [r, c] = a;
  const dr = Math.abs(b[0] - r), dc = Math.abs(b[1] - c);
  const sr = r < b[0] ? 1 : -1, sc = c < b[1] ? 1 : -1;
  let err = dc - dr;
  for (;;) {
    out.push([r, c]);
    if (r === b[0] && c === b[1]) break;
    const e2 = 2 * err;
    if (e2 > -dr) { err -= dr; c += sc; }
    if (e2 < dc) { err += dc; r += sr; }
  }
  return out;
}

function applyTool(cell, redraw = true) {
  if (!cell) return;
  const t = tool();
  if (t === "start" || t === "goal") {
    if (state.grid[cell[0] * state.cols + cell[1]]) {
      setStatus(`(${cell}) is blocked: the ${t} must be a free cell`, true);
      return;
    }
    state[t] = cell;
    $("task-select").value = "";
    drawEditor();
    return;
  }
  const b = Number($("brush").value);
  const lo = -Math.floor((b - 1) / 2);
  for (let dr = lo; dr < lo + b; dr++) {
    for (let dc = lo; dc < lo + b; dc++) {
      const r = cell[0] + dr, c = cell[1] + dc;
      if (r < 0 || c < 0 || r >= state.rows || c >= state.cols) continue;
      if (t === "wall" && (same([r, c], state.start) || same([r, c], state.goal))) continue;
      state.grid[r * state.cols + c] = t === "wall" ? 1 : 0;
    }
  }
  if (redraw) drawEditor();
}

// ------------------------------------------------------------------ results
function b64bytes(text) {
  const bin = atob(text);
  const out = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; i++) out[i] = bin.charCodeAt(i);
  return out;
}

function unpackMask(text, n) {
  const bytes = b64bytes(text);
  const out = new Uint8Array(n);
  for (let i = 0; i < n; i++) out[i] = (bytes[i >> 3] >> (7 - (i & 7))) & 1;
  return out;
}

function decodeLevels(enc, n) {
  const bytes = b64bytes(enc.data);
  const out = new Float32Array(n);
  for (let i = 0; i < n; i++) out[i] = bytes[i] / 255;
  return out;
}

function clearResults() {
  $("results").innerHTML = "";
  $("summary").textContent = "";
  state.lastResult = null;
}

const pct = (x) => (x == null ? "n/a" : (100 * x).toFixed(1) + "%");
const fmt = (x, d = 2) => (x == null ? "none" : Number(x).toFixed(d));
const ms = (x, d) => (x == null ? "-" : Number(x).toFixed(d));  // null: no network / not run

function colorbar(ov) {
  const wrap = document.createElement("div");
  wrap.className = "colorbar";
  const c = document.createElement("canvas");
  c.width = 120; c.height = 10;
  const ctx = c.getContext("2d");
  for (let x = 0; x < c.width; x++) {
    ctx.fillStyle = css(cellColour(false, false, x / (c.width - 1)).map(Math.round));
    ctx.fillRect(x, 0, 1, c.height);
  }
  const lo = document.createElement("span"); lo.textContent = fmt(ov.lo, ov.kind === "h" ? 1 : 2);
  const hi = document.createElement("span"); hi.textContent = fmt(ov.hi, ov.kind === "h" ? 1 : 2);
  const label = document.createElement("span"); label.textContent = ov.label;
  wrap.append(lo, c, hi, label);
  return wrap;
}

function renderResults(res) {
  state.lastResult = res;
  const box = $("results");
  box.innerHTML = "";
  const a = res.astar;
  $("summary").innerHTML =
    `A*: cost <b>${fmt(a.cost)}</b>, <b>${a.expansions}</b> expansions ` +
    `(${res.shape[0]} x ${res.shape[1]}, corner cutting ` +
    `${res.corner_cutting ? "allowed" : "forbidden"})` +
    `<div class="legend"><span style="background:${css(PAL.blocked)}"></span>blocked` +
    `<span style="background:${css(PAL.expanded_on_free)}"></span>expanded` +
    `<span style="background:${css(PAL.path)}"></span>path` +
    `<span style="background:${css(PAL.start)}; border-radius:50%"></span>start` +
    `<span style="background:${css(PAL.goal)}"></span>goal` +
    `<span style="background:${css(cellColour(false, false, 1).map(Math.round))}"></span>` +
    `guidance map (high; expanded cells are drawn on top)</div>`;
  const n = res.shape[0] * res.shape[1];
  const lay = layout(256);
  const showOverlay = $("show-overlay").checked;
  for (const r of res.results) {
    const card = document.createElement("div");
    card.className = "result-card";
    card.dataset.planner = r.planner;
    card.dataset.cost = r.cost == null ? "" : String(r.cost);
    card.dataset.expansions = String(r.expansions);
    const h = document.createElement("h3");
    h.textContent = r.label;
    card.appendChild(h);
    if (r.error) {
      card.classList.add("failed");
      const e = document.createElement("div");
      e.className = "error";
      e.textContent = r.error;
      card.appendChild(e);
    }
    const canvas = document.createElement("canvas");
    canvas.className = "view";
    const expanded = r.expanded ? unpackMask(r.expanded, n) : null;
    const overlay = r.overlay && showOverlay ? decodeLevels(r.overlay, n) : null;
    const ctx = paint(canvas, lay, expanded, overlay);
    drawPath(ctx, lay, r.path);
    drawMarkers(ctx, lay, res.start, res.goal);
    card.appendChild(canvas);
    if (r.overlay && showOverlay) card.appendChild(colorbar(r.overlay));
    const rows = [
      ["cost", r.found ? fmt(r.cost, 3) : "no path"],
      ["expansions", String(r.expansions)],
      ["cost vs A*", pct(r.cost_ratio)],
      ["expansions vs A*", pct(r.expansions_ratio)],
      ["optimal", r.optimal ? "yes" : "no"],
      ["network ms", ms(r.network_ms, 1)],
      ["search ms", ms(r.search_ms, 2)],
    ];
    const table = document.createElement("table");
    for (const [k, v] of rows) {
      const tr = document.createElement("tr");
      const td1 = document.createElement("td"); td1.textContent = k;
      const td2 = document.createElement("td"); td2.textContent = v; td2.className = "num";
      tr.append(td1, td2);
      table.appendChild(tr);
    }
    card.appendChild(table);
    if (r.weights) {
      const w = document.createElement("div");
      w.className = "colorbar";
      w.textContent = `weights: ${r.weights}`;
      card.appendChild(w);
    }
    box.appendChild(card);
  }
}

function selectedPlanners() {
  return Array.from(document.querySelectorAll("#planner-list input:checked")).map((x) => x.value);
}

function planRequest() {
  if (!state.grid) throw new Error("no map yet");
  if (!state.start || !state.goal) throw new Error("place a start and a goal first");
  const planners = selectedPlanners();
  if (!planners.length) throw new Error("choose at least one planner");
  return {
    grid: gridRows(), start: state.start, goal: state.goal, planners,
    corner_cutting: $("corner-cutting").checked,
  };
}

async function run() {
  try {
    const req = planRequest();
    setStatus("planning...");
    const t0 = performance.now();
    const res = await api("/plan", req);
    state.lastRequest = req;
    renderResults(res);
    setStatus(`done in ${((performance.now() - t0) / 1000).toFixed(2)} s`);
  } catch (e) {
    setStatus(e.message, true);
  }
}

function download(blob, name) {
  const a = document.createElement("a");
  a.href = URL.createObjectURL(blob);
  a.download = name;
  document.body.appendChild(a);
  a.click();
  setTimeout(() => { URL.revokeObjectURL(a.href); a.remove(); }, 1000);
}

async function guarded(label, fn) {
  try {
    setStatus(label + "...");
    await fn();
    setStatus(label + ": done");
  } catch (e) {
    setStatus(e.message, true);
  }
}

// ------------------------------------------------------------------ setup
async function init() {
  const [palette, planners, classes, examples] = await Promise.all([
    api("/palette"), api("/planners"), api("/maps/classes"), api("/maps/examples")]);
  PAL = palette;
  const list = $("planner-list");
  const defaults = new Set(["astar", "gbfs-ppm", "wastar-ppm", "focal-ppm", "astar-hl"]);
  for (const p of planners) {
    const label = document.createElement("label");
    const box = document.createElement("input");
    box.type = "checkbox";
    box.value = p.name;
    box.id = "planner-" + p.name;
    box.disabled = !p.available;
    box.checked = p.available && defaults.has(p.name);
    label.append(box, " " + p.label);
    label.title = p.available ? p.description : `${p.description} Not available: ${p.reason}`;
    if (!p.available) label.className = "unavailable";
    list.appendChild(label);
  }
  // what each planner does (the server's one-line descriptions)
  const dl = $("planner-descriptions");
  for (const p of planners) {
    const dt = document.createElement("dt"); dt.textContent = p.label;
    const dd = document.createElement("dd"); dd.textContent = p.description;
    dl.append(dt, dd);
  }
  const cs = $("class-select");
  for (const [group, names] of Object.entries(classes)) {
    const og = document.createElement("optgroup");
    og.label = group === "mp" ? "MP classes" : "diverse classes";
    for (const n of names) {
      const o = document.createElement("option"); o.value = n; o.textContent = n;
      og.appendChild(o);
    }
    cs.appendChild(og);
  }
  const es = $("example-select");
  for (const n of examples) {
    const o = document.createElement("option"); o.value = n; o.textContent = n;
    es.appendChild(o);
  }

  const editor = $("editor");
  editor.addEventListener("mousedown", (ev) => {
    ev.preventDefault();
    state.drawing = true;
    state.lastCell = eventCell(ev);
    applyTool(state.lastCell);
  });
  editor.addEventListener("mousemove", (ev) => {
    if (!state.drawing || !(tool() === "wall" || tool() === "erase")) return;
    const cell = eventCell(ev);
    if (!cell) return;
    // mouse events come at intervals: paint every cell on the segment since the last one
    for (const c of lineCells(state.lastCell || cell, cell)) applyTool(c, false);
    state.lastCell = cell;
    drawEditor();
  });
  window.addEventListener("mouseup", () => { state.drawing = false; state.lastCell = null; });

  $("brush").addEventListener("input", () => { $("brush-value").textContent = $("brush").value; });
  $("task-select").addEventListener("change", (ev) => {
    if (ev.target.value !== "") chooseTask(Number(ev.target.value));
  });
  $("corner-cutting").addEventListener("change", refreshTaskLengths);
  $("show-overlay").addEventListener("change", () => {
    if (state.lastResult) renderResults(state.lastResult);
  });
  $("load-example").addEventListener("click", () => guarded("example", async () => {
    const m = await api("/maps/examples/" + encodeURIComponent($("example-select").value));
    setGrid(m.grid, m.tasks, m.name);
  }));
  $("generate").addEventListener("click", () => guarded("procedural map", async () => {
    const m = await api("/maps/procedural", {
      cls: $("class-select").value, seed: Number($("seed").value),
      size: Number($("proc-size").value),
    });
    setGrid(m.grid, m.tasks, m.name);
  }));
  $("load-tmp").addEventListener("click", () => guarded("TMP task", async () => {
    const m = await api("/maps/tmp-task?index=" + Number($("tmp-index").value));
    setGrid(m.grid, m.tasks, "tmp-task-" + $("tmp-index").value);
  }));
  $("new-map").addEventListener("click", () => {
    const r = Number($("new-rows").value), c = Number($("new-cols").value);
    if (!(r >= 2 && c >= 2 && r <= 1024 && c <= 1024)) {
      setStatus("rows and columns must be between 2 and 1024", true);
      return;
    }
    setGrid(Array(r).fill("0".repeat(c)), [], "playground");
    setStatus(`new ${r} x ${c} map`);
  });
  $("clear-map").addEventListener("click", () => {
    if (!state.grid) return;
    state.grid.fill(0);
    clearResults();
    drawEditor();
  });
  const readFile = (input) => new Promise((resolve, reject) => {
    const f = input.files[0];
    if (!f) { resolve(null); return; }
    const rd = new FileReader();
    rd.onload = () => resolve({ name: f.name, text: rd.result });
    rd.onerror = () => reject(new Error(`${f.name}: could not be read`));
    rd.readAsText(f);
  });
  const upload = () => guarded("upload", async () => {
    const map = await readFile($("map-file"));
    if (!map) throw new Error("choose a .map file first");
    const scen = await readFile($("scen-file"));
    const m = await api("/maps/upload", {
      map_text: map.text, map_name: map.name,
      scen_text: scen ? scen.text : null, scen_name: scen ? scen.name : "uploaded.scen",
    });
    setGrid(m.grid, m.tasks, m.name);
  });
  $("map-file").addEventListener("change", upload);
  $("scen-file").addEventListener("change", () => { if ($("map-file").files[0]) upload(); });

  $("run").addEventListener("click", run);
  $("export-map").addEventListener("click", () => guarded("export .map", async () => {
    if (!state.grid) throw new Error("no map yet");
    const text = await api("/export/map", { grid: gridRows() });
    download(new Blob([text], { type: "text/plain" }), state.mapName);
  }));
  $("export-scen").addEventListener("click", () => guarded("export .scen", async () => {
    if (!state.grid) throw new Error("no map yet");
    const tasks = state.tasks.length ? state.tasks.map((t) => ({ start: t.start, goal: t.goal }))
      : (state.start && state.goal ? [{ start: state.start, goal: state.goal }] : []);
    if (!tasks.length) throw new Error("no tasks: place a start and a goal first");
    const text = await api("/export/scen", { grid: gridRows(), tasks, map_name: state.mapName });
    download(new Blob([text], { type: "text/plain" }), state.mapName.replace(/\.map$/, "") + ".scen");
  }));
  $("export-png").addEventListener("click", () => guarded("export PNG", async () => {
    const blob = await api("/export/png", planRequest(), true);
    download(blob, "comparison.png");
  }));
  $("export-json").addEventListener("click", () => guarded("export JSON", async () => {
    if (!state.lastResult) throw new Error("run the planners first");
    const doc = { request: state.lastRequest, result: state.lastResult };
    download(new Blob([JSON.stringify(doc, null, 1)], { type: "application/json" }),
      "results.json");
  }));

  const m = await api("/maps/examples/" + encodeURIComponent(examples[0] || "example"));
  setGrid(m.grid, m.tasks, m.name);
  setStatus("ready");
}

init().catch((e) => setStatus("could not start: " + e.message, true));
