// End-to-end test of the web viewer in Debian's headless Chromium, driven by playwright-core:
// open the runs page, filter to failures, open an episode, press the right arrow ten times,
// check that the step counter reads 10 and that the frame changed, save a screenshot.
// Usage: node viewer.test.mjs URL SCREENSHOT_PATH
import { chromium } from "playwright-core";

const [url, screenshot] = process.argv.slice(2);
const fail = (message) => { console.error(`viewer e2e: ${message}`); process.exit(1); };

const browser = await chromium.launch({
  executablePath: "/usr/bin/chromium",
  args: ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync"],
});
try {
  const page = await browser.newPage({ viewport: { width: 1500, height: 1000 } });
  page.on("pageerror", (error) => fail(`page error: ${error.message}`));
  await page.goto(url);
  await page.waitForSelector(".episode-row", { timeout: 15000 });
  const all = await page.locator(".episode-row").count();
  await page.locator(".filter-failures").first().click();
  const failures = await page.locator(".episode-row").count();
  if (failures === 0) fail("no failed episodes listed after filtering");
  const outcomes = await page.locator(".episode-row td:nth-child(4)").allTextContents();
  if (outcomes.some((text) => text !== "no")) fail("the failure filter let a success through");
  console.log(`runs page: ${all} episodes, ${failures} failures`);

  await page.locator(".episode-row").first().click();
  await page.waitForSelector("#frame");
  const frame = page.locator("#frame");
  await page.waitForFunction(() => document.getElementById("frame").complete && document.getElementById("frame").naturalWidth > 0);
  const before = await frame.screenshot();
  const src0 = await frame.getAttribute("src");
  await page.locator("body").click({ position: { x: 5, y: 5 } });
  for (let i = 0; i < 10; ++i) await page.keyboard.press("ArrowRight");
  const counter = await page.locator("#step").textContent();
  if (counter !== "10") fail(`step counter reads ${counter}, not 10`);
  await page.waitForFunction(() => document.getElementById("frame").src.includes("/frames/10.png") &&
                                   document.getElementById("frame").complete && document.getElementById("frame").naturalWidth > 0);
  const after = await frame.screenshot();
  const src10 = await frame.getAttribute("src");
  if (src0 === src10) fail("the frame's address did not change");
  if (before.equals(after)) fail("the frame's pixels did not change");
  await page.screenshot({ path: screenshot, fullPage: true });
  console.log(`episode page: step 10, frame changed; screenshot ${screenshot}`);
} finally {
  await browser.close();
}
