// Helpers shared by the viewer's browser test and scripts/viewer-load.sh: child processes that
// are always cleaned up, the temp rig with previews, waiting for `mvpctl view` to say its port,
// and launching Debian's chromium through playwright-core (never a downloaded browser).
import { spawn } from 'node:child_process';
import { createRequire } from 'node:module';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';

export const sourceDir = process.env.MVPD_SOURCE_DIR ||
    path.resolve(path.dirname(new URL(import.meta.url).pathname), '../..');
const require = createRequire(path.join(sourceDir, 'viewer', 'package.json'));
export const { chromium } = require('playwright-core');

const children = new Set();

// Starts `argv`; stdout and stderr are collected (child.out(), child.err()) and also appended to
// `logFile`. Every child is sent SIGTERM (then SIGKILL) by stopAll(), also on an exception.
export function start(argv, logFile, env = {}) {
  const child = spawn(argv[0], argv.slice(1), {
    env: { ...process.env, ...env },
    stdio: ['ignore', 'pipe', 'pipe'],
  });
  let out = '', err = '';
  const log = logFile ? fs.createWriteStream(logFile) : null;
  child.stdout.on('data', (d) => { out += d; log?.write(d); });
  child.stderr.on('data', (d) => { err += d; log?.write(d); });
  child.exited = new Promise((resolve) => child.on('exit', (code, signal) => {
    children.delete(child);
    resolve({ code, signal });
  }));
  child.out = () => out;
  child.err = () => err;
  child.name = path.basename(argv[0]) + ' ' + (argv[1] || '');
  children.add(child);
  return child;
}

export async function stop(child, timeoutMs = 15000) {
  if (child.exitCode !== null || child.signalCode !== null) return child.exited;
  child.kill('SIGTERM');
  const timer = setTimeout(() => child.kill('SIGKILL'), timeoutMs);
  const result = await child.exited;
  clearTimeout(timer);
  return result;
}

export async function stopAll() {
  await Promise.all([...children].map((c) => stop(c)));
}

// Resolves when `predicate(text)` returns a value for the child's stderr; rejects on timeout or
// when the child exits first.
export function waitForOutput(child, predicate, timeoutMs, what) {
  return new Promise((resolve, reject) => {
    const started = Date.now();
    const poll = setInterval(() => {
      const v = predicate(child.err());
      if (v) {
        clearInterval(poll);
        resolve(v);
      } else if (child.exitCode !== null || child.signalCode !== null) {
        clearInterval(poll);
        reject(new Error(`${child.name} exited (${child.exitCode ?? child.signalCode}) before ` +
                         `${what}:\n${child.err()}`));
      } else if (Date.now() - started > timeoutMs) {
        clearInterval(poll);
        reject(new Error(`no ${what} within ${timeoutMs} ms:\n${child.err()}`));
      }
    }, 100);
  });
}

// The port `mvpctl view` prints ("open http://127.0.0.1:PORT/").
export function viewPort(view, timeoutMs = 30000) {
  return waitForOutput(view, (t) => t.match(/open http:\/\/[0-9.]+:(\d+)\//)?.[1], timeoutMs,
                       'listening line from mvpctl view').then(Number);
}

export function tempDir(prefix) {
  return fs.mkdtempSync(path.join(os.tmpdir(), prefix));
}

// A copy of config/examples/demo.yaml in `dir` with absolute paths, DDS domain `domain`, camera
// previews on (the shipped demo leaves them off) and the daemon's HTTP endpoints on a free port.
export function demoRigWithPreviews(dir, domain) {
  const examples = path.join(sourceDir, 'config', 'examples');
  let text = fs.readFileSync(path.join(examples, 'demo.yaml'), 'utf8');
  const replace = (from, to) => {
    if (!text.includes(from)) throw new Error(`demo.yaml no longer contains '${from}'`);
    text = text.split(from).join(to);
  };
  replace('file: synthetic-5cam.yaml', `file: ${examples}/synthetic-5cam.yaml`);
  replace('model_config: models/', `model_config: ${examples}/models/`);
  replace('checkpoint: models/', `checkpoint: ${examples}/models/`);
  replace('  domain: 0\n', `  domain: ${domain}\n`);
  if (!/\nservice:\n/.test(text)) throw new Error('demo.yaml has no service section');
  // The service section is the file's last one: the preview map goes at its end, and the
  // daemon's HTTP endpoints on any free port (the default 9464 may be taken by another test).
  text = text.trimEnd() + '\n  preview: {enabled: true, rate_hz: 2, width: 320, quality: 70}\n' +
         '  http: {listen: "127.0.0.1:0"}\n';
  const file = path.join(dir, 'demo-preview.yaml');
  fs.writeFileSync(file, text);
  return file;
}

// Headless Debian chromium. Flags as docs/viewer.md says: no sandbox when root (no user
// namespaces for it here), no GPU (WebGL 2 through SwiftShader), nothing fetched in the
// background.
export async function launchChromium(userDataDir) {
  const args = ['--disable-gpu', '--enable-unsafe-swiftshader', '--disable-background-networking',
                '--disable-component-update', '--disable-sync', '--no-first-run',
                '--disable-dev-shm-usage'];
  if (process.getuid && process.getuid() === 0) args.push('--no-sandbox');
  return chromium.launchPersistentContext(userDataDir, {
    executablePath: process.env.MVPD_CHROMIUM || '/usr/bin/chromium',
    headless: true,
    args,
    viewport: { width: 1600, height: 1000 },
  });
}

// Counts requests that leave `origin` and aborts them: the page must work offline.
export async function confineToOrigin(context, origin) {
  const foreign = [];
  await context.route('**/*', (route) => {
    const url = route.request().url();
    if (url.startsWith(origin) || url.startsWith('data:') || url.startsWith('blob:')) {
      return route.continue();
    }
    foreign.push(url);
    return route.abort();
  });
  return foreign;
}

export function rssKiB(pid) {
  const m = fs.readFileSync(`/proc/${pid}/status`, 'utf8').match(/VmRSS:\s+(\d+) kB/);
  return m ? Number(m[1]) : NaN;
}
