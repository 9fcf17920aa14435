// The unscene viewer: a runs page (summaries, failure categories, a sortable and filterable
// episode table), an episode page (frame by frame, with the step's data and plots) and a
// compare page (two runs on one episode with one step cursor). Plain ES modules, no build
// step, nothing fetched from outside this server. With `unscene view --live`, the live page
// (live.js, #/live) steps an agent from here; its sessions are runs like the others.

import { showLive } from "./live.js";

const TYPES = ["bathroom", "bedroom", "dining_room", "kitchen", "living_room"];
const OUTCOMES = ["success", "near_target", "wrong_room", "elsewhere", "stuck", "timeout", "agent_error"];
const ROW_LIMIT = 400;

const app = document.getElementById("app");
const crumbs = document.getElementById("crumbs");
let runs = [];
let cleanup = () => {};

async function api(path) {
  const response = await fetch(path);
  const body = await response.json();
  if (!response.ok) throw new Error(body.error || response.statusText);
  return body;
}

function el(tag, attributes = {}, ...children) {
  const node = document.createElement(tag);
  for (const [key, value] of Object.entries(attributes)) {
    if (key === "class") node.className = value;
    else if (key.startsWith("on")) node.addEventListener(key.slice(2), value);
    else node.setAttribute(key, value);
  }
  for (const child of children.flat()) node.append(child instanceof Node ? child : document.createTextNode(String(child)));
  return node;
}

const fmt = (v, digits = 3) => (v === null || v === undefined ? "–" : Number(v).toFixed(digits));
const mean = (xs) => (xs.length ? xs.reduce((a, b) => a + b, 0) / xs.length : 0);

function summarise(episodes) {
  const s = { n: episodes.length, success: mean(episodes.map((e) => (e.success ? 1 : 0))), spl: mean(episodes.map((e) => e.spl)),
              perType: {}, outcomes: {} };
  for (const t of TYPES) {
    const mine = episodes.filter((e) => e.target_room_type === t);
    s.perType[t] = { n: mine.length, success: mean(mine.map((e) => (e.success ? 1 : 0))), spl: mean(mine.map((e) => e.spl)) };
  }
  for (const o of OUTCOMES) s.outcomes[o] = episodes.filter((e) => e.outcome === o).length;
  return s;
}

// ---------------------------------------------------------------------------------------
// Runs page.

async function showRuns() {
  crumbs.textContent = "";
  app.replaceChildren("Loading…");
  runs = await api("/api/runs");
  const cards = [];
  // A server with live episodes offers them first.
  const live = await fetch("/api/live").then((r) => r.ok, () => false);
  if (live) cards.push(el("section", { class: "card" }, el("a", { class: "button", id: "live-link", href: "#/live" }, "live episode"),
    " step an agent from here, drive it with the keyboard, swap a component of its stack"));
  for (const run of runs) cards.push(await runCard(run));
  app.replaceChildren(...cards);
  // A run still being written refreshes itself until it is complete.
  if (runs.some((r) => r.status === "running")) {
    const timer = setTimeout(() => { if (!location.hash.replace(/^#\/?/, "")) route(); }, 3000);
    cleanup = () => clearTimeout(timer);
  }
}

async function runCard(run) {
  const episodes = await api(`/api/runs/${run.index}/episodes`);
  const s = summarise(episodes);
  const state = { success: "all", target: "all", outcome: "all", scene: "", sort: "episode_id", descending: false };
  const tableHolder = el("div");
  const outcomeButtons = OUTCOMES.map((o) =>
    el("button", { "data-outcome": o, onclick: () => { state.outcome = state.outcome === o ? "all" : o; redraw(); } }, `${o} ${s.outcomes[o]}`));
  const successButtons = [["all", "all"], ["1", "successes"], ["0", "failures"]].map(([value, label]) =>
    el("button", { id: `filter-${label}-${run.index}`, class: label === "failures" ? "filter-failures" : "", onclick: () => { state.success = value; redraw(); } }, label));
  const target = el("select", { onchange: (e) => { state.target = e.target.value; redraw(); } },
    el("option", { value: "all" }, "all targets"), ...TYPES.map((t) => el("option", { value: t }, t)));
  const scene = el("input", { placeholder: "house", oninput: (e) => { state.scene = e.target.value; redraw(); } });

  function redraw() {
    for (const b of outcomeButtons) b.classList.toggle("on", b.dataset.outcome === state.outcome);
    successButtons.forEach((b, i) => b.classList.toggle("on", ["all", "1", "0"][i] === state.success));
    let rows = episodes.filter((e) =>
      (state.success === "all" || (e.success ? "1" : "0") === state.success) &&
      (state.target === "all" || e.target_room_type === state.target) &&
      (state.outcome === "all" || e.outcome === state.outcome) &&
      (!state.scene || e.scene_id.includes(state.scene)));
    const key = state.sort;
    // Missing values (no mapper, no point) sort last either way.
    const numeric = key === "episode_id" ? (e) => Number(e.episode_id) || 0 : (e) => e[key];
    const missing = (v) => v === null || v === undefined;
    rows.sort((a, b) => {
      const x = numeric(a), y = numeric(b);
      if (missing(x) || missing(y)) return missing(x) - missing(y);
      return (x < y ? -1 : x > y ? 1 : 0) * (state.descending ? -1 : 1);
    });
    const columns = [["episode_id", "episode"], ["scene_id", "house"], ["target_room_type", "target"], ["success", "success"],
                     ["spl", "SPL"], ["geodesic_distance", "l (m)"], ["steps", "steps"], ["collisions", "collisions"], ["outcome", "outcome"],
                     ["stopped_in", "stopped in"], ["point_error", "point error (m)"], ["map_miou", "map mIoU"]];
    const head = el("tr", {}, columns.map(([k, label]) =>
      el("th", { onclick: () => { state.descending = state.sort === k ? !state.descending : false; state.sort = k; redraw(); } },
         label + (state.sort === k ? (state.descending ? " ▼" : " ▲") : ""))));
    const body = rows.slice(0, ROW_LIMIT).map((e) =>
      el("tr", { class: "row episode-row", onclick: () => { location.hash = `#/run/${run.index}/episode/${e.episode_id}`; } },
         el("td", {}, e.episode_id), el("td", {}, e.scene_id), el("td", {}, e.target_room_type),
         el("td", { class: e.success ? "ok" : "bad" }, e.success ? "yes" : "no"), el("td", {}, fmt(e.spl)),
         el("td", {}, fmt(e.geodesic_distance, 2)), el("td", {}, e.steps), el("td", {}, e.collisions), el("td", {}, e.outcome),
         el("td", {}, e.stopped_in || "–"), el("td", {}, fmt(e.point_error, 2)), el("td", {}, fmt(e.map_miou, 1))));
    tableHolder.replaceChildren(
      el("div", { class: "muted" }, `showing ${Math.min(rows.length, ROW_LIMIT)} of ${rows.length} matching episodes (${episodes.length} in all)`),
      el("table", {}, head, ...body));
  }
  redraw();
  const perType = el("table", {}, el("tr", {}, el("th", {}, "target"), el("th", {}, "episodes"), el("th", {}, "success"), el("th", {}, "SPL")),
    TYPES.map((t) => el("tr", {}, el("td", {}, t), el("td", {}, s.perType[t].n), el("td", {}, fmt(s.perType[t].success)), el("td", {}, fmt(s.perType[t].spl)))));
  const progress = run.status === "running"
    ? ` (running: ${run.episodes_done}${run.episodes_total ? ` of ${run.episodes_total}` : ""} episodes; this page refreshes itself)`
    : run.status === "failed" ? " (failed)" : "";
  const others = runs.filter((r) => r.index !== run.index);
  // A live session's run: the episode it is playing, to be watched step by step.
  const live = run.live ? el("div", { class: "live-run" }, `live session ${run.live.session}: episode ${run.live.episode_id} at step ${run.live.t} `,
    el("a", { class: "button", href: `#/live/${run.live.session}` }, "watch")) : "";
  // The episodes being recorded (by `unscene run` or a Recorder), to be watched up to their
  // latest step; those an interrupted run left, to be opened. A live session's has its own link.
  const recording = run.live ? [] : run.recording || [];
  const beingRecorded = recording.length ? el("div", { class: "recording-run" }, recording.map((r) =>
    r.state === "unreadable"
      ? el("div", { class: "bad" }, `episode ${r.episode_id} being recorded: ${r.error}`)
      : el("div", { class: `recording-episode ${r.state}` },
          `${r.state === "recording" ? "recording" : "interrupted"}: episode ${r.episode_id} (${r.scene_id}, target ${r.target_room_type}) at step ${r.t} `,
          el("a", { class: "button watch", href: `#/run/${run.index}/episode/${r.episode_id}` }, r.state === "recording" ? "watch" : "open")))) : "";
  return el("section", { class: "card run" },
    el("h2", {}, `${run.name}`, el("span", { class: "muted run-status" }, `  ${run.agent}${progress}`)), live, beingRecorded,
    el("div", { class: "stats" },
       el("div", { class: "stat" }, el("b", {}, s.n), "episodes"),
       el("div", { class: "stat" }, el("b", {}, fmt(s.success)), "success"),
       el("div", { class: "stat" }, el("b", {}, fmt(s.spl)), "SPL")),
    el("div", { class: "stats" }, perType),
    el("div", { class: "outcomes" }, "failure categories: ", outcomeButtons),
    el("div", { class: "filters" }, successButtons, target, scene),
    others.length ? el("div", {}, "episode by episode against: ",
      others.map((r) => el("a", { class: "button compare-runs", href: `#/compare-runs/${r.index}/${run.index}` }, r.name))) : "",
    tableHolder);
}

// ---------------------------------------------------------------------------------------
// Episode and compare pages.

// Round tick values covering [lo, hi], about `count` of them (1, 2 or 5 times a power of 10).
function ticks(lo, hi, count) {
  const raw = (hi - lo) / Math.max(count, 1);
  const power = Math.pow(10, Math.floor(Math.log10(raw || 1)));
  const step = [1, 2, 5, 10].map((m) => m * power).find((s) => s >= raw) || raw;
  const out = [];
  for (let v = Math.ceil(lo / step - 1e-9) * step; v <= hi + step * 1e-9; v += step) out.push(Math.abs(v) < step * 1e-9 ? 0 : v);
  return out;
}

const PLOT = { left: 40, right: 8, top: 18, bottom: 17 };

// The canvas at the screen's pixel ratio, cleared: its context and its size in CSS pixels.
function canvasContext(canvas) {
  const ratio = window.devicePixelRatio || 1;
  canvas.width = canvas.clientWidth * ratio;
  canvas.height = canvas.clientHeight * ratio;
  const g = canvas.getContext("2d");
  g.scale(ratio, ratio);
  return { g, w: canvas.clientWidth, h: canvas.clientHeight };
}

// A per-step plot with axes and ticks: one or more series ({values, colour, name}, a value
// or null per step), the step cursor, and a legend when there are several series.
function plot(canvas, series, cursor, label) {
  const { g, w, h } = canvasContext(canvas);
  const { left, right, top, bottom } = PLOT;
  g.clearRect(0, 0, w, h);
  g.font = "11px sans-serif";
  g.fillStyle = "#3b3b40";
  g.textAlign = "left";
  g.fillText(label, left, 12);
  const n = Math.max(1, ...series.map((x) => x.values.length));
  canvas.dataset.steps = String(n);
  const finite = series.flatMap((x) => x.values.filter((v) => Number.isFinite(v)));
  if (!finite.length) { g.fillStyle = "#6b6b70"; g.fillText("none", left, top + 16); return; }
  // From 0 for the non-negative series (distances, IoU); an agent's own scalars may go below.
  let lo = Math.min(0, ...finite), hi = Math.max(...finite);
  if (hi - lo < 1e-9) hi = lo + 1;
  const yTicks = ticks(lo, hi, 3);
  lo = Math.min(lo, yTicks[0]);
  hi = Math.max(hi, yTicks[yTicks.length - 1]);
  const X = (i) => left + (i / Math.max(n - 1, 1)) * (w - left - right);
  const Y = (v) => h - bottom - ((v - lo) / (hi - lo)) * (h - top - bottom);
  g.strokeStyle = "#e4e4e8";
  g.fillStyle = "#6b6b70";
  g.textAlign = "right";
  for (const v of yTicks) {
    g.beginPath(); g.moveTo(left, Y(v)); g.lineTo(w - right, Y(v)); g.stroke();
    g.fillText(Math.abs(v) >= 100 || Number.isInteger(v) ? String(Math.round(v)) : v.toFixed(Math.abs(v) < 1 ? 2 : 1), left - 4, Y(v) + 4);
  }
  g.textAlign = "center";
  for (const t of ticks(0, n - 1, 6).filter((t) => Number.isInteger(t))) {
    g.beginPath(); g.moveTo(X(t), h - bottom); g.lineTo(X(t), h - bottom + 3); g.strokeStyle = "#9a9aa0"; g.stroke();
    g.fillText(String(t), X(t), h - 4);
  }
  g.strokeStyle = "#9a9aa0";
  g.beginPath(); g.moveTo(left, top - 4); g.lineTo(left, h - bottom); g.lineTo(w - right, h - bottom); g.stroke();
  for (const { values, colour } of series) {
    g.strokeStyle = colour;
    g.lineWidth = 1.5;
    g.beginPath();
    let drawing = false;
    values.forEach((v, i) => {
      if (!Number.isFinite(v)) { drawing = false; return; }
      drawing ? g.lineTo(X(i), Y(v)) : g.moveTo(X(i), Y(v));
      drawing = true;
    });
    g.stroke();
    g.lineWidth = 1;
  }
  const cx = X(Math.min(cursor, n - 1));
  g.strokeStyle = "#d46a00";
  g.beginPath(); g.moveTo(cx, top - 4); g.lineTo(cx, h - bottom); g.stroke();
  if (series.length > 1) {
    g.textAlign = "right";
    let x = w - right;
    for (const { colour, name } of [...series].reverse()) {
      g.fillStyle = colour;
      g.fillText(name, x, 12);
      x -= g.measureText(name).width + 12;
    }
  }
}

const ACTION_COLOURS = { MOVE_FORWARD: "#9a9aa0", TURN_LEFT: "#1f6fd1", TURN_RIGHT: "#d46a00", STOP: "#111111" };

// The actions step by step as coloured ticks on the plots' step axis, collisions as red dots
// above them, and the cursor.
function actionStrip(canvas, steps, cursor) {
  const { g, w, h } = canvasContext(canvas);
  const { left, right } = PLOT;
  const n = Math.max(1, steps.length);
  canvas.dataset.steps = String(n);
  const X = (i) => left + (i / Math.max(n - 1, 1)) * (w - left - right);
  g.clearRect(0, 0, w, h);
  g.font = "11px sans-serif";
  g.fillStyle = "#3b3b40";
  g.fillText("actions and collisions", left, 12);
  const width = Math.max(1, (w - left - right) / n);
  steps.forEach((x, i) => {
    if (x.action) { g.fillStyle = ACTION_COLOURS[x.action] || "#000"; g.fillRect(X(i) - width / 2, 26, width, 14); }
    if (x.collided) { g.fillStyle = "#d62828"; g.beginPath(); g.arc(X(i), 20, 2.5, 0, 2 * Math.PI); g.fill(); }
  });
  let lx = left;
  g.font = "10px sans-serif";
  for (const [name, colour] of [["forward", ACTION_COLOURS.MOVE_FORWARD], ["left", ACTION_COLOURS.TURN_LEFT], ["right", ACTION_COLOURS.TURN_RIGHT], ["stop", ACTION_COLOURS.STOP], ["collision", "#d62828"]]) {
    g.fillStyle = colour; g.fillRect(lx, h - 10, 8, 8);
    g.fillStyle = "#6b6b70"; g.fillText(name, lx + 11, h - 2);
    lx += g.measureText(name).width + 24;
  }
  g.strokeStyle = "#d46a00";
  g.beginPath(); g.moveTo(X(Math.min(cursor, n - 1)), 16); g.lineTo(X(Math.min(cursor, n - 1)), 42); g.stroke();
}

// A plot canvas that seeks: a click, or a drag, sets the step under the pointer.
function seekablePlot(set) {
  const canvas = el("canvas", { class: "plot" });
  const seek = (event) => {
    const n = Number(canvas.dataset.steps || 1);
    const box = canvas.getBoundingClientRect();
    const f = (event.clientX - box.left - PLOT.left) / Math.max(box.width - PLOT.left - PLOT.right, 1);
    set(Math.round(Math.max(0, Math.min(1, f)) * (n - 1)));
  };
  canvas.addEventListener("pointerdown", (event) => { canvas.setPointerCapture(event.pointerId); seek(event); });
  canvas.addEventListener("pointermove", (event) => { if (event.buttons & 1) seek(event); });
  return canvas;
}

// The step view's address: reloading or sharing it opens the same step, at the same scale,
// with the same panels (a layout spec, as `?layout=` takes it) and the planner's layer on or
// off (`/planner/0`, as `?planner=0`).
function stepLink(base, t, scale, layout = "", planner = true) {
  return `${base}/step/${t}${scale > 1 ? `/scale/${scale}` : ""}${layout ? `/layout/${layout}` : ""}${planner ? "" : "/planner/0"}`;
}

function copyLinkButton() {
  const button = el("button", { class: "copy-link", onclick: async () => {
    try {
      await navigator.clipboard.writeText(location.href);
      button.textContent = "link copied";
    } catch {
      window.prompt("the link to this step", location.href);
    }
    setTimeout(() => { button.textContent = "copy link"; }, 1500);
  } }, "copy link");
  return button;
}

// One step cursor over `frames` frames (state.frames grows while an episode is recorded).
function stepper(frames, onChange) {
  const state = { t: 0, playing: null, frames };
  const set = (t) => { state.t = Math.max(0, Math.min(state.frames - 1, t)); onChange(state.t); };
  const keys = (event) => {
    if (event.target.tagName === "INPUT" && event.target.type !== "range") return;
    const step = event.shiftKey ? 10 : 1;
    if (event.key === "ArrowRight") { set(state.t + step); event.preventDefault(); }
    else if (event.key === "ArrowLeft") { set(state.t - step); event.preventDefault(); }
    else if (event.key === " ") { toggle(); event.preventDefault(); }
    else if (event.key === "Home") set(0);
    else if (event.key === "End" || event.key === "s") set(state.frames - 1);
    else if (event.key === "c" && state.onCollision) state.onCollision();
  };
  const toggle = () => {
    if (state.playing) { clearInterval(state.playing); state.playing = null; return; }
    state.playing = setInterval(() => { if (state.t >= state.frames - 1) toggle(); else set(state.t + 1); }, 100);
  };
  document.addEventListener("keydown", keys);
  state.set = set;
  state.toggle = toggle;
  state.dispose = () => { document.removeEventListener("keydown", keys); if (state.playing) clearInterval(state.playing); };
  return state;
}

// The frame's panels, as `unscene render --layout` names them: [name, what it shows, in the default].
const PANELS = [
  ["rgb", "the RGB view", true], ["map", "the allocentric map", true], ["ego", "the egocentric map", true],
  ["status", "the step's status", true], ["crops", "the ground-truth ego crops", true],
  ["beliefs", "the predicted belief maps", true], ["depth", "the depth image (metres)", false],
  ["occupancy", "the depth planner's occupancy grid, plan and waypoint", false],
  ["points", "P_GT and the predicted point on the top-down map (the paper's last panel of row 1)", false]];

// The panels a layout spec shows (docs/cli.md, `--layout`: default, all, +NAME,-NAME or
// NAME,NAME), as {name: shown}; a spec the server would refuse throws the reason.
function parseLayout(spec) {
  const names = PANELS.map(([name]) => name);
  const defaults = Object.fromEntries(PANELS.map(([name, , on]) => [name, on]));
  const bad = (why) => new Error(`the address's layout '${spec}': ${why}`);
  if (spec === "" || spec === "default") return defaults;
  if (spec === "all") return Object.fromEntries(names.map((name) => [name, true]));
  const items = spec.split(",").map((item) => item.trim());
  const signed = items.filter((item) => /^[+-]/.test(item)).length;
  if (signed && signed < items.length) throw bad("+/- items and bare names are mixed");
  const shown = signed ? { ...defaults } : Object.fromEntries(names.map((name) => [name, false]));
  const seen = new Set();
  for (const item of items) {
    const name = signed ? item.slice(1) : item;
    if (!names.includes(name)) throw bad(`unknown panel '${name}' (known: ${names.join(", ")})`);
    if (seen.has(name)) throw bad(`panel '${name}' is named twice`);
    seen.add(name);
    shown[name] = !item.startsWith("-");
  }
  if (!Object.values(shown).some(Boolean)) throw bad("it leaves no panel");
  return shown;
}

// `start` is the step to open at; null (an address without one) opens at the start, or at the
// latest step of an episode being recorded.
async function showEpisode(runIndex, id, start = null, scale = 1, layout = "", plannerLayer = true) {
  if (!runs.length) runs = await api("/api/runs");
  const run = runs[runIndex];
  crumbs.replaceChildren(el("a", { href: "#/" }, "runs"), ` / ${run ? run.name : runIndex} / episode ${id}`);
  const e = await api(`/api/runs/${runIndex}/episodes/${id}`);
  let planner = plannerLayer;  // the planner's layer on the maps, where the record has one
  // The frame's panels (?layout=, docs/cli.md): the address's, else the default's; the
  // planner's on request. The address and the requests carry them as changes to the default.
  const shown = parseLayout(layout);
  const layoutSpec = () =>
    PANELS.filter(([name, , on]) => shown[name] !== on).map(([name]) => `${shown[name] ? "+" : "-"}${name}`).join(",");
  const layoutQuery = () => (layoutSpec() ? `layout=${encodeURIComponent(layoutSpec())}` : "");
  const frameUrl = (t, k = 1) => {
    const query = [k > 1 ? `scale=${k}` : "", planner ? "" : "planner=0", layoutQuery()].filter(Boolean).join("&");
    return `/api/runs/${runIndex}/episodes/${id}/frames/${t}.png${query ? `?${query}` : ""}`;
  };
  const mapSvgUrl = (t) => `/api/runs/${runIndex}/episodes/${id}/frames/${t}/map.svg${planner ? "" : "?planner=0"}`;
  const plannerToggle = e.has_planner
    ? el("label", { class: "toggle" }, el("input", { type: "checkbox", id: "planner-layer", ...(planner ? { checked: "" } : {}),
        onchange: (event) => { planner = event.target.checked; state.set(state.t); } }), " planner layer (path, waypoint)")
    : "";
  const panelToggles = el("div", { class: "panel-toggles" }, "panels: ", PANELS.map(([name, title, on]) => {
    const unavailable = name === "occupancy" && !e.has_occupancy;
    const box = el("input", { type: "checkbox", id: `panel-${name}`, ...(shown[name] ? { checked: "" } : {}),
      onchange: (event) => {
        shown[name] = event.target.checked;
        if (!Object.values(shown).some(Boolean)) { shown[name] = true; event.target.checked = true; return; }
        state.set(state.t);
      } });
    // A box the address ticked stays usable, so that it can be unticked.
    if (unavailable && !shown[name]) box.disabled = true;
    return el("label", { class: "toggle", title: unavailable ? "this run's navigator is not the depth planner" : title }, box, ` ${name}`);
  }));
  const mapSvgLink = el("a", { class: "button", id: "export-map-svg", download: `episode-${id}-frame-0-map.svg`, href: mapSvgUrl(0) }, "export map (SVG)");
  // A recording's frame changes as it grows (the path's colour ramp, "step t / N"): its frame
  // count in the address makes the browser fetch it again (the server reads no such parameter).
  const shownFrameUrl = (t) => {
    const u = frameUrl(t, scale);
    return e.in_progress ? `${u}${u.includes("?") ? "&" : "?"}recorded=${e.frames}` : u;
  };
  const img = el("img", { id: "frame", alt: "composed frame", src: shownFrameUrl(0) });
  // The agent's own image panels (a Recorder's debug images), at each step where it has one.
  const panels = (e.panels || []).map((name) => ({ name, img: el("img", { class: "agent-panel", alt: name }) }));
  const panelUrl = (name, t) => `/api/runs/${runIndex}/episodes/${id}/panels/${name}/${String(t).padStart(4, "0")}.png`;
  const counter = el("span", { id: "step" }, "0");
  const scrubber = el("input", { type: "range", min: 0, max: e.frames - 1, value: 0, id: "scrubber" });
  const data = el("dl");
  // The agent's own per-step values (a Recorder's debug scalars), one plot each after ours.
  const scalarNames = [...new Set(e.steps.flatMap((x) => Object.keys(x.scalars || {})))].slice(0, 8);
  const plots = [0, 1, 2, 3, ...scalarNames].map(() => seekablePlot((t) => state.set(t)));
  let exportScale = 2;  // the exported frame's scale, 1x to 4x
  const exportLink = el("a", { class: "button", id: "export", download: `episode-${id}-frame-0-2x.png`, href: frameUrl(0, 2) }, "export frame (PNG)");
  const exportScaleSelect = el("select", { id: "export-scale", onchange: (event) => { exportScale = Number(event.target.value); state.set(state.t); } },
    [1, 2, 3, 4].map((k) => el("option", k === 2 ? { value: k, selected: "" } : { value: k }, `${k}x`)));
  // A clip between two marked steps, encoded on demand.
  const marks = { from: null, to: null };
  const clipLink = el("a", { class: "button", id: "export-clip", style: "display: none" }, "export clip (MP4)");
  const showClip = () => {
    if (marks.from === null || marks.to === null) { clipLink.style.display = "none"; return; }
    const [a, b] = [Math.min(marks.from, marks.to), Math.max(marks.from, marks.to)];
    const query = [`from=${a}`, `to=${b}`, planner ? "" : "planner=0", layoutQuery()].filter(Boolean).join("&");
    clipLink.href = `/api/runs/${runIndex}/episodes/${id}/clip.mp4?${query}`;
    clipLink.download = `episode-${id}-${a}-${b}.mp4`;
    clipLink.textContent = `export clip ${a}-${b} (MP4)`;
    clipLink.style.display = "";
  };
  const markButtons = [
    el("button", { id: "mark-from", onclick: () => { marks.from = state.t; showClip(); } }, "mark start"),
    el("button", { id: "mark-to", onclick: () => { marks.to = state.t; showClip(); } }, "mark end")];
  let collisions = e.steps.map((s, i) => (s.collided ? i : -1)).filter((i) => i >= 0);
  const others = runs.filter((r) => r.index !== runIndex);
  const state = stepper(e.frames, (t) => {
    counter.textContent = String(t);
    scrubber.value = t;
    img.src = shownFrameUrl(t);
    for (const p of panels) {
      p.img.onerror = () => { p.img.style.visibility = "hidden"; };
      p.img.onload = () => { p.img.style.visibility = "visible"; };
      p.img.src = panelUrl(p.name, Math.min(t, e.steps.length - 1));
    }
    history.replaceState(null, "", stepLink(`#/run/${runIndex}/episode/${id}`, t, scale, layoutSpec(), planner));
    exportLink.href = frameUrl(t, exportScale);
    exportLink.download = `episode-${id}-frame-${t}-${exportScale}x.png`;
    mapSvgLink.href = mapSvgUrl(t);
    mapSvgLink.download = `episode-${id}-frame-${t}-map.svg`;
    showClip();
    const s = e.steps[Math.min(t, e.steps.length - 1)];
    data.replaceChildren(
      ...[["step", `${s.t} / ${e.steps.length - 1}${t === e.frames - 1 ? (e.in_progress ? " (latest)" : " (final)") : ""}`], ["action", s.action || "start"],
          ["position", s.position.map((v) => v.toFixed(2)).join(", ")], ["yaw", `${s.yaw_deg.toFixed(1)}°`],
          ["collision", s.collided ? "yes" : "no"], ["to target", s.geodesic_distance === null ? "–" : `${fmt(s.geodesic_distance, 2)} m`],
          ["point error", s.point_error === null ? "–" : `${fmt(s.point_error, 2)} m`], ["map IoU", s.map_iou === null ? "– (no mapper)" : fmt(s.map_iou)],
          ["room", s.room_type || "–"],
          ...scalarNames.map((n) => [n, s.scalars && n in s.scalars ? fmt(s.scalars[n], 3) : "–"])]
        .flatMap(([k, v]) => [el("dt", {}, k), el("dd", {}, v)]));
    plot(plots[0], [{ values: e.steps.map((x) => x.geodesic_distance), colour: "#1f6fd1" }], t, "geodesic distance to the target (m)");
    plot(plots[1], [{ values: e.steps.map((x) => x.point_error), colour: "#1a8f3c" }], t, "point error (m)");
    plot(plots[2], [{ values: e.steps.map((x) => x.map_iou), colour: "#8e44ad" }], t, "map IoU (%)");
    actionStrip(plots[3], e.steps, Math.min(t, e.steps.length - 1));
    scalarNames.forEach((n, k) => plot(plots[4 + k], [{ values: e.steps.map((x) => (x.scalars ? x.scalars[n] : null)), colour: "#b03a2e" }], t, n));
  });
  state.onCollision = () => {
    const next = collisions.find((i) => i > state.t);
    if (next !== undefined) state.set(next);
  };
  scrubber.addEventListener("input", () => state.set(Number(scrubber.value)));
  const m = e.metrics;
  // An episode being recorded: its steps so far, with its state instead of its metrics.
  const recordingText = () => (e.recording.state === "recording" ? `recording, step ${e.recording.t}`
    : `interrupted at step ${e.recording.t}: the run stopped before the episode ended`);
  const outcome = e.in_progress
    ? el("div", { class: `recording-status ${e.recording.state}`, id: "recording-status" }, recordingText())
    : el("div", { class: m.success ? "ok" : "bad" }, `${m.outcome} · SPL ${fmt(m.spl)} · ${m.steps} steps · ${m.collisions} collisions`);
  app.replaceChildren(el("div", { class: "episode" },
    el("div", { class: "frame" }, img,
       el("div", { class: "controls" },
          el("button", { id: "play", onclick: () => state.toggle() }, "play / pause"),
          el("button", { onclick: () => state.set(state.t - 1) }, "◀"), scrubber, el("button", { onclick: () => state.set(state.t + 1) }, "▶"),
          "step ", counter),
       el("div", { class: "keys" }, "← → one step · shift+← → ten · space play · c next collision · s the stop · Home start"),
       panels.length ? el("div", { class: "agent-panels" }, panels.map((p) => el("figure", {}, p.img, el("figcaption", {}, p.name)))) : ""),
    el("div", { class: "side card" },
       el("h2", {}, `episode ${e.episode_id}`),
       el("div", {}, `${e.scene_id} · target ${e.target_room_type} · l ${fmt(e.geodesic_distance, 2)} m`),
       outcome, data, ...plots,
       el("div", {}, e.has_video ? el("a", { class: "button", href: `/api/runs/${runIndex}/episodes/${id}/video.mp4`, download: `episode-${id}.mp4` }, "download video") : "",
          exportLink, exportScaleSelect, mapSvgLink, copyLinkButton(), plannerToggle),
       panelToggles,
       el("div", {}, ...markButtons, clipLink),
       others.length ? el("div", {}, "compare with: ", others.map((r) => el("a", { class: "button", href: `#/compare/${runIndex}/${r.index}/${id}` }, r.name))) : "")));
  state.set(start === null ? (e.in_progress ? e.frames - 1 : 0) : Math.min(Math.max(0, start), e.frames - 1));
  // While it is recorded the page follows it (every 2 s): a user at the latest step stays at
  // the latest, another keeps its step; once it has ended (or stopped) the page is drawn again.
  let disposed = false;
  const poll = e.in_progress && e.recording.state === "recording" ? setInterval(async () => {
    let next;
    try {
      next = await api(`/api/runs/${runIndex}/episodes/${id}`);
    } catch (error) {
      if (!disposed) outcome.textContent = `${recordingText()} (${error.message})`;
      return;
    }
    if (disposed) return;
    const following = state.t >= e.frames - 1;
    const scalarsOf = (x) => [...new Set(x.steps.flatMap((s) => Object.keys(s.scalars || {})))].slice(0, 8).join(",");
    if (!next.in_progress || next.recording.state !== "recording" || scalarsOf(next) !== scalarNames.join(",") ||
        JSON.stringify(next.panels) !== JSON.stringify(e.panels)) {
      history.replaceState(null, "", stepLink(`#/run/${runIndex}/episode/${id}`, following ? next.frames - 1 : state.t, scale, layoutSpec(), planner));
      route();
      return;
    }
    if (next.frames === e.frames) return;
    Object.assign(e, next);
    collisions = e.steps.map((s, i) => (s.collided ? i : -1)).filter((i) => i >= 0);
    state.frames = e.frames;
    scrubber.max = e.frames - 1;
    outcome.textContent = recordingText();
    state.set(following ? e.frames - 1 : state.t);
  }, 2000) : null;
  cleanup = () => { disposed = true; state.dispose(); if (poll) clearInterval(poll); };
}

// Whether two runs' records of one episode id are the same episode: house, start, target.
function sameEpisode(ea, eb) {
  const [p, q] = [ea.steps[0].position, eb.steps[0].position];
  const problems = [];
  if (ea.scene_id !== eb.scene_id) problems.push(`house ${ea.scene_id} against ${eb.scene_id}`);
  if (ea.target_room_type !== eb.target_room_type) problems.push(`target ${ea.target_room_type} against ${eb.target_room_type}`);
  if (p.some((v, k) => Math.abs(v - q[k]) > 1e-3) || Math.abs(ea.steps[0].yaw_deg - eb.steps[0].yaw_deg) > 0.1)
    problems.push(`start (${p.map((v) => v.toFixed(2)).join(", ")}) against (${q.map((v) => v.toFixed(2)).join(", ")})`);
  return problems;
}

async function showCompare(a, b, id, start = 0) {
  if (!runs.length) runs = await api("/api/runs");
  crumbs.replaceChildren(el("a", { href: "#/" }, "runs"), ` / compare ${runs[a].name} and ${runs[b].name} / episode ${id}`);
  const [ea, eb] = await Promise.all([api(`/api/runs/${a}/episodes/${id}`), api(`/api/runs/${b}/episodes/${id}`)]);
  const problems = sameEpisode(ea, eb);
  if (problems.length) {
    app.replaceChildren(el("div", { class: "card bad", id: "compare-refused" },
      `${runs[a].name} and ${runs[b].name} do not hold the same episode ${id}: ${problems.join("; ")}. ` +
      "Compare runs of one episodes file."));
    return;
  }
  const frames = Math.max(ea.frames, eb.frames);
  const colours = ["#1f77b4", "#d62728"];  // the trajectories figure's and the overlay's
  const panes = [[a, ea], [b, eb]].map(([r, e]) => ({ r, e, img: el("img", { alt: runs[r].name }) }));
  // Both runs on one map: A's frame with B's path, point and agent overlaid.
  const overlay = el("img", { id: "overlay", alt: `${runs[a].name} with ${runs[b].name} overlaid` });
  const counter = el("span", { id: "step" }, "0");
  const scrubber = el("input", { type: "range", min: 0, max: frames - 1, value: 0 });
  const plots = [0, 1, 2].map(() => seekablePlot((t) => state.set(t)));
  const both = (field) => panes.map((p, k) => ({ values: p.e.steps.map((x) => x[field]), colour: colours[k], name: runs[p.r].name }));
  const state = stepper(frames, (t) => {
    counter.textContent = String(t);
    scrubber.value = t;
    for (const p of panes) p.img.src = `/api/runs/${p.r}/episodes/${id}/frames/${Math.min(t, p.e.frames - 1)}.png`;
    overlay.src = `/api/runs/${a}/episodes/${id}/frames/${Math.min(t, ea.frames - 1)}.png?with=${b}`;
    history.replaceState(null, "", stepLink(`#/compare/${a}/${b}/${id}`, t, 1));
    plot(plots[0], both("geodesic_distance"), t, "geodesic distance to the target (m)");
    plot(plots[1], both("point_error"), t, "point error (m)");
    plot(plots[2], both("map_iou"), t, "map IoU (%)");
  });
  scrubber.addEventListener("input", () => state.set(Number(scrubber.value)));
  app.replaceChildren(
    el("div", { class: "controls" }, el("button", { onclick: () => state.toggle() }, "play / pause"), scrubber, "step ", counter, copyLinkButton()),
    el("div", { class: "compare" }, panes.map((p, k) => el("div", { class: "frame" },
      el("h2", { style: `color: ${colours[k]}` }, `${runs[p.r].name}: ` +
        (p.e.metrics ? `${p.e.metrics.outcome}, SPL ${fmt(p.e.metrics.spl)}` : `being recorded, at step ${p.e.recording.t}`)), p.img))),
    el("div", { class: "card compare-plots" }, ...plots),
    el("div", { class: "frame card" }, el("h2", {}, "both on one map: ",
      el("span", { style: `color: ${colours[0]}` }, runs[a].name), " and ",
      el("span", { style: `color: ${colours[1]}` }, runs[b].name)), overlay));
  state.set(Math.min(Math.max(0, start), frames - 1));
  cleanup = () => state.dispose();
}

// Two runs episode by episode: SPL and outcome side by side, the episodes where they differ
// first (where did one agent help, where did it hurt?).
async function showCompareRuns(a, b) {
  if (!runs.length) runs = await api("/api/runs");
  crumbs.replaceChildren(el("a", { href: "#/" }, "runs"), ` / ${runs[a].name} against ${runs[b].name}`);
  const [ra, rb] = await Promise.all([api(`/api/runs/${a}/episodes`), api(`/api/runs/${b}/episodes`)]);
  const other = new Map(rb.map((e) => [e.episode_id, e]));
  const rows = ra.filter((e) => other.has(e.episode_id)).map((e) => ({ a: e, b: other.get(e.episode_id) }));
  const differ = (r) => (r.a.outcome !== r.b.outcome ? 1 : 0) + Math.abs(r.a.spl - r.b.spl);
  rows.sort((x, y) => differ(y) - differ(x) || (Number(x.a.episode_id) || 0) - (Number(y.a.episode_id) || 0));
  const better = rows.filter((r) => r.b.spl > r.a.spl + 1e-9).length, worse = rows.filter((r) => r.b.spl < r.a.spl - 1e-9).length;
  const head = el("tr", {}, ["episode", "house", "target", `SPL ${runs[a].name}`, `outcome ${runs[a].name}`,
                              `SPL ${runs[b].name}`, `outcome ${runs[b].name}`, "ΔSPL"].map((h) => el("th", {}, h)));
  const body = rows.slice(0, ROW_LIMIT).map((r) => {
    const d = r.b.spl - r.a.spl;
    return el("tr", { class: "row compare-row", onclick: () => { location.hash = `#/compare/${a}/${b}/${r.a.episode_id}`; } },
      el("td", {}, r.a.episode_id), el("td", {}, r.a.scene_id), el("td", {}, r.a.target_room_type),
      el("td", {}, fmt(r.a.spl)), el("td", { class: r.a.success ? "ok" : "bad" }, r.a.outcome),
      el("td", {}, fmt(r.b.spl)), el("td", { class: r.b.success ? "ok" : "bad" }, r.b.outcome),
      el("td", { class: d > 1e-9 ? "ok" : d < -1e-9 ? "bad" : "" }, (d > 0 ? "+" : "") + fmt(d)));
  });
  app.replaceChildren(el("section", { class: "card" },
    el("h2", {}, `${runs[b].name} against ${runs[a].name}`),
    el("div", { class: "muted" }, `${rows.length} episodes in both; ${runs[b].name} better in ${better}, worse in ${worse}, ` +
       `equal in ${rows.length - better - worse}; the episodes where they differ most first`),
    el("table", {}, head, ...body)));
}

async function route() {
  cleanup();
  cleanup = () => {};
  const parts = location.hash.replace(/^#\/?/, "").split("/").filter(Boolean);
  try {
    // #/run/R/episode/E[/step/T[/scale/S][/layout/SPEC][/planner/0]], #/compare/A/B/E[/step/T],
    // #/compare-runs/A/B
    const word = (name, from) => { const k = parts.indexOf(name, from); return k > 0 && k + 1 < parts.length ? parts[k + 1] : ""; };
    const after = (name, from) => Number(word(name, from)) || 0;
    if (parts[0] === "run" && parts[2] === "episode")
      await showEpisode(Number(parts[1]), parts[3], word("step", 4) ? after("step", 4) : null, Math.min(4, Math.max(1, after("scale", 4))), decodeURIComponent(word("layout", 4)),
        word("planner", 4) !== "0");
    else if (parts[0] === "compare") await showCompare(Number(parts[1]), Number(parts[2]), parts[3], after("step", 4));
    else if (parts[0] === "compare-runs") await showCompareRuns(Number(parts[1]), Number(parts[2]));
    else if (parts[0] === "live") {
      runs = [];  // a session adds a run: the other pages read the list again
      await showLive({ el, api, fmt, app, crumbs, setCleanup: (f) => { cleanup = f; } }, parts[1]);
    }
    else await showRuns();
  } catch (error) {
    app.replaceChildren(el("div", { class: "card bad" }, `error: ${error.message}`));
  }
}

window.addEventListener("hashchange", route);
route();
