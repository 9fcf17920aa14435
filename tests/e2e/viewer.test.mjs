// End-to-end test of the web viewer in Debian's headless Chromium, driven by playwright-core.
// Three runs are served: a random run, the shortest-path oracle on the same episodes, and a
// random run of other episodes under the same ids. The test:
//  - filters the random run's table to failures and opens one, presses the right arrow ten
//    times and checks the step counter and the frame;
//  - reloads the page and finds it at step 10 (every step has an address);
//  - marks steps 10 and 15 and fetches the clip between them;
//  - clicks a plot and checks that the step under the pointer is shown;
//  - compares the random run with the oracle (both paths' plots on one axis) and with the
//    run of other episodes (refused, with the reason);
//  - opens the episode-by-episode table of two runs;
//  - on a depth planner's run, ticks the depth and occupancy panels: the frame's address
//    names the layout, the frame grows by the planner's row, the page's address keeps the
//    layout through a reload; "export map (SVG)" answers SVG with paths;
//  - starts a live session (view --live) of the paper's model, steps the agent five times with
//    the n key, swaps its mapper for the ground-truth maps, drives one step with w, hands back
//    with n, forks a second session with the oracle navigator (and comes back), runs and
//    pauses it with space, STOPs with x, opens the saved record on the episode page and
//    renders it to a video with `unscene render`;
//  - turns a copy of the random run into a running run with an episode being recorded (its
//    recording/ made from a finished record, as `unscene run` publishes one): the runs page lists
//    it, "watch" opens it at its latest step, the page follows the steps appended, keeps a step
//    the user went back to, and is the ordinary page once the record is saved.
// Screenshots go to WORK_DIR (viewer.png, compare.png, live.png, recording.png). With UNSCENE_SCREENSHOTS=DIR
// set, docs/viewer.md's go to DIR: viewer_planner.png (the planner's panels), viewer_compare.png
// (two runs on one map), viewer_live.png (the live page after the swap to the GT maps).
// Usage: node viewer.test.mjs URL WORK_DIR UNSCENE_BINARY
import { execFileSync } from "node:child_process";
import { appendFileSync, existsSync, mkdirSync, readFileSync, renameSync, rmSync, statSync, writeFileSync } from "node:fs";
import { hostname } from "node:os";
import { chromium } from "playwright-core";

const [url, work, unscene] = process.argv.slice(2);
const fail = (message) => { console.error(`viewer e2e: ${message}`); process.exit(1); };

const browser = await chromium.launch({
  executablePath: "/usr/bin/chromium",
  args: ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync"],
});
const frameLoaded = (page, step, query = "") => page.waitForFunction(([t, q]) => {
  const img = document.getElementById("frame");
  return img && img.src.includes(`/frames/${t}.png${q}`) && img.complete && img.naturalWidth > 0;
}, [step, query]);
const frameSize = (page) => page.locator("#frame").evaluate((img) => [img.naturalWidth, img.naturalHeight]);
const screenshots = process.env.UNSCENE_SCREENSHOTS;
try {
  const page = await browser.newPage({ viewport: { width: 1500, height: 1000 } });
  page.on("pageerror", (error) => fail(`page error: ${error.message}`));
  await page.goto(url);
  await page.waitForSelector(".episode-row", { timeout: 15000 });
  const card = page.locator(".run").first();
  const names = await page.locator(".run h2").allTextContents();
  if (!names[1].startsWith("oracle/run") || !names[2].startsWith("other/run"))
    fail(`two runs/run are not told apart by their paths: ${names.join(" | ")}`);
  const all = await card.locator(".episode-row").count();
  await card.locator(".filter-failures").click();
  const failures = await card.locator(".episode-row").count();
  if (failures === 0) fail("no failed episodes listed after filtering");
  const outcomes = await card.locator(".episode-row td:nth-child(4)").allTextContents();
  if (outcomes.some((text) => text !== "no")) fail("the failure filter let a success through");
  console.log(`runs page: ${all} episodes, ${failures} failures`);

  await card.locator(".episode-row").first().click();
  await page.waitForSelector("#frame");
  await frameLoaded(page, 0);
  const frame = page.locator("#frame");
  const before = await frame.screenshot();
  const src0 = await frame.getAttribute("src");
  await page.locator("body").click({ position: { x: 5, y: 5 } });
  for (let i = 0; i < 10; ++i) await page.keyboard.press("ArrowRight");
  const counter = await page.locator("#step").textContent();
  if (counter !== "10") fail(`step counter reads ${counter}, not 10`);
  await frameLoaded(page, 10);
  const after = await frame.screenshot();
  if (src0 === (await frame.getAttribute("src"))) fail("the frame's address did not change");
  if (before.equals(after)) fail("the frame's pixels did not change");
  if (!page.url().endsWith("/step/10")) fail(`the address does not name the step: ${page.url()}`);
  await page.screenshot({ path: `${work}/viewer.png`, fullPage: true });
  console.log(`episode page: step 10, frame changed; screenshot ${work}/viewer.png`);

  await page.reload();
  await page.waitForSelector("#frame");
  await frameLoaded(page, 10);
  if ((await page.locator("#step").textContent()) !== "10") fail("a reload did not keep step 10");
  console.log("reload: still at step 10");

  // A clip between two marked steps: its link names them, and the server encodes it.
  await page.locator("#mark-from").click();
  await page.locator("body").click({ position: { x: 5, y: 5 } });
  for (let i = 0; i < 5; ++i) await page.keyboard.press("ArrowRight");
  await page.locator("#mark-to").click();
  const clipHref = await page.locator("#export-clip").getAttribute("href");
  if (!clipHref || !clipHref.includes("from=10&to=15")) fail(`the clip link is ${clipHref}`);
  const clip = await page.request.get(new URL(clipHref, url).href);
  if (clip.status() !== 200 || clip.headers()["content-type"] !== "video/mp4") fail(`the clip answered ${clip.status()}`);
  console.log(`clip: steps 10 to 15, ${(await clip.body()).length} bytes of MP4`);

  // A click at three quarters of the first plot's axis seeks to about three quarters in.
  const plot = page.locator("canvas.plot").first();
  const box = await plot.boundingBox();
  const steps = Number(await plot.getAttribute("data-steps"));
  const left = 40, right = 8;
  await page.mouse.click(box.x + left + 0.75 * (box.width - left - right), box.y + box.height / 2);
  const sought = Number(await page.locator("#step").textContent());
  const expected = Math.round(0.75 * (steps - 1));
  if (Math.abs(sought - expected) > 1) fail(`a click on the plot went to step ${sought}, not ${expected}`);
  await frameLoaded(page, sought);
  console.log(`plot click: step ${sought} of ${steps}`);

  const id = page.url().match(/episode\/([^/]+)/)[1];
  await page.goto(`${url}#/compare/0/1/${id}/step/3`);
  await page.waitForSelector(".compare-plots canvas.plot");
  if ((await page.locator("#step").textContent()) !== "3") fail("the compare page did not open at step 3");
  await page.waitForFunction(() => [...document.querySelectorAll(".compare img")].every((i) => i.complete && i.naturalWidth > 0));
  await page.screenshot({ path: `${work}/compare.png`, fullPage: true });
  await page.goto(`${url}#/compare/0/2/${id}`);
  await page.waitForSelector("#compare-refused");
  const refusal = await page.locator("#compare-refused").textContent();
  if (!refusal.includes("do not hold the same episode")) fail(`the mismatched pair was not refused: ${refusal}`);
  console.log(`compare: matched pair shown, mismatched refused (${refusal.slice(0, 90)}...)`);

  await page.goto(`${url}#/compare-runs/0/1`);
  await page.waitForSelector(".compare-row");
  const rows = await page.locator(".compare-row").count();
  if (rows !== all) fail(`the runs table has ${rows} rows, not ${all}`);
  console.log(`runs table: ${rows} episodes side by side`);

  // The planner's panels. A run of another navigator cannot show the occupancy grid.
  await page.goto(`${url}#/run/0/episode/${id}/step/3`);
  await frameLoaded(page, 3);
  if (!(await page.locator("#panel-occupancy").isDisabled())) fail("the random run offers the occupancy panel");
  const plannerRun = 3;
  const plannerId = (await (await page.request.get(`${url}api/runs/${plannerRun}/episodes`)).json())[0].episode_id;
  const plannerBase = `${url}#/run/${plannerRun}/episode/${plannerId}`;
  await page.goto(`${plannerBase}/step/20`);
  await frameLoaded(page, 20, "");
  const [w0, h0] = await frameSize(page);
  if (await page.locator("#panel-occupancy").isDisabled()) fail("the depth planner's run does not offer the occupancy panel");
  await page.locator("#panel-depth").check();
  await frameLoaded(page, 20, `?layout=${encodeURIComponent("+depth")}`);
  await page.locator("#panel-occupancy").check();
  const plannerLayout = `?layout=${encodeURIComponent("+depth,+occupancy")}`;
  await frameLoaded(page, 20, plannerLayout);
  const [w1, h1] = await frameSize(page);
  if (w1 !== w0 || h1 !== h0 + 308) fail(`with the planner's row the frame is ${w1}x${h1}, not ${w0}x${h0 + 308}`);
  if (!page.url().endsWith("/step/20/layout/+depth,+occupancy")) fail(`the address does not name the layout: ${page.url()}`);
  const exportHref = await page.locator("#export").getAttribute("href");
  if (!exportHref.includes(plannerLayout.slice(1))) fail(`the exported frame leaves out the layout: ${exportHref}`);
  console.log(`planner panels: ${w0}x${h0} -> ${w1}x${h1}, address ${page.url().slice(url.length)}`);
  if (screenshots) {
    await page.screenshot({ path: `${screenshots}/viewer_planner.png` });
    console.log(`screenshot ${screenshots}/viewer_planner.png`);
  }

  await page.reload();
  await frameLoaded(page, 20, plannerLayout);
  const ticked = await page.locator(".panel-toggles input:checked").evaluateAll((boxes) => boxes.map((b) => b.id).join(" "));
  if (ticked !== "panel-rgb panel-map panel-ego panel-status panel-crops panel-beliefs panel-depth panel-occupancy")
    fail(`after a reload the ticked panels are ${ticked}`);
  const [w2, h2] = await frameSize(page);
  if (w2 !== w1 || h2 !== h1) fail(`after a reload the frame is ${w2}x${h2}, not ${w1}x${h1}`);
  // A layout given in the address that drops a panel; unticking everything added returns
  // the old address.
  await page.goto(`${plannerBase}/step/4/layout/-beliefs`);
  await frameLoaded(page, 4, `?layout=${encodeURIComponent("-beliefs")}`);
  if (await page.locator("#panel-beliefs").isChecked()) fail("the address's layout -beliefs left the beliefs ticked");
  await page.locator("#panel-beliefs").check();
  await frameLoaded(page, 4);
  if (!page.url().endsWith(`/episode/${plannerId}/step/4`)) fail(`the default layout's address is ${page.url()}`);
  await page.goto(`${plannerBase}/step/4/layout/all`);
  await frameLoaded(page, 4, plannerLayout);
  if (!page.url().endsWith("/step/4/layout/+depth,+occupancy,+points")) fail(`the layout all's address is ${page.url()}`);
  // The points panel ends row 1 beside the status panel: the frame widens by 248 pixels.
  await page.goto(`${plannerBase}/step/4`);
  await page.waitForFunction(() => {
    const img = document.getElementById("frame");  // the default layout's, not the one before
    return img && img.src.endsWith("/frames/4.png") && img.complete && img.naturalWidth > 0;
  });
  const [wp0, hp0] = await frameSize(page);
  await page.locator("#panel-points").check();
  await frameLoaded(page, 4, `?layout=${encodeURIComponent("+points")}`);
  const [wp1, hp1] = await frameSize(page);
  if (wp1 !== wp0 + 248 || hp1 <= hp0) fail(`with the points panel the frame is ${wp1}x${hp1}, from ${wp0}x${hp0}`);
  if (!page.url().endsWith("/step/4/layout/+points")) fail(`the points panel's address is ${page.url()}`);
  await page.goto(`${plannerBase}/step/4/layout/+bogus`);
  await page.waitForSelector(".card.bad");
  const badLayout = await page.locator(".card.bad").textContent();
  if (!badLayout.includes("unknown panel 'bogus'")) fail(`a bad layout in the address reads: ${badLayout}`);
  console.log("reload: the layout is kept; a layout in the address is read, a bad one refused");

  // The planner-layer box is kept in the address too (`/planner/0`, after the layout), and a
  // reload keeps it off.
  await page.goto(`${plannerBase}/step/20/layout/+depth`);
  await frameLoaded(page, 20, `?layout=${encodeURIComponent("+depth")}`);
  if (!(await page.locator("#planner-layer").isChecked())) fail("the planner layer is off by default");
  await page.locator("#planner-layer").uncheck();
  const noPlanner = `?planner=0&layout=${encodeURIComponent("+depth")}`;
  await frameLoaded(page, 20, noPlanner);
  if (!page.url().endsWith("/step/20/layout/+depth/planner/0")) fail(`the address without the planner layer is ${page.url()}`);
  await page.reload();
  await frameLoaded(page, 20, noPlanner);
  if (await page.locator("#planner-layer").isChecked()) fail("after a reload the planner layer is on again");
  if (!(await page.locator("#export-map-svg").getAttribute("href")).endsWith("/frames/20/map.svg?planner=0"))
    fail("after a reload the map's SVG link has the planner layer");
  const withLayer = await page.request.get(`${url}api/runs/${plannerRun}/episodes/${plannerId}/frames/20.png`);
  const withoutLayer = await page.request.get(`${url}api/runs/${plannerRun}/episodes/${plannerId}/frames/20.png?planner=0`);
  if ((await withLayer.body()).equals(await withoutLayer.body())) fail("the frame without the planner layer is the frame with it");
  await page.locator("#planner-layer").check();
  await frameLoaded(page, 20, `?layout=${encodeURIComponent("+depth")}`);
  if (!page.url().endsWith("/step/20/layout/+depth")) fail(`the address with the planner layer again is ${page.url()}`);
  console.log("reload: the planner layer's box is kept in the address");

  // The step's allocentric map as SVG, from the page's own link.
  await page.goto(`${plannerBase}/step/20/layout/+depth,+occupancy`);
  await frameLoaded(page, 20, plannerLayout);
  const svgHref = await page.locator("#export-map-svg").getAttribute("href");
  if (!svgHref.includes(`/frames/20/map.svg`)) fail(`the map's SVG link is ${svgHref}`);
  const svg = await page.request.get(new URL(svgHref, url).href);
  if (svg.status() !== 200 || !svg.headers()["content-type"].startsWith("image/svg+xml"))
    fail(`the map's SVG answered ${svg.status()} ${svg.headers()["content-type"]}`);
  const svgText = await svg.text();
  const parsed = await page.evaluate((text) => {
    const doc = new DOMParser().parseFromString(text, "image/svg+xml");
    return { root: doc.documentElement.localName, errors: doc.getElementsByTagName("parsererror").length,
             paths: doc.getElementsByTagName("path").length };
  }, svgText);
  if (parsed.root !== "svg" || parsed.errors || parsed.paths === 0)
    fail(`the map's SVG parses to a ${parsed.root} root, ${parsed.errors} errors, ${parsed.paths} paths`);
  console.log(`map SVG: ${svgText.length} bytes, ${parsed.paths} path elements`);

  if (screenshots) {
    // Two runs on one map: the oracle (blue) with the depth planner's run (red) overlaid.
    await page.goto(`${url}#/compare/1/${plannerRun}/${plannerId}/step/90`);
    await page.waitForFunction((b) => {
      const overlay = document.getElementById("overlay");
      return overlay && overlay.src.endsWith(`/frames/90.png?with=${b}`) &&
        [...document.querySelectorAll(".compare img, #overlay")].every((i) => i.complete && i.naturalWidth > 0);
    }, plannerRun);
    // The plots of both runs and the first row of the shared map (a third of the frame).
    // In the page's coordinates, as a full-page screenshot's clip takes them.
    const inPage = (selector) => page.locator(selector).evaluate((node) => {
      const box = node.getBoundingClientRect();
      return { y: box.top + window.scrollY, height: box.height };
    });
    const [plots, map] = [await inPage(".compare-plots"), await inPage("#overlay")];
    const y = plots.y - 1, height = map.y + 0.345 * map.height - y;  // row 1 of the shared map
    await page.screenshot({ path: `${screenshots}/viewer_compare.png`, fullPage: true, clip: { x: 0, y, width: 1500, height } });
    console.log(`screenshot ${screenshots}/viewer_compare.png`);
  }

  // A live session of the paper's model: five agent steps with the n key, the mapper swapped
  // for the ground-truth maps, one step by the keyboard (w), the agent again (n), a run and a
  // pause (space), STOP (x); the saved record is a run.
  await page.goto(url);
  await page.locator("#live-link").click();
  await page.waitForSelector("#live-start");
  await page.locator("#live-agent").selectOption("mapgen+pointpred+pointnav");
  await page.locator("#live-nav").selectOption("planner");
  await page.locator("#live-start").click();
  await page.waitForSelector("#live-frame");
  const session = page.url().match(/#\/live\/([^/]+)/)[1];
  // At step t, its frame loaded: frame t, or t + 1 (the final frame) once the episode ended.
  // The frame must be the session in the address: going from one session's page to another's
  // changes only the hash, and until the page has redrawn it still shows the first one.
  const liveAt = async (t, frame = t) => {
    await page.waitForFunction((step) => document.getElementById("live-step").textContent === String(step), t, { timeout: 30000 });
    await page.waitForFunction((n) => {
      const img = document.getElementById("live-frame");
      const id = location.hash.match(/^#\/live\/([^/]+)/)[1];
      return img && img.src.endsWith(`/api/live/sessions/${id}/frames/${n}.png`) && img.complete && img.naturalWidth > 0;
    }, frame, { timeout: 30000 });
  };
  await liveAt(0);
  const live0 = await page.locator("#live-frame").screenshot();
  await page.locator("body").click({ position: { x: 5, y: 5 } });
  for (let i = 0; i < 5; ++i) await page.keyboard.press("n");
  await liveAt(5);
  if (live0.equals(await page.locator("#live-frame").screenshot())) fail("five live steps left the frame as it was");
  const byAgent = await page.locator(".live dd").allTextContents();
  if (!byAgent.some((text) => text.endsWith("(agent)"))) fail(`the last step is not the agent's: ${byAgent.join(" | ")}`);
  await page.locator("#live-swap-mapper").selectOption("gtmaps");
  await page.locator("#live-swap-mapper-go").click();
  await page.waitForFunction(() => document.getElementById("live-stack").textContent.startsWith("gtmaps+pointpred+pointnav"), null, { timeout: 30000 });
  const events = await page.locator("#live-events li").allTextContents();
  if (!events.some((text) => text.startsWith("step 5: mapper: mapgen -> gtmaps"))) fail(`the swap is not listed: ${events.join(" | ")}`);
  await page.locator("body").click({ position: { x: 5, y: 5 } });
  await page.keyboard.press("w");
  await liveAt(6);
  if (!(await page.locator("#live-mode").textContent()).startsWith("you drive")) fail("the keyboard did not take over");
  await page.keyboard.press("n");
  await liveAt(7);
  if (!(await page.locator("#live-mode").textContent()).startsWith("the agent drives")) fail("n did not hand control back");
  // A fork: a second session from step 7 with the oracle navigator; this one stays as it is.
  await page.locator("#live-swap-nav").selectOption("oracle");
  await page.locator("#live-fork-nav-go").click();
  await page.waitForFunction((s) => /^#\/live\/[^/]+$/.test(location.hash) && !location.hash.endsWith(`/${s}`), session, { timeout: 30000 });
  const forked = page.url().match(/#\/live\/([^/]+)/)[1];
  await page.waitForSelector("#live-forks a");
  await liveAt(7);
  const forkedFrom = await page.locator("#live-forks").textContent();
  if (!forkedFrom.includes(`forked from ${session} at step 7`)) fail(`the fork reads '${forkedFrom}'`);
  if (!(await page.locator("#live-stack").textContent()).includes("nav oracle")) fail("the fork's navigator is not the oracle");
  await page.goto(`${url}#/live/${session}`);
  await liveAt(7);
  const forks = await page.locator("#live-forks").textContent();
  if (!forks.includes(`forked into ${forked} at step 7`)) fail(`the parent lists its forks as '${forks}'`);
  if (!(await page.locator("#live-stack").textContent()).includes("nav planner")) fail("the fork changed its parent's stack");
  console.log(`live fork: ${forked} from ${session} at step 7 with the oracle navigator`);
  await page.locator("body").click({ position: { x: 5, y: 5 } });
  // Run (space) to step 30 or the end, pause (space), and wait for the last answer.
  await page.keyboard.press(" ");
  await page.waitForFunction(() => Number(document.getElementById("live-step").textContent) >= 30 ||
    document.getElementById("live-mode").textContent === "episode ended", null, { timeout: 60000 });
  await page.keyboard.press(" ");
  await page.waitForFunction(() => document.getElementById("live-step").dataset.busy === "0" &&
    !document.getElementById("live-mode").textContent.includes("running"), null, { timeout: 30000 });
  let state = await (await page.request.get(`${url}api/live/sessions/${session}`)).json();
  await liveAt(state.t, state.done ? state.t + 1 : state.t);
  const ran = state.t;
  await page.screenshot({ path: `${work}/live.png` });
  if (screenshots) {
    await page.screenshot({ path: `${screenshots}/viewer_live.png` });
    console.log(`screenshot ${screenshots}/viewer_live.png`);
  }
  if (!state.done) {
    await page.keyboard.press("x");
    await liveAt(ran + 1, ran + 2);
  }
  const outcome = await page.locator("#live-outcome").textContent();
  if (!outcome.includes("steps")) fail(`after STOP the outcome reads '${outcome}'`);
  state = await (await page.request.get(`${url}api/live/sessions/${session}`)).json();
  if (!state.done || state.t < 8) fail(`after STOP the session is at step ${state.t}, done ${state.done}`);
  console.log(`live: ${session} stepped 5 by the agent, mapper swapped for GT maps at 5, w, n, ran to ${ran}, ended at ${state.t}: ${outcome}`);
  // The record on the episode page, at its last step; then rendered to a video.
  await page.locator("#live-record").click();
  await frameLoaded(page, state.t);
  if (!page.url().includes(`/episode/${state.episode_id}/step/${state.t}`)) fail(`the record opens at ${page.url()}`);
  const recorded = await page.locator(".side dd").allTextContents();
  if (!recorded.some((text) => text === "STOP")) fail(`the record's last step is not STOP: ${recorded.join(" | ")}`);
  execFileSync(unscene, ["render", state.dir, "--episode", state.episode_id, "--out", `${work}/live-render`], { stdio: "pipe" });
  const video = `${work}/live-render/video.mp4`;
  if (!existsSync(video) || statSync(video).size < 1000) fail("unscene render made no video of the live record");
  console.log(`live record: opens at step ${state.t} on the episode page; rendered to ${video} (${statSync(video).size} bytes)`);

  // An episode made by a click on the map: a corner outside the house is refused with the rule;
  // the random run's first episode's start, with a drag to the east, makes that episode again.
  const firstEpisode = (await (await page.request.get(`${url}api/runs/0/episodes`)).json())[0].episode_id;
  const original = await (await page.request.get(`${url}api/runs/0/episodes/${firstEpisode}`)).json();
  const houseInfo = await (await page.request.get(`${url}api/live/houses/${original.scene_id}`)).json();
  await page.goto(`${url}#/live`);
  await page.waitForSelector("#live-house");
  await page.locator("#live-house").selectOption(original.scene_id);
  await page.waitForFunction(([cols, target]) => {
    const canvas = document.getElementById("live-map");
    return canvas.width > 0 && canvas.width % cols === 0 &&
      [...document.querySelectorAll("#live-target option")].some((o) => o.value === target);
  }, [houseInfo.grid.cols, original.target_room_type]);
  await page.locator("#live-target").selectOption(original.target_room_type);
  const onMap = async ([x, z]) => {
    const box = await page.locator("#live-map").boundingBox();
    const cells = await page.locator("#live-map").evaluate((c) => [c.width, c.height]);
    const g = houseInfo.grid;
    return [box.x + (x - g.origin_x) / g.metres_per_cell * (box.width / g.cols),
            box.y + (z - g.origin_z) / g.metres_per_cell * (box.height / g.rows), cells];
  };
  const corner = await page.locator("#live-map").boundingBox();
  await page.mouse.click(corner.x + 1, corner.y + 1);
  await page.locator("#live-start-click").click();
  await page.waitForFunction(() => document.getElementById("live-click-error").textContent.includes("start on the navmesh"), null, { timeout: 30000 });
  const [sx, sy] = await onMap([original.steps[0].position[0], original.steps[0].position[2]]);
  await page.mouse.move(sx, sy);
  await page.mouse.down();
  await page.mouse.move(sx + 40, sy, { steps: 4 });
  await page.mouse.up();
  const pose = await page.locator("#live-pose").textContent();
  if (!pose.includes("heading 270°")) fail(`a drag to the east reads '${pose}'`);
  await page.locator("#live-start-click").click();
  await page.waitForFunction(() => /^#\/live\/[^/]+$/.test(location.hash), null, { timeout: 30000 });
  await page.waitForSelector("#live-frame");
  const clickSession = page.url().match(/#\/live\/([^/]+)/)[1];
  const made = await (await page.request.get(`${url}api/live/sessions/${clickSession}`)).json();
  if (made.episode_id !== "click-1" || made.scene_id !== original.scene_id || made.target_room_type !== original.target_room_type ||
      Math.abs(made.geodesic_distance - original.geodesic_distance) > 0.25 || Math.abs(made.yaw_deg + 90) > 1)
    fail(`the click made ${JSON.stringify({ id: made.episode_id, l: made.geodesic_distance, yaw: made.yaw_deg })}, from ${original.episode_id} (l ${original.geodesic_distance})`);
  await page.locator("body").click({ position: { x: 5, y: 5 } });
  await page.keyboard.press("n");
  await liveAt(1);
  console.log(`click episode: ${made.episode_id} in ${made.scene_id} (l ${made.geodesic_distance.toFixed(2)} m, the file's ${original.geodesic_distance.toFixed(2)} m), one step`);

  // An episode being recorded (docs/formats.md, recording/): made here from a finished record,
  // written by this process (alive, so the recording is live) into a run that says running.
  const recordedRun = 4, runDir = `${work}/recorded/run`;
  const watched = (await (await page.request.get(`${url}api/runs/${recordedRun}/episodes`)).json()).find((e) => e.steps >= 30);
  if (!watched) fail("the recorded run has no episode of 30 steps");
  const saved = `${runDir}/episodes/${watched.episode_id}`, held = `${work}/recorded/held`;
  const lines = readFileSync(`${saved}/steps.jsonl`, "utf8").split("\n").filter(Boolean);
  const record = JSON.parse(readFileSync(`${saved}/episode.json`, "utf8"));
  renameSync(saved, held);
  const runJson = readFileSync(`${runDir}/run.json`, "utf8");
  writeFileSync(`${runDir}/run.json`, runJson.replace('"status": "complete"', '"status": "running"'));
  const recording = `${runDir}/recording/${watched.episode_id}`;
  mkdirSync(recording, { recursive: true });
  writeFileSync(`${recording}/episode.json`, JSON.stringify({ format: "unscene.recording", version: 1, renderer: record.renderer,
    writer: { pid: process.pid, host: hostname() }, episodes: record.episodes }));
  let published = 0;
  const publish = (steps) => { appendFileSync(`${recording}/steps.jsonl`, lines.slice(published, steps).map((l) => `${l}\n`).join("")); published = steps; };
  const recordingReads = (text) => page.waitForFunction((t) => document.getElementById("recording-status")?.textContent === t, text, { timeout: 15000 });
  publish(10);
  await page.goto(url);
  const watchLink = page.locator(".recording-episode a.watch");
  await watchLink.first().waitFor();
  const listed = await page.locator(".recording-episode").first().textContent();
  if (!listed.includes(`recording: episode ${watched.episode_id}`) || !listed.includes("at step 9")) fail(`the runs page lists '${listed}'`);
  await page.goto(`${url}${await watchLink.first().getAttribute("href")}`);
  await recordingReads("recording, step 9");
  await frameLoaded(page, 9, "?recorded=10");
  publish(20);  // at the latest step, the page follows
  await recordingReads("recording, step 19");
  await frameLoaded(page, 19, "?recorded=20");
  if ((await page.locator("#step").textContent()) !== "19") fail("the page did not follow the recording to step 19");
  await page.locator("body").click({ position: { x: 5, y: 5 } });
  await page.keyboard.press("ArrowLeft");
  publish(25);  // a step back: the page stays there
  await recordingReads("recording, step 24");
  if ((await page.locator("#step").textContent()) !== "18") fail("the page left step 18 for the recording's latest");
  if ((await page.locator("#scrubber").getAttribute("max")) !== "24") fail("the scrubber does not reach the latest step");
  await frameLoaded(page, 18, "?recorded=25");  // drawn again from the steps so far
  await page.screenshot({ path: `${work}/recording.png` });
  // The episode ends: its record is saved, then its recording removed.
  renameSync(held, saved);
  rmSync(`${runDir}/recording`, { recursive: true });
  writeFileSync(`${runDir}/run.json`, runJson);
  await page.waitForFunction(() => !document.getElementById("recording-status") && document.getElementById("frame"), null, { timeout: 15000 });
  await frameLoaded(page, 18);
  const side = await page.locator(".side").textContent();
  if ((await page.locator("#step").textContent()) !== "18" || !side.includes(`${watched.steps} steps`))
    fail(`the finished episode's page is at step ${await page.locator("#step").textContent()}: ${side.slice(0, 120)}`);
  console.log(`recording: episode ${watched.episode_id} watched from step 9, followed to 19, kept at 18 while it grew to 24, then its record`);
} finally {
  await browser.close();
}
