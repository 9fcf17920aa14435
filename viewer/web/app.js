// The unscene viewer: a runs page (summaries, failure categories, a sortable and filterable
// episode table), an episode page (frame by frame, with the step's data and plots) and a
// compare page (two runs on one episode with one step cursor). Plain ES modules, no build
// step, nothing fetched from outside this server.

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
  for (const run of runs) cards.push(await runCard(run));
  app.replaceChildren(...cards);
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
    const numeric = key === "episode_id" ? (e) => Number(e.episode_id) || 0 : (e) => e[key];
    rows.sort((a, b) => {
      const x = numeric(a), y = numeric(b);
      return (x < y ? -1 : x > y ? 1 : 0) * (state.descending ? -1 : 1);
    });
    const columns = [["episode_id", "episode"], ["scene_id", "house"], ["target_room_type", "target"], ["success", "success"],
                     ["spl", "SPL"], ["geodesic_distance", "l (m)"], ["steps", "steps"], ["collisions", "collisions"], ["outcome", "outcome"]];
    const head = el("tr", {}, columns.map(([k, label]) =>
      el("th", { onclick: () => { state.descending = state.sort === k ? !state.descending : false; state.sort = k; redraw(); } },
         label + (state.sort === k ? (state.descending ? " ▼" : " ▲") : ""))));
    const body = rows.slice(0, ROW_LIMIT).map((e) =>
      el("tr", { class: "row episode-row", onclick: () => { location.hash = `#/run/${run.index}/episode/${e.episode_id}`; } },
         el("td", {}, e.episode_id), el("td", {}, e.scene_id), el("td", {}, e.target_room_type),
         el("td", { class: e.success ? "ok" : "bad" }, e.success ? "yes" : "no"), el("td", {}, fmt(e.spl)),
         el("td", {}, fmt(e.geodesic_distance, 2)), el("td", {}, e.steps), el("td", {}, e.collisions), el("td", {}, e.outcome)));
    tableHolder.replaceChildren(
      el("div", { class: "muted" }, `showing ${Math.min(rows.length, ROW_LIMIT)} of ${rows.length} matching episodes (${episodes.length} in all)`),
      el("table", {}, head, ...body));
  }
  redraw();
  const perType = el("table", {}, el("tr", {}, el("th", {}, "target"), el("th", {}, "episodes"), el("th", {}, "success"), el("th", {}, "SPL")),
    TYPES.map((t) => el("tr", {}, el("td", {}, t), el("td", {}, s.perType[t].n), el("td", {}, fmt(s.perType[t].success)), el("td", {}, fmt(s.perType[t].spl)))));
  return el("section", { class: "card run" },
    el("h2", {}, `${run.name}`, el("span", { class: "muted" }, `  ${run.agent}${run.status === "complete" ? "" : " (running: reload for new episodes)"}`)),
    el("div", { class: "stats" },
       el("div", { class: "stat" }, el("b", {}, s.n), "episodes"),
       el("div", { class: "stat" }, el("b", {}, fmt(s.success)), "success"),
       el("div", { class: "stat" }, el("b", {}, fmt(s.spl)), "SPL")),
    el("div", { class: "stats" }, perType),
    el("div", { class: "outcomes" }, "failure categories: ", outcomeButtons),
    el("div", { class: "filters" }, successButtons, target, scene),
    tableHolder);
}

// ---------------------------------------------------------------------------------------
// Episode and compare pages.

function plot(canvas, values, cursor, label, colour) {
  const ratio = window.devicePixelRatio || 1;
  canvas.width = canvas.clientWidth * ratio;
  canvas.height = canvas.clientHeight * ratio;
  const g = canvas.getContext("2d");
  g.scale(ratio, ratio);
  const w = canvas.clientWidth, h = canvas.clientHeight;
  g.clearRect(0, 0, w, h);
  const finite = values.filter((v) => v !== null && v !== undefined && Number.isFinite(v));
  g.fillStyle = "#6b6b70";
  g.font = "11px sans-serif";
  if (!finite.length) { g.fillText(`${label}: none`, 6, 14); return; }
  // From 0 for the non-negative series (distances, IoU); an agent's own scalars may go below.
  const top = Math.max(...finite, 1e-6), bottom = Math.min(0, ...finite);
  const span = Math.max(top - bottom, 1e-6);
  g.strokeStyle = colour;
  g.beginPath();
  let drawing = false;
  values.forEach((v, i) => {
    if (v === null || v === undefined) { drawing = false; return; }
    const x = (i / Math.max(values.length - 1, 1)) * (w - 8) + 4, y = h - 4 - ((v - bottom) / span) * (h - 18);
    drawing ? g.lineTo(x, y) : g.moveTo(x, y);
    drawing = true;
  });
  g.stroke();
  const cx = (cursor / Math.max(values.length - 1, 1)) * (w - 8) + 4;
  g.strokeStyle = "#d46a00";
  g.beginPath(); g.moveTo(cx, 0); g.lineTo(cx, h); g.stroke();
  g.fillText(`${label} (${bottom < 0 ? `min ${bottom.toFixed(2)}, ` : ""}max ${top.toFixed(2)})`, 6, 12);
}

function stepper(frames, onChange) {
  const state = { t: 0, playing: null };
  const set = (t) => { state.t = Math.max(0, Math.min(frames - 1, t)); onChange(state.t); };
  const keys = (event) => {
    if (event.target.tagName === "INPUT" && event.target.type !== "range") return;
    const step = event.shiftKey ? 10 : 1;
    if (event.key === "ArrowRight") { set(state.t + step); event.preventDefault(); }
    else if (event.key === "ArrowLeft") { set(state.t - step); event.preventDefault(); }
    else if (event.key === " ") { toggle(); event.preventDefault(); }
    else if (event.key === "Home") set(0);
    else if (event.key === "End" || event.key === "s") set(frames - 1);
    else if (event.key === "c" && state.onCollision) state.onCollision();
  };
  const toggle = () => {
    if (state.playing) { clearInterval(state.playing); state.playing = null; return; }
    state.playing = setInterval(() => { if (state.t >= frames - 1) toggle(); else set(state.t + 1); }, 100);
  };
  document.addEventListener("keydown", keys);
  state.set = set;
  state.toggle = toggle;
  state.dispose = () => { document.removeEventListener("keydown", keys); if (state.playing) clearInterval(state.playing); };
  return state;
}

async function showEpisode(runIndex, id) {
  if (!runs.length) runs = await api("/api/runs");
  const run = runs[runIndex];
  crumbs.replaceChildren(el("a", { href: "#/" }, "runs"), ` / ${run ? run.name : runIndex} / episode ${id}`);
  const e = await api(`/api/runs/${runIndex}/episodes/${id}`);
  const frameUrl = (t, scale = 1) => `/api/runs/${runIndex}/episodes/${id}/frames/${t}.png${scale > 1 ? `?scale=${scale}` : ""}`;
  const img = el("img", { id: "frame", alt: "composed frame", src: frameUrl(0) });
  const counter = el("span", { id: "step" }, "0");
  const scrubber = el("input", { type: "range", min: 0, max: e.frames - 1, value: 0, id: "scrubber" });
  const data = el("dl");
  // The agent's own per-step values (a Recorder's debug scalars), one plot each after ours.
  const scalarNames = [...new Set(e.steps.flatMap((x) => Object.keys(x.scalars || {})))].slice(0, 8);
  const plots = [0, 1, 2, ...scalarNames].map(() => el("canvas", { class: "plot" }));
  const exportLink = el("a", { class: "button", id: "export", download: `episode-${id}-frame-0-2x.png`, href: frameUrl(0, 2) }, "export frame (2x PNG)");
  const collisions = e.steps.map((s, i) => (s.collided ? i : -1)).filter((i) => i >= 0);
  const others = runs.filter((r) => r.index !== runIndex);
  const state = stepper(e.frames, (t) => {
    counter.textContent = String(t);
    scrubber.value = t;
    img.src = frameUrl(t);
    exportLink.href = frameUrl(t, 2);
    exportLink.download = `episode-${id}-frame-${t}-2x.png`;
    const s = e.steps[Math.min(t, e.steps.length - 1)];
    data.replaceChildren(
      ...[["step", `${s.t} / ${e.steps.length - 1}${t === e.frames - 1 ? " (final)" : ""}`], ["action", s.action || "start"],
          ["position", s.position.map((v) => v.toFixed(2)).join(", ")], ["yaw", `${s.yaw_deg.toFixed(1)}°`],
          ["collision", s.collided ? "yes" : "no"], ["to target", s.geodesic_distance === null ? "–" : `${fmt(s.geodesic_distance, 2)} m`],
          ["point error", s.point_error === null ? "–" : `${fmt(s.point_error, 2)} m`], ["map IoU", s.map_iou === null ? "– (no mapper)" : fmt(s.map_iou)],
          ["room", s.room_type || "–"],
          ...scalarNames.map((n) => [n, s.scalars && n in s.scalars ? fmt(s.scalars[n], 3) : "–"])]
        .flatMap(([k, v]) => [el("dt", {}, k), el("dd", {}, v)]));
    plot(plots[0], e.steps.map((x) => x.geodesic_distance), t, "geodesic distance (m)", "#1f6fd1");
    plot(plots[1], e.steps.map((x) => x.point_error), t, "point error (m)", "#1a8f3c");
    plot(plots[2], e.steps.map((x) => x.map_iou), t, "map IoU", "#8e44ad");
    scalarNames.forEach((n, k) => plot(plots[3 + k], e.steps.map((x) => (x.scalars ? x.scalars[n] : null)), t, n, "#b03a2e"));
  });
  state.onCollision = () => {
    const next = collisions.find((i) => i > state.t);
    if (next !== undefined) state.set(next);
  };
  scrubber.addEventListener("input", () => state.set(Number(scrubber.value)));
  const m = e.metrics;
  app.replaceChildren(el("div", { class: "episode" },
    el("div", { class: "frame" }, img,
       el("div", { class: "controls" },
          el("button", { id: "play", onclick: () => state.toggle() }, "play / pause"),
          el("button", { onclick: () => state.set(state.t - 1) }, "◀"), scrubber, el("button", { onclick: () => state.set(state.t + 1) }, "▶"),
          "step ", counter),
       el("div", { class: "keys" }, "← → one step · shift+← → ten · space play · c next collision · s the stop · Home start")),
    el("div", { class: "side card" },
       el("h2", {}, `episode ${e.episode_id}`),
       el("div", {}, `${e.scene_id} · target ${e.target_room_type} · l ${fmt(e.geodesic_distance, 2)} m`),
       el("div", { class: m.success ? "ok" : "bad" }, `${m.outcome} · SPL ${fmt(m.spl)} · ${m.steps} steps · ${m.collisions} collisions`),
       data, ...plots,
       el("div", {}, e.has_video ? el("a", { class: "button", href: `/api/runs/${runIndex}/episodes/${id}/video.mp4`, download: `episode-${id}.mp4` }, "download video") : "",
          exportLink),
       others.length ? el("div", {}, "compare with: ", others.map((r) => el("a", { class: "button", href: `#/compare/${runIndex}/${r.index}/${id}` }, r.name))) : "")));
  state.set(0);
  cleanup = () => state.dispose();
}

async function showCompare(a, b, id) {
  if (!runs.length) runs = await api("/api/runs");
  crumbs.replaceChildren(el("a", { href: "#/" }, "runs"), ` / compare ${runs[a].name} and ${runs[b].name} / episode ${id}`);
  const [ea, eb] = await Promise.all([api(`/api/runs/${a}/episodes/${id}`), api(`/api/runs/${b}/episodes/${id}`)]);
  const frames = Math.max(ea.frames, eb.frames);
  const panes = [[a, ea], [b, eb]].map(([r, e]) => ({ r, e, img: el("img", { alt: runs[r].name }) }));
  const counter = el("span", { id: "step" }, "0");
  const scrubber = el("input", { type: "range", min: 0, max: frames - 1, value: 0 });
  const state = stepper(frames, (t) => {
    counter.textContent = String(t);
    scrubber.value = t;
    for (const p of panes) p.img.src = `/api/runs/${p.r}/episodes/${id}/frames/${Math.min(t, p.e.frames - 1)}.png`;
  });
  scrubber.addEventListener("input", () => state.set(Number(scrubber.value)));
  app.replaceChildren(
    el("div", { class: "controls" }, el("button", { onclick: () => state.toggle() }, "play / pause"), scrubber, "step ", counter),
    el("div", { class: "compare" }, panes.map((p) => el("div", { class: "frame" },
      el("h2", {}, `${runs[p.r].name}: ${p.e.metrics.outcome}, SPL ${fmt(p.e.metrics.spl)}`), p.img))));
  state.set(0);
  cleanup = () => state.dispose();
}

async function route() {
  cleanup();
  cleanup = () => {};
  const parts = location.hash.replace(/^#\/?/, "").split("/").filter(Boolean);
  try {
    if (parts[0] === "run" && parts[2] === "episode") await showEpisode(Number(parts[1]), parts[3]);
    else if (parts[0] === "compare") await showCompare(Number(parts[1]), Number(parts[2]), parts[3]);
    else await showRuns();
  } catch (error) {
    app.replaceChildren(el("div", { class: "card bad" }, `error: ${error.message}`));
  }
}

window.addEventListener("hashchange", route);
route();
