// End-to-end test of the monitor page in headless chromium (tests/web/run.sh runs it).
// Live mode: `bisector live --source replay:SESSION?factor=4 --monitor 127.0.0.1:0` on a small
// synthetic database and session; the page must show the first recognised event with the label
// bisector printed, draw a non-blank 3-D view, and survive an oversized message from a second
// socket (that socket is closed, the stream goes on). A foreign Origin's upgrade is refused.
import { spawn, execFileSync } from 'node:child_process';
import { createRequire } from 'node:module';
import fs from 'node:fs';
import http from 'node:http';
import path from 'node:path';
import { parseArgs } from 'node:util';

const { values: args } = parseArgs({ options: { build: { type: 'string' }, bin: { type: 'string' }, chromium: { type: 'string' }, root: { type: 'string' } } });
const require = createRequire(path.join(args.root, 'web', 'package.json'));
const puppeteer = require('puppeteer-core');

let passed = 0, failed = 0;
function check(name, ok, detail = '') {
  if (ok) { passed++; console.log(`ok - ${name}`); } else { failed++; console.log(`not ok - ${name} ${detail}`); }
}
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

// ---- data: a small database and a continuous session, made once per build tree ----
const work = path.join(args.build, 'tests', 'web');
const data = path.join(work, 'data');
fs.mkdirSync(work, { recursive: true });
function bisector(...a) { return execFileSync(args.bin, a, { encoding: 'utf8', stdio: ['ignore', 'pipe', 'pipe'], maxBuffer: 64 << 20 }); }
if (!fs.existsSync(path.join(data, 'ready'))) {
  fs.rmSync(data, { recursive: true, force: true });
  console.log('# making the test data (once per build tree)');
  bisector('synth', '--out', path.join(data, 'clips'), '--clips', '185', '--rate', '30', '--seed', '3');
  const rows = fs.readFileSync(path.join(data, 'clips', 'manifest.tsv'), 'utf8').trim().split('\n').map((l) => l.split('\t'));
  const clips = rows.filter((c) => c[3] === 'box').map((c) => path.join(data, 'clips', c[1]));
  bisector('index', ...clips, '-o', path.join(data, 'interactions.db'), '--methods', 'multi_pfh', '--rate', '10');
  bisector('synth', '--continuous', '--out', path.join(data, 'continuous'), '--sessions', '1', '--interactions', '3', '--object', 'box', '--seed', '1003');
  fs.writeFileSync(path.join(data, 'ready'), '');
}
const session = fs.readdirSync(path.join(data, 'continuous')).filter((f) => f.endsWith('.bsn')).map((f) => path.join(data, 'continuous', f))[0];
const db = path.join(work, 'live.db');
fs.copyFileSync(path.join(data, 'interactions.db'), db);

// ---- the live run ----
function startLive() {
  const p = spawn(args.bin, ['live', '--source', `replay:${session}?factor=4`, '--db', db, '--monitor', '127.0.0.1:0'], { stdio: ['ignore', 'pipe', 'pipe'] });
  const out = { stdout: '', stderr: '', exited: null };
  p.stdout.on('data', (d) => { out.stdout += d; });
  p.stderr.on('data', (d) => { out.stderr += d; });
  p.on('exit', (code) => { out.exited = code; });
  return { p, out };
}
async function waitFor(fn, ms, what) {
  const t0 = Date.now();
  while (Date.now() - t0 < ms) {
    const v = fn();
    if (v) return v;
    await sleep(50);
  }
  throw new Error(`timed out waiting for ${what}`);
}

function upgrade(port, origin) {
  return new Promise((resolve, reject) => {
    const req = http.request({ host: '127.0.0.1', port, path: '/ws', headers: {
      Connection: 'Upgrade', Upgrade: 'websocket', 'Sec-WebSocket-Version': '13', 'Sec-WebSocket-Key': 'dGhlIHNhbXBsZSBub25jZQ==', Origin: origin } });
    req.on('upgrade', (res, socket) => { socket.destroy(); resolve(101); });
    req.on('response', (res) => { res.resume(); resolve(res.statusCode); });
    req.on('error', reject);
    req.end();
  });
}

const live = startLive();
const browser = await puppeteer.launch({
  executablePath: args.chromium, headless: true,
  args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--ignore-gpu-blocklist'],
});
try {
  const m = await waitFor(() => /monitor \(live\): open (http:\/\/127\.0\.0\.1:(\d+)\/)/.exec(live.out.stderr), 60000, 'the monitor URL');
  const url = m[1], port = Number(m[2]);
  check('the server printed the port it got', port > 0, url);

  check('a WebSocket upgrade from a foreign Origin is refused', (await upgrade(port, 'http://evil.example')) === 403);
  check('the same Origin is accepted', (await upgrade(port, `http://127.0.0.1:${port}`)) === 101);

  const page = await browser.newPage();
  await page.setViewport({ width: 1280, height: 760 });
  const errors = [];
  page.on('pageerror', (e) => errors.push(String(e)));
  await page.goto(url, { waitUntil: 'load' });
  await page.waitForFunction(() => document.getElementById('mode').textContent === 'live', { timeout: 30000 });
  check('the page connected in live mode', true);

  // An oversized message from a second socket of the page's origin: closed with 1009, the
  // stream of the first goes on.
  const closeCode = await page.evaluate(() => new Promise((resolve) => {
    const ws = new WebSocket(`ws://${location.host}/ws`);
    ws.onopen = () => ws.send('x'.repeat(10000));
    ws.onclose = (e) => resolve(e.code);
    setTimeout(() => resolve(-1), 10000);
  }));
  check('an oversized message closes that connection (1009)', closeCode === 1009, `code ${closeCode}`);
  const badSchema = await page.evaluate(() => new Promise((resolve) => {
    const ws = new WebSocket(`ws://${location.host}/ws`);
    ws.onopen = () => ws.send(JSON.stringify({ type: 'set_level', level: 99 }));
    ws.onclose = (e) => resolve([e.code, e.reason]);
    setTimeout(() => resolve([-1, '']), 10000);
  }));
  check('a message outside the schema closes that connection (1008)', badSchema[0] === 1008 && /0\.\.4/.test(badSchema[1]), JSON.stringify(badSchema));

  await page.waitForSelector('#events .event', { timeout: 180000 });
  const pageLabel = await page.$eval('#events .event', (e) => e.dataset.label);
  // bisector's console line per event: "[   12.34 s] LABEL  start - end s  (object ...".
  const first = await waitFor(() => /^\[\s*[\d.]+ s\] (\S+)/m.exec(live.out.stdout), 30000, 'bisector printing the event');
  check('the page shows the first recognised event with the label bisector printed', pageLabel === first[1], `page "${pageLabel}", bisector "${first[1]}"`);
  check('the pipeline went on after the bad messages (an event came after them)', live.out.exited === null || live.out.exited === 0);

  // The 3-D view is drawn: its pixels vary.
  const spread = await page.evaluate(() => {
    const c = document.getElementById('scene');
    const t = document.createElement('canvas');
    t.width = 160; t.height = 100;
    const g = t.getContext('2d');
    g.drawImage(c, 0, 0, t.width, t.height);
    const d = g.getImageData(0, 0, t.width, t.height).data;
    const seen = new Set();
    for (let i = 0; i < d.length; i += 4) seen.add((d[i] << 16) | (d[i + 1] << 8) | d[i + 2]);
    return seen.size;
  });
  check('the 3-D canvas is not blank (distinct colours)', spread > 20, `${spread} colours`);
  const bars = await page.$$eval('#bars .bar', (b) => b.map((e) => [e.dataset.label, e.dataset.score]));
  const barLabels = bars.map((b) => b[0]);
  check('a bar per class, each once, the first event\'s class among them',
    bars.length > 1 && new Set(barLabels).size === bars.length && barLabels.includes(pageLabel), JSON.stringify(bars));
  check('the bars carry each class\'s current distance / threshold', bars.some((b) => b[1] !== '' && Number(b[1]) >= 0), JSON.stringify(bars));
  const parts = await page.$$eval('#parts span', (p) => p.map((e) => e.dataset.status));
  const known = new Set(['ok', 'distorted', 'held', 'out_of_range', 'missing', 'invalid']);
  check('every part\'s sensor state is listed by name', parts.length === 15 && parts.every((p) => known.has(p)), JSON.stringify(parts));
  const shots = process.env.BISECTOR_SCREENSHOT_DIR || work;
  fs.mkdirSync(shots, { recursive: true });
  await page.screenshot({ path: path.join(shots, 'monitor-live.png') });
  check('a screenshot was taken', fs.statSync(path.join(shots, 'monitor-live.png')).size > 10000);
  check('no script errors on the page', errors.length === 0, errors.join('; '));
  await waitFor(() => live.out.exited !== null, 300000, 'the live run to end');
  check('the live run ended cleanly', live.out.exited === 0, `exit ${live.out.exited}: ${live.out.stderr.slice(-1500)}`);
} catch (e) {
  check('the live run', false, `${e.stack}\n--- bisector stderr:\n${live.out.stderr.slice(-2000)}`);
} finally {
  if (live.out.exited === null) live.p.kill('SIGTERM');
}

function startView(...a) {
  const p = spawn(args.bin, ['view', ...a, '--monitor', '127.0.0.1:0'], { stdio: ['ignore', 'pipe', 'pipe'] });
  const out = { stdout: '', stderr: '', exited: null };
  p.stdout.on('data', (d) => { out.stdout += d; });
  p.stderr.on('data', (d) => { out.stderr += d; });
  p.on('exit', (code) => { out.exited = code; });
  return { p, out };
}
async function openMode(proc, mode) {
  const m = await waitFor(() => new RegExp(`monitor \\(${mode}\\): open (http://127\\.0\\.0\\.1:\\d+/)`).exec(proc.out.stderr) || (proc.out.exited !== null && proc.out), 120000, `the ${mode} URL`);
  if (!m[1]) throw new Error(`bisector view exited: ${proc.out.stderr.slice(-1500)}`);
  const page = await browser.newPage();
  await page.setViewport({ width: 1280, height: 760 });
  const errors = [];
  page.on('pageerror', (e) => errors.push(String(e)));
  await page.goto(m[1], { waitUntil: 'load' });
  await page.waitForFunction(() => window.bisectorMonitor && (window.bisectorMonitor.ready || window.bisectorMonitor.error), { timeout: 60000 });
  const err = await page.evaluate(() => window.bisectorMonitor.error || '');
  if (err) throw new Error(`the ${mode} page failed: ${err}`);
  return { page, errors };
}
const shots = process.env.BISECTOR_SCREENSHOT_DIR || work;

// ---- viewer: play, pause, label a range, the IBS under the cursor ----
const viewed = path.join(work, 'view.bsn');
fs.copyFileSync(session, viewed);
const view = startView(viewed, '--db', db);
try {
  const { page, errors } = await openMode(view, 'viewer');
  check('the viewer opened the session', (await page.$eval('#mode', (e) => e.textContent)) === 'viewer');
  const segs = await page.$$eval('#timeline .seg', (s) => s.length);
  check('the timeline shows the labelled segments', segs > 0, `${segs} segments`);
  const t0 = await page.evaluate(() => window.bisectorMonitor.player.t);
  await page.click('#play');
  await sleep(1500);
  await page.click('#play');
  const t1 = await page.evaluate(() => window.bisectorMonitor.player.t);
  await sleep(500);
  const t2 = await page.evaluate(() => window.bisectorMonitor.player.t);
  check('play moves the time, pause stops it', t1 - t0 > 0.5 && t2 === t1, `t ${t0} -> ${t1} -> ${t2}`);

  await page.$eval('#range-start', (e) => { e.value = '1.25'; });
  await page.$eval('#range-end', (e) => { e.value = '2.5'; });
  await page.$eval('#range-label', (e) => { e.value = 'e2e_label'; });
  await page.click('#label-btn');
  await page.waitForFunction(() => /written/.test(document.getElementById('label-status').textContent), { timeout: 15000 });
  const listed = execFileSync(args.bin, ['annotate', viewed, '--list'], { encoding: 'utf8' });
  check("the labelled range is in the session file's segments", /\s1\.250\s+2\.500\s+e2e_label/.test(listed), listed);

  // The IBS of a frame inside the first segment (the body is near the object there).
  await page.evaluate(() => {
    const s = document.querySelector('#timeline .seg');
    const p = window.bisectorMonitor.player;
    p.seek(p.t0 + ((parseFloat(s.style.left) + parseFloat(s.style.width.match(/calc\(([\d.]+)%/)[1])) / 200) * (p.t1 - p.t0));
  });
  await page.click('#ibs-btn');
  await page.waitForFunction(() => /faces|no IBS|Error/.test(document.getElementById('ibs-status').textContent), { timeout: 60000 });
  const ibs = await page.$eval('#ibs-status', (e) => e.textContent);
  check('the IBS of the frame under the cursor is computed and shown', /^\d+ faces/.test(ibs) && !/^0 faces/.test(ibs), ibs);
  await page.waitForFunction(() => document.querySelectorAll('#timeline .evt').length > 0, { timeout: 240000 }).catch(() => {});
  check('the recognised events show on the timeline', (await page.$$eval('#timeline .evt', (e) => e.length)) > 0);
  await page.screenshot({ path: path.join(shots, 'monitor-viewer.png') });
  check('no script errors in the viewer', errors.length === 0, errors.join('; '));
} catch (e) {
  check('the viewer', false, `${e.stack}\n--- bisector stderr:\n${view.out.stderr.slice(-2000)}`);
} finally {
  view.p.kill('SIGTERM');
}

// ---- review: play a logged interaction, promote it, reject another ----
const clipsIn = () => Number(/^clips\s+(\d+)/m.exec(execFileSync(args.bin, ['info', db], { encoding: 'utf8' }))[1]);
const review = startView('--db', db);
try {
  // The live run may have logged a single interaction: a second pass over the session (as fast
  // as it goes) logs them again as new entries, so that one can be promoted and another rejected.
  bisector('live', '--source', `replay:${session}?factor=0`, '--db', db);
  const before = clipsIn();
  const { page, errors } = await openMode(review, 'review');
  const rows = await page.$$eval('#log tr', (r) => r.length);
  check('the review lists the logged interactions', rows > 0, `${rows} rows`);
  const row = await page.$('#log tr:not(.done)');
  const id = await row.evaluate((r) => r.dataset.id);
  await row.$eval('.play-log', (b) => b.click());
  await page.waitForFunction(() => window.bisectorMonitor.player.frames.length > 0, { timeout: 30000 });
  // It plays from a second before the interaction (times relative to its start, so negative at
  // first): playing means the time moves on from where it began.
  const began = await page.evaluate(() => window.bisectorMonitor.player.t0);
  const moved = await page
    .waitForFunction((t0) => window.bisectorMonitor.player.t > t0 + 0.3, { timeout: 30000 }, began)
    .then(() => true, () => false);
  check('a logged interaction plays from its recording', moved,
        `t0 ${began}, t ${await page.evaluate(() => window.bisectorMonitor.player.t)}`);
  await page.screenshot({ path: path.join(shots, 'monitor-review.png') });
  await row.$eval('.promote', (b) => b.click());
  await page.waitForFunction(() => /is now clip/.test(document.getElementById('review-status').textContent), { timeout: 30000 });
  const after = clipsIn();
  check('promoting adds one clip to the database (bisector info)', after === before + 1, `${before} -> ${after}`);
  const log = execFileSync(args.bin, ['db', 'list-log', '--db', db], { encoding: 'utf8' });
  const line = log.split('\n').find((l) => l.trim().startsWith(`${id} `));
  check('the log entry is marked promoted, as db promote marks it', line && !/\s-\s+replay:/.test(line), line);

  // Reject another: the database records it exactly as `bisector db reject ID --reason R` does.
  const rejectedIn = () => Number(/(\d+) rejected/.exec(execFileSync(args.bin, ['info', db], { encoding: 'utf8' }))[1]);
  const rejBefore = rejectedIn();
  const other = await page.$('#log tr[data-state="logged"]');
  check('another logged interaction is left to reject', other !== null, `${rows} rows`);
  const rid = await other.evaluate((r) => r.dataset.id);
  await page.type('#reject-reason', 'no contact, e2e');
  await other.$eval('.reject', (b) => b.click());
  await page.waitForFunction(() => /rejected/.test(document.getElementById('review-status').textContent), { timeout: 30000 });
  const rowState = await page.$eval(`#log tr[data-id="${rid}"]`, (r) => [r.dataset.state, r.querySelector('.reject').disabled, r.querySelector('.promote').disabled]);
  check('the row shows it rejected (neither button left)', rowState[0] === 'rejected' && rowState[1] && rowState[2], JSON.stringify(rowState));
  check('rejecting counts one more rejected entry (bisector info)', rejectedIn() === rejBefore + 1, `${rejBefore} -> ${rejectedIn()}`);
  const rej = execFileSync(args.bin, ['db', 'list-log', '--state', 'rejected', '--db', db], { encoding: 'utf8' });
  const rline = rej.split('\n').find((l) => l.trim().startsWith(`${rid} `));
  check('db list-log --state rejected lists it with the reason', rline && /\srejected\s/.test(rline) && /\(rejected: no contact, e2e\)/.test(rline), rej);
  check('the promoted entry is not listed as rejected', !rej.split('\n').some((l) => l.trim().startsWith(`${id} `)));
  check('no script errors in the review', errors.length === 0, errors.join('; '));
} catch (e) {
  check('the review', false, `${e.stack}\n--- bisector stderr:\n${review.out.stderr.slice(-2000)}`);
} finally {
  review.p.kill('SIGTERM');
  await browser.close();
}
console.log(`${passed} passed, ${failed} failed`);
process.exit(failed ? 1 : 0);
