// The live page (`unscene view --live`): pick an episode and an agent (or make an episode: a
// house, a click on its map for the start, a drag for the heading, a target type), then step the agent
// one action at a time, run and pause it, take over with the keyboard (w forward, a left,
// d right, x STOP) and hand control back, or swap one component of its stack mid-episode
// and see where the paths fork; or fork: a second session from this step with the component
// changed, the two continuations compared on one map once both have ended. Every step is a request to /api/live/ (POST, the header
// X-Unscene: live); each answer names the step it leaves the session at, and a step is sent
// with the step this page last saw (?expect=), so that a second page on the same session is
// told rather than overtaken. The session is recorded as a run, which the runs page lists.

// `ui`: the app's helpers { el, api, fmt, app, crumbs, setCleanup }.
export async function showLive(ui, session) {
  if (session) await showSession(ui, session);
  else await showPicker(ui);
}

async function post(path) {
  const response = await fetch(path, { method: "POST", headers: { "X-Unscene": "live" } });
  const body = await response.json();
  if (!response.ok) {
    const error = new Error(body.error || response.statusText);
    error.status = response.status;
    throw error;
  }
  return body;
}

async function showPicker(ui) {
  const { el, api, fmt, app, crumbs } = ui;
  crumbs.replaceChildren(el("a", { href: "#/" }, "runs"), " / live");
  let catalogue;
  try {
    catalogue = await api("/api/live");
  } catch (error) {
    app.replaceChildren(el("div", { class: "card bad" }, `${error.message}`));
    return;
  }
  const sessions = await api("/api/live/sessions");
  const episode = el("select", { id: "live-episode" }, catalogue.episodes.map((e) =>
    el("option", { value: e.episode_id }, `${e.episode_id} · ${e.scene_id} · ${e.target_room_type} · l ${fmt(e.geodesic_distance, 1)} m`)));
  const agent = el("select", { id: "live-agent" }, catalogue.agents.map((a) => el("option", { value: a.preset, title: a.label }, a.preset)));
  const nav = el("select", { id: "live-nav" }, ["planner", "oracle"].map((n) =>
    el("option", n === catalogue.nav ? { value: n, selected: "" } : { value: n }, n)));
  const message = el("div", { class: "bad", id: "live-error" });
  const start = el("button", { id: "live-start", onclick: async () => {
    start.disabled = true;
    message.textContent = "starting…";
    try {
      const s = await post(`/api/live/sessions?episode=${encodeURIComponent(episode.value)}&agent=${encodeURIComponent(agent.value)}&nav=${nav.value}`);
      location.hash = `#/live/${s.session}`;
    } catch (error) {
      message.textContent = error.message;
      start.disabled = false;
    }
  } }, "start");
  app.replaceChildren(
    el("section", { class: "card" },
      el("h2", {}, "Live episode"),
      el("div", { class: "muted" }, `Each session is recorded as a run in ${catalogue.out}; at most ${catalogue.max_sessions} at once, ` +
         `closed after ${catalogue.idle_timeout_s} s without a request.`),
      el("div", { class: "filters" }, "episode ", episode, " agent ", agent, " navigator ", nav, start),
      message),
    clickPicker(ui, catalogue, agent, nav),
    sessions.length ? el("section", { class: "card" }, el("h2", {}, "Open sessions"),
      sessions.map((s) => el("div", {}, el("a", { class: "button live-session", href: `#/live/${s.session}` }, s.session),
        ` episode ${s.episode_id}, step ${s.t}, idle ${Math.round(s.idle_s)} s`))) : "");
}

// An episode made by a click: a house of --houses, its map (one pixel a cell, scaled), a click
// for the start (a drag from it for the heading) and a target type the house has. The server
// checks the episode (start on the navmesh, target reachable, ...) and says which rule fails.
function clickPicker(ui, catalogue, agent, nav) {
  const { el, api } = ui;
  const house = el("select", { id: "live-house" }, catalogue.houses.map((h) => el("option", { value: h }, h)));
  const target = el("select", { id: "live-target" });
  const canvas = el("canvas", { id: "live-map", class: "live-map" });
  const where = el("span", { id: "live-pose", class: "muted" }, "click the map for the start, drag for the heading");
  const message = el("div", { class: "bad", id: "live-click-error" });
  const go = el("button", { id: "live-start-click", disabled: "" }, "start here");
  const map = new Image();
  let info = null;
  let k = 1;  // canvas pixels per cell
  const pose = { x: null, z: null, yaw: 0, dragging: false };
  const world = (event) => {
    const box = canvas.getBoundingClientRect();
    const u = (event.clientX - box.left) * (canvas.width / box.width) / k;
    const v = (event.clientY - box.top) * (canvas.height / box.height) / k;
    return [info.grid.origin_x + u * info.grid.metres_per_cell, info.grid.origin_z + v * info.grid.metres_per_cell];
  };
  const pixel = (x, z) => [(x - info.grid.origin_x) / info.grid.metres_per_cell * k, (z - info.grid.origin_z) / info.grid.metres_per_cell * k];
  function draw() {
    const g = canvas.getContext("2d");
    g.imageSmoothingEnabled = false;
    g.drawImage(map, 0, 0, canvas.width, canvas.height);
    if (pose.x === null) return;
    // The frame's markers: the start as a blue square, the heading as the agent's orange arrow.
    const [px, py] = pixel(pose.x, pose.z);
    const [dx, dy] = [-Math.sin(pose.yaw), -Math.cos(pose.yaw)];
    g.strokeStyle = "rgb(255,140,0)";
    g.lineWidth = 3;
    g.beginPath(); g.moveTo(px, py); g.lineTo(px + 24 * dx, py + 24 * dy); g.stroke();
    g.fillStyle = "rgb(255,140,0)";
    g.beginPath();
    g.moveTo(px + 32 * dx, py + 32 * dy);
    g.lineTo(px + 20 * dx - 7 * dy, py + 20 * dy + 7 * dx);
    g.lineTo(px + 20 * dx + 7 * dy, py + 20 * dy - 7 * dx);
    g.fill();
    g.fillStyle = "rgb(0,0,200)";
    g.fillRect(px - 5, py - 5, 10, 10);
    const degrees = ((pose.yaw * 180 / Math.PI) % 360 + 360) % 360;
    where.textContent = `start (${pose.x.toFixed(2)}, ${pose.z.toFixed(2)}), heading ${degrees.toFixed(0)}°`;
  }
  canvas.addEventListener("mousedown", (event) => {
    if (!info) return;
    [pose.x, pose.z] = world(event);
    pose.yaw = 0;  // a click alone faces up the map (-z); a drag turns it
    pose.dragging = true;
    go.disabled = false;
    message.textContent = "";
    draw();
  });
  canvas.addEventListener("mousemove", (event) => {
    if (!pose.dragging) return;
    const [x, z] = world(event);
    // The agent faces -z at yaw 0 and turns left (towards -x) as yaw grows.
    if (Math.hypot(x - pose.x, z - pose.z) > 0.1) pose.yaw = Math.atan2(-(x - pose.x), -(z - pose.z));
    draw();
  });
  for (const name of ["mouseup", "mouseleave"]) canvas.addEventListener(name, () => { pose.dragging = false; });
  async function load() {
    message.textContent = "";
    go.disabled = true;
    pose.x = pose.z = null;
    info = await api(`/api/live/houses/${encodeURIComponent(house.value)}`);
    target.replaceChildren(...info.targets.map((t) => el("option", { value: t }, t)));
    k = Math.max(1, Math.min(4, Math.floor(640 / info.grid.cols)));
    canvas.width = info.grid.cols * k;
    canvas.height = info.grid.rows * k;
    map.onload = draw;
    map.src = `/api/live/houses/${encodeURIComponent(house.value)}/map.png`;
  }
  house.addEventListener("change", () => load().catch((error) => { message.textContent = error.message; }));
  go.addEventListener("click", async () => {
    go.disabled = true;
    message.textContent = "starting…";
    const yawDeg = pose.yaw * 180 / Math.PI;
    const query = [`house=${encodeURIComponent(house.value)}`, `x=${pose.x.toFixed(3)}`, `z=${pose.z.toFixed(3)}`,
      `yaw_deg=${yawDeg.toFixed(2)}`, `target=${target.value}`, `agent=${encodeURIComponent(agent.value)}`, `nav=${nav.value}`].join("&");
    try {
      const s = await post(`/api/live/sessions?${query}`);
      location.hash = `#/live/${s.session}`;
    } catch (error) {
      message.textContent = error.message;
      go.disabled = false;
    }
  });
  if (catalogue.houses.length) load().catch((error) => { message.textContent = error.message; });
  return el("section", { class: "card" },
    el("h2", {}, "Or make an episode"),
    el("div", { class: "filters" }, "house ", house, " target ", target, go, " ", where),
    el("div", {}, canvas),
    message);
}

const KEYS = { w: "forward", a: "left", d: "right", x: "stop" };

async function showSession(ui, id) {
  const { el, api, fmt, app, crumbs, setCleanup } = ui;
  const base = `/api/live/sessions/${id}`;
  let state = await api(base);
  crumbs.replaceChildren(el("a", { href: "#/" }, "runs"), " / ", el("a", { href: "#/live" }, "live"), ` / ${id}`);
  const img = el("img", { id: "live-frame", alt: "the live frame" });
  const counter = el("span", { id: "live-step" }, "0");
  const mode = el("span", { id: "live-mode", class: "live-mode" });
  const message = el("div", { id: "live-message", class: "bad" });
  const data = el("dl");
  const stackLine = el("div", { id: "live-stack" });
  const components = el("div", { class: "live-components" });
  const events = el("ol", { id: "live-events", class: "live-events" });
  const forkLinks = el("div", { id: "live-forks" });
  const outcome = el("div", { id: "live-outcome" });
  const record = el("div", {});
  let disposed = false;  // the page was left
  let running = false;   // the agent stepping itself, one request after the other
  let driving = false;   // the keyboard has taken over
  const queue = [];      // actions asked for while a request is out
  let busy = false;
  const runButton = el("button", { id: "live-run", onclick: () => setRunning(!running) }, "run");
  const latest = (s) => (s.done ? s.t + 1 : s.t);

  function setRunning(on) {
    running = on && !state.done;
    if (running) driving = false;
    runButton.textContent = running ? "pause" : "run";
    if (running) pump();
    showMode();
  }
  function showMode() {
    mode.textContent = state.done ? "episode ended" : running ? "the agent drives (running)" : driving ? "you drive (w a d x); n or run hands back" : "the agent drives (step by step)";
  }
  function show(s) {
    state = s;
    counter.textContent = String(s.t);
    img.src = `${base}/frames/${latest(s)}.png`;
    stackLine.textContent = `${s.stack.preset}, nav ${s.stack.nav}`;
    components.replaceChildren(...(s.components.length ? s.components.map((c) => {
      const select = el("select", { id: `live-swap-${c.name}` }, c.options.map((o) => el("option", o === c.value ? { value: o, selected: "" } : { value: o }, o)));
      const button = el("button", { id: `live-swap-${c.name}-go`, title: "this session goes on with the component changed", onclick: () => swap(c.name, select.value) }, "swap");
      const forkButton = el("button", { id: `live-fork-${c.name}-go`, title: "a second session from this step with the component changed; this one stays as it is",
        onclick: () => fork(c.name, select.value) }, "fork");
      if (s.done) { select.disabled = true; button.disabled = true; forkButton.disabled = true; }
      return el("div", { class: "live-component" }, el("b", {}, c.name), select, button, forkButton);
    }) : [el("span", { class: "muted" }, "this preset has no component to swap")]));
    events.replaceChildren(...s.events.map((e) => el("li", {}, `step ${e.t}: ${e.text}`)));
    // The sessions forked from this one, and the one it forked from: the two paths on one map
    // (the compare page) once both episodes have ended.
    const compare = (a, b) => (a === null || b === null ? "" : el("a", { class: "button live-compare", href: `#/compare/${a}/${b}/${s.episode_id}` }, "compare"));
    forkLinks.replaceChildren(
      ...(s.forked_from ? [el("div", {}, `forked from `, el("a", { href: `#/live/${s.forked_from.session}` }, s.forked_from.session),
        ` at step ${s.forked_from.t} `, compare(s.forked_from.run, s.run))] : []),
      ...s.forks.map((f) => el("div", {}, "forked into ", el("a", { href: `#/live/${f.session}` }, f.session), ` at step ${f.t} `, compare(s.run, f.run))),
      s.forked_from || s.forks.length ? el("div", { class: "muted" }, "compare shows both paths on one map once both episodes have ended") : "");
    data.replaceChildren(...[
      ["episode", `${s.episode_id} · ${s.scene_id}`], ["target", s.target_room_type], ["l", `${fmt(s.geodesic_distance, 2)} m`],
      ["step", `${s.t}${s.done ? " (ended)" : ""}`], ["last action", s.last ? `${s.last.action} (${s.last.by})${s.last.collided ? ", collided" : ""}` : "–"],
      ["agent proposes", s.proposed || "–"], ["to target", s.distance_to_target === null ? "–" : `${fmt(s.distance_to_target, 2)} m`],
      ["position", s.position.map((v) => v.toFixed(2)).join(", ")], ["yaw", `${s.yaw_deg.toFixed(1)}°`],
    ].flatMap(([k, v]) => [el("dt", {}, k), el("dd", {}, v)]));
    outcome.className = s.metrics ? (s.metrics.success ? "ok" : "bad") : "";
    outcome.textContent = s.metrics ? `${s.metrics.outcome} · SPL ${fmt(s.metrics.spl)} · ${s.metrics.steps} steps` : "";
    record.replaceChildren(s.run === null ? "" : el("a", { class: "button", id: "live-record", href: s.done
        ? `#/run/${s.run}/episode/${s.episode_id}/step/${s.t}` : "#/" }, s.done ? "open the record" : "runs (this session's among them)"),
      s.done ? nextEpisode() : "", el("button", { id: "live-close", onclick: close }, "close session"));
    if (s.done) setRunning(false);
    showMode();
  }
  function nextEpisode() {
    const select = el("select", { id: "live-next-episode" });
    api("/api/live").then((c) => select.replaceChildren(...c.episodes.filter((e) => e.episode_id !== state.episode_id)
      .map((e) => el("option", { value: e.episode_id }, `${e.episode_id} · ${e.target_room_type}`))));
    return el("span", {}, " next episode ", select, el("button", { onclick: () => act(() => post(`${base}/episode?episode=${encodeURIComponent(select.value)}`)) }, "start"));
  }
  async function act(request) {
    busy = true;
    counter.dataset.busy = "1";  // a request is out (the browser test waits for its answer)
    try {
      show(await request());
      message.textContent = "";
      return true;
    } catch (error) {
      message.textContent = error.message;
      // Another page moved the session on: show where it is now.
      if (error.status === 409) try { show(await api(base)); } catch { /* the message says enough */ }
      setRunning(false);
      return false;
    } finally {
      busy = false;
      counter.dataset.busy = "0";
    }
  }
  // Sends the queued actions one at a time, then, while running, the agent's next steps.
  async function pump() {
    while (!busy && !disposed) {
      const action = queue.length ? queue.shift() : running && !state.done ? "agent" : null;
      if (!action) return;
      if (!(await act(() => post(`${base}/step?action=${action}&expect=${state.t}`)))) queue.length = 0;
    }
  }
  function stepWith(action) {
    if (state.done) return;
    if (action !== "agent") { driving = true; setRunning(false); } else driving = false;
    if (queue.length < 20) queue.push(action);
    pump();
  }
  function swap(component, value) {
    setRunning(false);
    act(() => post(`${base}/swap?component=${component}&to=${encodeURIComponent(value)}&expect=${state.t}`));
  }
  async function fork(component, value) {
    setRunning(false);
    message.textContent = "forking (the new stack walks the episode so far)…";
    try {
      const f = await post(`${base}/fork?component=${component}&to=${encodeURIComponent(value)}&expect=${state.t}`);
      location.hash = `#/live/${f.session}`;
    } catch (error) {
      message.textContent = error.message;
    }
  }
  async function close() {
    setRunning(false);
    try {
      await post(`${base}/close`);
      location.hash = "#/live";
    } catch (error) {
      message.textContent = error.message;
    }
  }
  const keys = (event) => {
    if (event.target.tagName === "SELECT" || event.target.tagName === "INPUT") return;
    if (event.ctrlKey || event.metaKey || event.altKey) return;
    if (KEYS[event.key]) { stepWith(KEYS[event.key]); event.preventDefault(); }
    else if (event.key === "n") { stepWith("agent"); event.preventDefault(); }
    else if (event.key === " ") { setRunning(!running); event.preventDefault(); }
  };
  // Another page on the session: its steps appear here within a couple of seconds.
  const poll = setInterval(async () => {
    if (busy || running || disposed) return;
    try {
      const s = await api(base);
      if (!busy && (s.t !== state.t || s.events.length !== state.events.length || s.done !== state.done)) show(s);
    } catch (error) {
      message.textContent = error.message;
      clearInterval(poll);
    }
  }, 2000);
  document.addEventListener("keydown", keys);
  setCleanup(() => { disposed = true; running = false; clearInterval(poll); document.removeEventListener("keydown", keys); });
  const button = (label, action, idName) => el("button", { id: idName, onclick: () => stepWith(action) }, label);
  app.replaceChildren(el("div", { class: "episode live" },
    el("div", { class: "frame" }, img,
      el("div", { class: "controls" },
        button("agent step (n)", "agent", "live-agent-step"), runButton,
        button("forward (w)", "forward", "live-forward"), button("left (a)", "left", "live-left"),
        button("right (d)", "right", "live-right"), button("STOP (x)", "stop", "live-stop"),
        "step ", counter, mode),
      el("div", { class: "keys" }, "n one agent step · space run / pause · w forward · a left · d right · x STOP (a key takes over; n or run hands back)"),
      message),
    el("div", { class: "side card" },
      el("h2", {}, `live session ${id}`), stackLine, outcome, data,
      el("h3", {}, "components"), components,
      el("h3", {}, "events (where the stack changed)"), events, forkLinks, record)));
  show(state);
}
