// The live page (`unscene view --live`): pick an episode and an agent, then step the agent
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
    sessions.length ? el("section", { class: "card" }, el("h2", {}, "Open sessions"),
      sessions.map((s) => el("div", {}, el("a", { class: "button live-session", href: `#/live/${s.session}` }, s.session),
        ` episode ${s.episode_id}, step ${s.t}, idle ${Math.round(s.idle_s)} s`))) : "");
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
