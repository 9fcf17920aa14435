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
//  - opens the episode-by-episode table of two runs.
// Screenshots go to WORK_DIR (viewer.png, compare.png).
// Usage: node viewer.test.mjs URL WORK_DIR
import { chromium } from "playwright-core";

const [url, work] = process.argv.slice(2);
const fail = (message) => { console.error(`viewer e2e: ${message}`); process.exit(1); };

const browser = await chromium.launch({
  executablePath: "/usr/bin/chromium",
  args: ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync"],
});
const frameLoaded = (page, step) => page.waitForFunction((t) => {
  const img = document.getElementById("frame");
  return img && img.src.includes(`/frames/${t}.png`) && img.complete && img.naturalWidth > 0;
}, step);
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
} finally {
  await browser.close();
}
