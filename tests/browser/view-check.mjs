// Opens a viewer page in headless Chromium, checks that the canvas drew the
// three region colours, steps to the end, checks the step counter and the
// voxel count shown, and saves a screenshot; given a step at which a
// scaffold stands, checks that it is drawn in its colour there and gone at
// the end.
// Usage: node view-check.mjs PAGE.html EXPECTED_STEPS EXPECTED_VOXELS SCREENSHOT.png [SCAFFOLD_STEP]
import { chromium } from "playwright-core";

const [page_path, steps, voxels, shot, scaffoldAt] = process.argv.slice(2);
const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || "/usr/bin/chromium",
  args: ["--headless", "--no-sandbox", "--disable-gpu", "--use-gl=swiftshader", "--enable-unsafe-swiftshader",
         "--disable-quic", "--no-first-run", "--disable-background-networking", "--disable-component-update", "--disable-sync"],
});
const fail = async (msg) => { console.log(JSON.stringify({ ok: false, error: msg })); await browser.close(); process.exit(1); };
try {
  const page = await browser.newPage({ viewport: { width: 1000, height: 700 } });
  const errors = [];
  page.on("pageerror", (e) => errors.push(String(e)));
  const requests = [];
  page.on("request", (r) => { if (!r.url().startsWith("file:") && !r.url().startsWith("data:")) requests.push(r.url()); });
  await page.goto("file://" + page_path);
  await page.waitForFunction(() => window.trellisView !== undefined, null, { timeout: 20000 });
  await page.waitForTimeout(300);
  // Half way, voxels of all three regions are on the canvas: the
  // intersection, assembly cells already filled, disassembly voxels left.
  const mid = await page.evaluate(() => { window.trellisView.seek(window.trellisView.steps() / 2); return window.trellisView.colorCounts(); });
  let up = null;
  if (scaffoldAt === undefined) {
    for (const c of ["yellow", "green", "red"]) if (!(mid[c] > 50)) await fail(`no ${c} pixels half way: ${JSON.stringify(mid)}`);
  } else {
    up = await page.evaluate((k) => { window.trellisView.seek(k); return window.trellisView.colorCounts(); }, Number(scaffoldAt));
    if (!(up.cyan > 50)) await fail(`no scaffold pixels at step ${scaffoldAt}: ${JSON.stringify(up)}`);
  }
  // `#t=N` opens the replay at step N.
  await page.goto("file://" + page_path + "#t=3");
  await page.waitForFunction(() => window.trellisView !== undefined, null, { timeout: 20000 });
  await page.waitForTimeout(300);
  const at = await page.evaluate(() => window.trellisView.step());
  const atText = (await page.textContent("#step")).trim();
  if (at !== 3 || atText !== "3") await fail(`#t=3 opened at step ${at} (counter ${atText})`);
  await page.click("#end");
  await page.waitForTimeout(300);
  const stepText = await page.textContent("#step");
  const voxelText = await page.textContent("#voxels");
  if (stepText.trim() !== steps) await fail(`step counter shows ${stepText}, expected ${steps}`);
  if (voxelText.trim() !== voxels) await fail(`voxel count shows ${voxelText}, expected ${voxels}`);
  const end = await page.evaluate(() => window.trellisView.colorCounts());
  if (scaffoldAt !== undefined && end.cyan > 0) await fail(`scaffold pixels at the end: ${JSON.stringify(end)}`);
  await page.screenshot({ path: shot });
  if (errors.length) await fail("page errors: " + errors.join("; "));
  if (requests.length) await fail("the page fetched: " + requests.join(", "));
  console.log(JSON.stringify({ ok: true, mid, end, steps: stepText, voxels: voxelText, scaffoldAt, up }));
} catch (e) {
  await fail(String(e));
}
await browser.close();
