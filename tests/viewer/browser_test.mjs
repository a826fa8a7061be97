// viewer.Browser.DemoWithPreviews — the web viewer end to end in a real browser: the demo daemon
// (config/examples/demo.yaml with camera previews enabled, on its own DDS domain), `mvpctl view`
// and `mvpctl echo --json` (what was published), Debian's headless chromium driven by
// playwright-core, all in scripts/test.sh's private network namespace.
//
// Catches: a page that does not load or throws (module or importmap errors, WebGL failure); a
// request to anything but the viewer's own server (the page must work offline); camera frustums
// missing (data-cameras != 5); a stream that delivers no frames, or persons drawn that differ
// from what the daemon published for that frame (compared with mvpctl echo's frame of the same
// seq); preview tiles without images (the preview topic, the encoder, /preview/<camera>.jpg or the
// tile code broken); the page's projection disagreeing with the C++ calib::project_point
// (data-projection-error); a status panel that never shows "running". Saves the screenshot
// build/test-artifacts/viewer.png.
import fs from 'node:fs';
import path from 'node:path';
import * as lib from './browser_lib.mjs';

const MVPD = process.env.MVPD_PATH;
const MVPCTL = process.env.MVPCTL_PATH;
const artifacts = process.env.MVPD_ARTIFACTS || path.join(process.cwd(), 'test-artifacts');
const DOMAIN = 13;  // not the domain other tests publish on

function check(condition, message) {
  if (!condition) throw new Error(message);
}

async function waitForBody(page, attr, predicate, timeoutMs, what) {
  const started = Date.now();
  let value;
  while (Date.now() - started < timeoutMs) {
    value = await page.evaluate((a) => document.body.dataset[a], attr);
    if (predicate(value)) return value;
    await page.waitForTimeout(250);
  }
  throw new Error(`${what}: data-${attr} was ${value} after ${timeoutMs} ms`);
}

async function main() {
  check(MVPD && MVPCTL, 'MVPD_PATH and MVPCTL_PATH must be set (ctest does)');
  const dir = lib.tempDir('mvpd-viewer-');
  fs.mkdirSync(artifacts, { recursive: true });
  const rig = lib.demoRigWithPreviews(dir, DOMAIN);
  const daemon = lib.start([MVPD, '--config', rig], path.join(dir, 'mvpd.log'));
  const echo = lib.start([MVPCTL, 'echo', '--json', '--config', rig],
                         path.join(dir, 'echo.log'));
  const view = lib.start([MVPCTL, 'view', '--config', rig, '--listen', '127.0.0.1:0'],
                         path.join(dir, 'view.log'));
  let context;
  const exitProblems = [];
  try {
    const port = await lib.viewPort(view);
    const origin = `http://127.0.0.1:${port}`;
    context = await lib.launchChromium(path.join(dir, 'chromium'));
    const foreign = await lib.confineToOrigin(context, origin);
    const page = context.pages()[0] || await context.newPage();
    const pageErrors = [];
    page.on('pageerror', (e) => pageErrors.push(String(e)));
    page.on('console', (m) => { if (m.type() === 'error') pageErrors.push('console: ' + m.text()); });
    await page.goto(origin + '/', { waitUntil: 'load' });

    await waitForBody(page, 'cameras', (v) => v === '5', 30000, 'camera frustums');
    const projection = Number(await page.evaluate(() => document.body.dataset.projectionError));
    check(projection < 0.01,
          `the page's projection differs from calib::project_point by ${projection} px`);
    // The demo model needs a while to load and about 0.3-1 s per frame set on this machine.
    await waitForBody(page, 'frames', (v) => Number(v) >= 5, 240000, 'pose frames');
    await waitForBody(page, 'previewImages', (v) => v === '5', 60000, 'preview tiles with images');
    await waitForBody(page, 'state', (v) => v === 'running', 30000, 'pipeline state');

    // Persons drawn vs persons published: the page's latest frame against echo's frame with the
    // same seq. A few tries, as the page may be between frames while being read.
    let compared = 0;
    for (let attempt = 0; attempt < 20 && compared < 3; ++attempt) {
      // One evaluation: the page handles messages between two of them.
      const shown = await page.evaluate(() => ({
        seq: window.mvpdViewer.lastFrame?.seq,
        persons: Number(document.body.dataset.persons),
        listed: window.mvpdViewer.lastFrame?.persons.length,
        ids: (window.mvpdViewer.lastFrame?.persons || []).map((p) => p.id).sort().join(','),
      }));
      const line = echo.out().split('\n').filter(Boolean).map((l) => JSON.parse(l))
          .find((f) => f.seq === shown.seq);
      if (line && shown.persons === shown.listed) {
        check(line.persons.length === shown.persons,
              `frame ${shown.seq}: ${line.persons.length} persons published, ` +
              `${shown.persons} drawn`);
        const ids = line.persons.map((p) => p.id).sort().join(',');
        check(ids === shown.ids, `frame ${shown.seq}: ids ${ids} published, ${shown.ids} drawn`);
        ++compared;
      }
      await page.waitForTimeout(700);
    }
    check(compared >= 1, 'no frame of the page could be matched with a frame mvpctl echo got');
    const frames = Number(await page.evaluate(() => document.body.dataset.frames));
    const published = echo.out().split('\n').filter(Boolean).length;
    check(frames > 0 && published > 0, 'no frames');

    const shot = path.join(artifacts, 'viewer.png');
    await page.screenshot({ path: shot });
    check(fs.statSync(shot).size > 10000, 'the screenshot is (nearly) empty');
    check(pageErrors.length === 0, 'the page reported errors:\n' + pageErrors.join('\n'));
    check(foreign.length === 0, 'the page requested other origins: ' + foreign.join(', '));
    console.log(`viewer: 5 cameras, ${frames} frames drawn (${published} echoed), ` +
                `${compared} frames compared, 5 preview tiles, projection error ` +
                `${projection.toExponential(2)} px; screenshot ${shot}`);
  } finally {
    if (context) await context.close().catch(() => {});
    const results = await Promise.all([daemon, view, echo].map((c) => lib.stop(c)));
    // A clean stop on SIGTERM is part of the contract (exit 0, nothing left running).
    for (const [c, r] of [[daemon, results[0]], [view, results[1]]]) {
      if (r.code !== 0) exitProblems.push(`${c.name} exited with ${r.code ?? r.signal}:\n${c.err()}`);
    }
    fs.rmSync(dir, { recursive: true, force: true });
  }
  check(exitProblems.length === 0, exitProblems.join('\n'));
}

main().then(() => process.exit(0), async (e) => {
  console.error('FAILED: ' + (e.stack || e));
  await lib.stopAll();
  process.exit(1);
});
