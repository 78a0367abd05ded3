// The bench's page: the live view of a running run and the browser of finished runs.
// Plain JavaScript, no build step; charts by uPlot (vendored beside this file).
"use strict";

const token = new URLSearchParams(location.search).get("token") || "";
const $ = (id) => document.getElementById(id);
const COLORS = ["#1e88e5", "#e53935", "#43a047", "#fb8c00", "#8e24aa", "#00acc1", "#6d4c41", "#3949ab"];

function say(text, bad) {
  const m = $("message");
  m.textContent = text;
  m.className = bad ? "bad" : "";
}

async function getJson(url) {
  const r = await fetch(url);
  const body = await r.json().catch(() => ({ error: r.statusText }));
  if (!r.ok) throw new Error(body.error || r.statusText);
  return body;
}

function cell(row, text, cls) {
  const td = row.insertCell();
  td.textContent = text === undefined || text === null ? "" : String(text);
  if (cls) td.className = cls;
  return td;
}

function fmt(x, digits) {
  return typeof x === "number" && isFinite(x) ? x.toFixed(digits) : "-";
}

// ---------------------------------------------------------------- live view

const live = {
  signals: [],        // {index, name, unit, description}
  panels: [],         // {el, select, plot, chosen: [signal index]}
  source: null,
  streamed: [],       // signal indices of the open stream, in its order
  t: [], v: [],       // the stream's points: times, and per streamed signal
  dirty: false,
  draws: 0,           // chart updates in the last second, for the status
  redraws: 0,         // chart updates since the page opened (one per animation frame at most)
  plotDraws: 0,       // canvases drawn since the page opened (uPlot's draw hook, every panel)
  frameEvents: 0,     // frame events received since the page opened
  missed: 0,
  shown: {},          // the status as last put on the page, per part: unchanged parts are left alone
};

function chartWidth() {
  return Math.max(400, document.querySelector("section.charts").clientWidth - 40);
}

function unitsOf(indices) {
  const units = [...new Set(indices.map((i) => live.signals[i].unit || "-"))];
  return units.join(", ");
}

function makePlot(panel) {
  if (panel.plot) panel.plot.destroy();
  panel.plot = null;
  if (panel.chosen.length === 0) return;
  const series = [{ label: "t [s]" }].concat(panel.chosen.map((s, k) => ({
    label: `${live.signals[s].name} [${live.signals[s].unit}]`,
    stroke: COLORS[k % COLORS.length],
    width: 1.5,
    spanGaps: true,
  })));
  const opts = {
    width: chartWidth(),
    height: 220,
    series,
    scales: { x: { time: false } },
    axes: [{ label: "time [s]" }, { label: unitsOf(panel.chosen), size: 60 }],
    hooks: { draw: [() => { live.plotDraws++; }] },
  };
  panel.plot = new uPlot(opts, [[], ...panel.chosen.map(() => [])], panel.chart);
}

function addPanel(chosen) {
  const el = document.createElement("div");
  el.className = "panel";
  const pick = document.createElement("div");
  pick.className = "pick";
  const select = document.createElement("select");
  select.multiple = true;
  select.size = 4;
  const groups = {};
  for (const s of live.signals) {
    const component = s.name.split(".")[0];
    if (!groups[component]) {
      groups[component] = document.createElement("optgroup");
      groups[component].label = component;
      select.appendChild(groups[component]);
    }
    const o = new Option(`${s.name} [${s.unit}]`, s.index);
    o.title = s.description;
    o.selected = chosen.includes(s.index);
    groups[component].appendChild(o);
  }
  const remove = document.createElement("button");
  remove.textContent = "remove panel";
  pick.append(select, remove);
  const chart = document.createElement("div");
  el.append(pick, chart);
  $("panels").appendChild(el);
  const panel = { el, select, chart, plot: null, chosen };
  live.panels.push(panel);
  select.addEventListener("change", () => {
    panel.chosen = [...select.selectedOptions].map((o) => Number(o.value));
    makePlot(panel);
    openStream();
  });
  remove.addEventListener("click", () => {
    if (panel.plot) panel.plot.destroy();
    el.remove();
    live.panels = live.panels.filter((p) => p !== panel);
    openStream();
  });
  makePlot(panel);
}

// The first panels: signals grouped by unit, a few per panel.
function defaultPanels() {
  const byUnit = new Map();
  for (const s of live.signals) {
    if (!byUnit.has(s.unit)) byUnit.set(s.unit, []);
    byUnit.get(s.unit).push(s.index);
  }
  const groups = [...byUnit.values()].sort((a, b) => b.length - a.length).slice(0, 3);
  for (const g of groups) addPanel(g.slice(0, 4));
}

function openStream(force) {
  const wanted = [...new Set(live.panels.flatMap((p) => p.chosen))];
  if (live.source && !force && wanted.join() === live.streamed.join()) return;
  if (live.source) live.source.close();
  live.streamed = wanted;
  live.t = [];
  live.v = wanted.map(() => []);
  // The stream starts with what the server still holds, so a new panel has history.
  // The server reduces the points to the chart's pixels: min and max of each.
  const span = Number($("window").value) || 10;
  const bucket = span / chartWidth();
  live.source = new EventSource(`/api/live/feed?signals=${wanted.join(",")}&bucket=${bucket}`);
  live.source.addEventListener("frame", (e) => {
    const f = JSON.parse(e.data);
    live.frameEvents++;
    for (const x of f.t) live.t.push(x);
    f.v.forEach((col, k) => { for (const y of col) live.v[k].push(y); });
    live.missed = f.missed;
    trim();
    live.dirty = true;
  });
  live.source.addEventListener("status", (e) => showStatus(JSON.parse(e.data)));
  live.source.addEventListener("end", () => {
    live.source.close();
    say("the run ended");
  });
  live.source.onerror = () => say("the live stream was interrupted; reconnecting", true);
}

function trim() {
  const span = Number($("window").value) || 10;
  const last = live.t[live.t.length - 1];
  let cut = 0;
  while (cut < live.t.length && live.t[cut] < last - span) cut++;
  if (cut > 0) {
    live.t.splice(0, cut);
    for (const col of live.v) col.splice(0, cut);
  }
}

// At most one redraw per animation frame, whatever number of frame events came since:
// each panel's plot is kept and given its new data (uPlot redraws its canvas only).
function draw() {
  if (live.dirty) {
    live.dirty = false;
    for (const p of live.panels) {
      if (!p.plot) continue;
      const cols = p.chosen.map((s) => live.v[live.streamed.indexOf(s)] || []);
      p.plot.setData([live.t, ...cols]);
    }
    live.draws++;
    live.redraws++;
  }
  requestAnimationFrame(draw);
}

// Sets an element's text only when it changed: an unchanged text costs no layout.
function text(id, value) {
  const el = $(id);
  const t = value === undefined || value === null ? "" : String(value);
  if (el.textContent !== t) el.textContent = t;
}

// Rebuilds a table's rows only when what they show changed.
function rows(id, list, fill) {
  const key = JSON.stringify(list);
  if (live.shown[id] === key) return;
  live.shown[id] = key;
  const body = $(id).tBodies[0];
  body.replaceChildren();
  for (const item of list) fill(body.insertRow(), item);
}

function verdictState(v) {
  // Known before the end: it can no longer change.
  if (v.state === "pending" || v.known_at_s === undefined) return v.state;
  return `${v.state} (at ${fmt(v.known_at_s, 3)} s)`;
}

function showStatus(s) {
  text("title", `bench: ${s.scenario}`);
  const state = $("state");
  text("state", s.state);
  if (state.className !== `badge ${s.state}`) state.className = `badge ${s.state}`;
  text("sim-time", fmt(s.time_s, 3));
  text("end-time", fmt(s.end_time_s, 3));
  text("step", s.step);
  text("steps", s.steps_planned);
  text("rtf", s.real_time_factor === null ? "-" :
    fmt(s.real_time_factor, 2) + (s.paced_factor ? ` (paced at ${s.paced_factor})` : " (not paced)"));
  text("misses", s.deadline_misses === null ? "- (not paced)" : s.deadline_misses);
  text("missed", `${live.missed} (run side: ${s.batches_dropped})`);
  text("error", s.error || "");
  rows("components", s.components, (row, c) => {
    cell(row, c.name); cell(row, c.kind); cell(row, c.hosting); cell(row, c.state);
  });
  rows("verdicts", s.verdicts, (row, v) => {
    row.dataset.verdict = v.name;
    row.dataset.state = v.state;
    cell(row, v.name);
    const st = cell(row, verdictState(v), v.state === "fail" ? "fail" : v.state === "pass" ? "pass" : "pending");
    if (v.message) st.title = v.message;
    cell(row, v.shown);
    cell(row, v.message);
  });
}

async function command(name) {
  const body = { command: name };
  if (name === "run_to") body.time = Number($("run-to").value);
  if (name === "set_override" || name === "release_override") {
    body.signal = $("override-signal").value;
    if (name === "set_override") body.value = Number($("override-value").value);
  }
  const r = await fetch("/api/control", {
    method: "POST",
    headers: { "Content-Type": "application/json", "X-Bench-Token": token },
    body: JSON.stringify(body),
  });
  const answer = await r.json().catch(() => ({ error: r.statusText }));
  if (r.ok) say(answer.ok); else say(`${name}: ${answer.error}`, true);
}

async function startLive(info) {
  const signals = await getJson("/api/live/signals");
  live.signals = signals.signals;
  // What an override can hold: inputs, outputs and tunable parameters, with units.
  const overridable = new Map(signals.overridable.map((o) => [o.name, o]));
  for (const o of signals.overridable) {
    const label = `${o.what} [${o.unit}]${o.description ? ` ${o.description}` : ""}`;
    $("override-names").appendChild(new Option(label, o.name));
  }
  $("override-signal").addEventListener("input", () => {
    const o = overridable.get($("override-signal").value);
    $("override-unit").textContent = o ? o.unit : "";
  });
  for (const b of document.querySelectorAll("button[data-command]")) {
    const name = b.dataset.command;
    if (!info.controls[name]) {
      b.disabled = true;
      b.title = "not available in this build";
    } else if (!token) {
      b.disabled = true;
      b.title = "open the address printed with its token to change the run";
    }
    b.addEventListener("click", () => command(name));
  }
  $("add-panel").addEventListener("click", () => addPanel([]));
  $("window").addEventListener("change", () => openStream(true));
  defaultPanels();
  showStatus(await getJson("/api/live/status"));
  openStream();
  requestAnimationFrame(draw);
  setInterval(() => { text("fps", live.draws); live.draws = 0; }, 1000);
  window.addEventListener("resize", () => {
    for (const p of live.panels) if (p.plot) p.plot.setSize({ width: chartWidth(), height: 220 });
  });
}

// ---------------------------------------------------------------- finished runs

const browse = { runs: [], overlay: null };

async function startRuns() {
  const list = await getJson("/api/runs");
  $("runs-root").textContent = `${list.root} (${list.total})`;
  browse.runs = list.runs;
  const body = $("run-list").tBodies[0];
  body.replaceChildren();
  for (const r of list.runs) {
    const row = body.insertRow();
    const tick = document.createElement("input");
    tick.type = "checkbox";
    tick.disabled = !r.has_log;
    tick.dataset.path = r.path;
    tick.addEventListener("change", overlayColumns);
    row.insertCell().appendChild(tick);
    const link = document.createElement("a");
    link.href = "#";
    link.textContent = r.path;
    link.addEventListener("click", (e) => { e.preventDefault(); showRun(r.path); });
    row.insertCell().appendChild(link);
    cell(row, r.scenario);
    cell(row, r.status, r.status === "completed" ? "pass" : "fail");
    cell(row, `${r.verdicts_passed} pass, ${r.verdicts_failed} fail`);
    cell(row, `${fmt(r.simulated_time_s, 2)} s`);
  }
  $("overlay-draw").addEventListener("click", drawOverlay);
}

function ticked() {
  return [...document.querySelectorAll("#run-list input:checked")].map((t) => t.dataset.path);
}

async function overlayColumns() {
  const select = $("overlay-columns");
  const had = new Set([...select.selectedOptions].map((o) => o.value));
  const columns = new Set();
  for (const path of ticked()) {
    const run = await getJson(`/api/run?path=${encodeURIComponent(path)}`);
    run.columns.slice(1).forEach((c) => columns.add(c));
  }
  select.replaceChildren(...[...columns].map((c) => {
    const o = new Option(c, c);
    o.selected = had.has(c);
    return o;
  }));
}

async function drawOverlay() {
  const columns = [...$("overlay-columns").selectedOptions].map((o) => o.value);
  const paths = ticked();
  if (columns.length === 0 || paths.length === 0) {
    say("tick runs and pick columns to overlay", true);
    return;
  }
  try {
    const tables = [];
    const series = [{ label: "t [s]" }];
    for (const path of paths) {
      const run = await getJson(`/api/run?path=${encodeURIComponent(path)}`);
      const have = columns.filter((c) => run.columns.includes(c));
      if (have.length === 0) continue;
      const log = await getJson(`/api/run/log?path=${encodeURIComponent(path)}&columns=${encodeURIComponent(have.join("\n"))}&points=4000`);
      tables.push([log.t, ...log.v]);
      for (const c of have) {
        series.push({ label: `${path}: ${c}`, stroke: COLORS[(series.length - 1) % COLORS.length], width: 1.5, spanGaps: true });
      }
    }
    if (browse.overlay) browse.overlay.destroy();
    const units = [...new Set(columns.map((c) => (c.match(/\[(.*)\]/) || [])[1] || "-"))].join(", ");
    const opts = {
      width: Math.max(500, $("overlay-chart").clientWidth || 900), height: 320, series,
      scales: { x: { time: false } },
      axes: [{ label: "time [s]" }, { label: units, size: 60 }],
    };
    // The runs' times merged onto one axis (a run without a time has no point there).
    browse.overlay = new uPlot(opts, uPlot.join(tables), $("overlay-chart"));
    say(`overlay of ${paths.length} runs`);
  } catch (e) {
    say(`overlay: ${e.message}`, true);
  }
}

async function showRun(path) {
  try {
    const run = await getJson(`/api/run?path=${encodeURIComponent(path)}`);
    const s = run.summary;
    $("run-detail").hidden = false;
    $("run-name").textContent = run.path;
    const facts = $("run-facts");
    facts.replaceChildren();
    for (const [label, value] of [
      ["scenario", s.scenario], ["status", s.status], ["error", s.error],
      ["simulated time", `${fmt(s.simulated_time_s, 3)} s`], ["wall time", `${fmt(s.wall_time_s, 3)} s`],
      ["real-time factor", fmt(s.real_time_factor, 1)], ["steps", `${s.rows_logged} of ${s.steps_planned + 1}`],
      ["hosting", s.hosting], ["config", s.config_file],
    ]) {
      if (value === undefined || value === null) continue;
      const row = facts.insertRow();
      const th = document.createElement("th");
      th.textContent = label;
      row.appendChild(th);
      cell(row, value);
    }
    const verdicts = $("run-verdicts").tBodies[0];
    verdicts.replaceChildren();
    for (const v of s.verdicts || []) {
      const row = verdicts.insertRow();
      cell(row, v.name);
      cell(row, v.status, v.status === "fail" ? "fail" : "pass");
      cell(row, v.shown);
      cell(row, v.expect || "pass");
    }
    const figures = $("run-figures");
    figures.replaceChildren();
    const files = $("run-files");
    files.replaceChildren();
    for (const f of run.files) {
      const href = `/files/${f.path.split("/").map(encodeURIComponent).join("/")}`;
      if (/\.png$/i.test(f.path)) {
        const img = document.createElement("img");
        img.src = href;
        img.alt = img.title = f.path;
        figures.appendChild(img);
      }
      const li = document.createElement("li");
      const a = document.createElement("a");
      a.href = href;
      a.textContent = f.path.slice(run.path.length + 1) || f.path;
      li.append(a, ` (${f.size} bytes)`);
      files.appendChild(li);
    }
  } catch (e) {
    say(e.message, true);
  }
}

// ---------------------------------------------------------------- start

function showTab(name) {
  $("live").hidden = name !== "live";
  $("runs").hidden = name !== "runs";
  $("tab-live").classList.toggle("on", name === "live");
  $("tab-runs").classList.toggle("on", name === "runs");
}

(async function start() {
  try {
    const info = await getJson("/api/info");
    let runsStarted = false;
    const openRuns = async () => {
      showTab("runs");
      if (!runsStarted) { runsStarted = true; await startRuns(); }
    };
    if (info.runs_folder) {
      $("tab-runs").hidden = false;
      $("tab-runs").addEventListener("click", openRuns);
    }
    if (info.mode === "live") {
      $("tab-live").hidden = false;
      $("tab-live").addEventListener("click", () => showTab("live"));
      showTab("live");
      await startLive(info);
    } else {
      await openRuns();
    }
  } catch (e) {
    say(e.message, true);
  }
})();
