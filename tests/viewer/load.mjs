// The viewer under load (scripts/viewer-load.sh runs it in a private network namespace):
// `mvpctl pub --synthetic --rate RATE --persons PERSONS` into `mvpctl view`, with the page open in
// headless chromium for DURATION seconds. Prints the page's frame rate, the browser's JS heap
// (CDP Performance.getMetrics after a forced garbage collection) and the server's RSS at the start
// (after a warm-up) and at the end, and the stream's drop counters. Exits 1 when the page stops
// receiving frames. SCREENSHOT=FILE saves the page at the end.
import fs from 'node:fs';
import path from 'node:path';
import * as lib from './browser_lib.mjs';

const MVPCTL = process.env.MVPCTL_PATH;
const DURATION_S = Number(process.env.DURATION || 120);
const RATE = Number(process.env.RATE || 30);
const PERSONS = Number(process.env.PERSONS || 20);
const WARMUP_S = 15;

async function heapBytes(cdp) {
  await cdp.send('HeapProfiler.collectGarbage');
  const { metrics } = await cdp.send('Performance.getMetrics');
  const get = (n) => metrics.find((m) => m.name === n)?.value;
  return { used: get('JSHeapUsedSize'), total: get('JSHeapTotalSize'), nodes: get('Nodes') };
}

const mib = (b) => (b / 1048576).toFixed(2);

async function main() {
  const dir = lib.tempDir('mvpd-viewer-load-');
  const rig = lib.demoRigWithPreviews(dir, 14);
  const view = lib.start([MVPCTL, 'view', '--config', rig, '--listen', '127.0.0.1:0'],
                         path.join(dir, 'view.log'));
  const pub = lib.start([MVPCTL, 'pub', '--synthetic', '--rate', String(RATE), '--persons',
                         String(PERSONS), '--config', rig, '--quiet'], path.join(dir, 'pub.log'));
  let context;
  try {
    const port = await lib.viewPort(view);
    const origin = `http://127.0.0.1:${port}`;
    context = await lib.launchChromium(path.join(dir, 'chromium'));
    const page = context.pages()[0] || await context.newPage();
    await page.goto(origin + '/');
    const cdp = await context.newCDPSession(page);
    await cdp.send('Performance.enable');
    await page.waitForTimeout(WARMUP_S * 1000);
    const frames0 = Number(await page.evaluate(() => document.body.dataset.frames));
    if (!(frames0 > 0)) throw new Error('no frames reached the page during the warm-up');
    const heap0 = await heapBytes(cdp);
    const rss0 = lib.rssKiB(view.pid);
    const t0 = Date.now();
    const samples = [];
    while (Date.now() - t0 < DURATION_S * 1000) {
      await page.waitForTimeout(10000);
      samples.push({ t: Math.round((Date.now() - t0) / 1000), rss: lib.rssKiB(view.pid),
                     frames: Number(await page.evaluate(() => document.body.dataset.frames)),
                     heap: (await heapBytes(cdp)).used });
    }
    const frames1 = Number(await page.evaluate(() => document.body.dataset.frames));
    const persons = Number(await page.evaluate(() => document.body.dataset.persons));
    const heap1 = await heapBytes(cdp);
    const rss1 = lib.rssKiB(view.pid);
    const seconds = (Date.now() - t0) / 1000;
    const stats = await (await fetch(origin + '/stats.json')).json();
    if (process.env.SCREENSHOT) await page.screenshot({ path: process.env.SCREENSHOT });
    console.log(`viewer load: ${RATE} frames/s of ${PERSONS} persons for ${seconds.toFixed(0)} s` +
                ` (after ${WARMUP_S} s warm-up)`);
    console.log(`  page: ${frames1 - frames0} frames, ${((frames1 - frames0) / seconds).toFixed(1)}` +
                ` frames/s, ${persons} persons drawn in the last`);
    console.log(`  browser JS heap used: ${mib(heap0.used)} MiB -> ${mib(heap1.used)} MiB` +
                ` (total ${mib(heap0.total)} -> ${mib(heap1.total)} MiB, DOM nodes ${heap0.nodes}` +
                ` -> ${heap1.nodes})`);
    console.log(`  mvpctl view RSS: ${(rss0 / 1024).toFixed(1)} MiB -> ${(rss1 / 1024).toFixed(1)} MiB`);
    console.log(`  every 10 s (t s: server RSS MiB / JS heap used MiB / frames): ` +
                samples.map((s) => `${s.t}: ${(s.rss / 1024).toFixed(1)} / ${mib(s.heap)} / ` +
                                   `${s.frames}`).join(', '));
    console.log(`  server: ${JSON.stringify(stats)}`);
    if (frames1 - frames0 < seconds * RATE * 0.5) {
      throw new Error('the page received fewer than half the published frames');
    }
  } finally {
    if (context) await context.close().catch(() => {});
    await lib.stopAll();
    fs.rmSync(dir, { recursive: true, force: true });
  }
}

main().then(() => process.exit(0), async (e) => {
  console.error('FAILED: ' + (e.stack || e));
  await lib.stopAll();
  process.exit(1);
});
