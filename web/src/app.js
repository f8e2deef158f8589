// The bisector monitor page: the live mode's stream from /ws (docs/monitor.md).
import { decodeBinary, SCHEMA } from './protocol.js';
import { Scene } from './scene.js';
import { startReview, startViewer } from './modes.js';

const $ = (id) => document.getElementById(id);
// The token came in the URL once; the server's cookie carries it from now on.
if (location.search.includes('token=')) history.replaceState(null, '', location.pathname);

const scene = new Scene($('scene'));
const state = { events: [], clientDropped: 0, badFrames: 0 };
window.bisectorMonitor = state; // read by the browser test

function text(el, s) { el.textContent = s; }
const fmt = (x, d = 2) => (x === null || x === undefined || !isFinite(x) ? '–' : Number(x).toFixed(d));

// Per class, its best alignment ending now: distance / threshold (null: none of its templates
// aligns yet).
function showBars(classes) {
  const box = $('bars');
  box.replaceChildren();
  for (const c of classes) {
    const row = document.createElement('div');
    row.className = 'bar' + (c.score === null ? ' stale' : '');
    row.dataset.label = c.label;
    row.dataset.score = c.score === null ? '' : String(c.score);
    row.title = c.score === null ? `${c.label}: no alignment yet (threshold ${fmt(c.threshold, 3)})`
      : `${c.label}: distance ${fmt(c.distance, 3)} against threshold ${fmt(c.threshold, 3)} (clip ${c.clip})`;
    const name = document.createElement('span');
    text(name, c.label);
    const track = document.createElement('div');
    track.className = 'track';
    const fill = document.createElement('div');
    fill.className = 'fill' + (c.score !== null && c.score < 1 ? ' under' : '');
    // Half the track is the class's threshold: distance / threshold = 1.
    fill.style.width = `${Math.min(100, 50 * Math.max(0, c.score))}%`;
    const limit = document.createElement('div');
    limit.className = 'limit';
    track.append(fill, limit);
    const v = document.createElement('span');
    text(v, fmt(c.score));
    row.append(name, track, v);
    box.append(row);
  }
}

function showHealth(t) {
  const c = t.counters, r = t.rates || {};
  const rows = [
    ['samples', c.samples], ['samples/s', fmt(r.samples_hz, 0)], ['frames/s', fmt(r.frames_hz, 0)],
    ['features/s', fmt(r.features_hz, 1)], ['invalid frames', c.invalid_frames], ['rejected poses', c.rejected_poses],
    ['held poses', c.held_poses], ['dropped (pipeline)', c.dropped], ['device drops', c.device_dropped_frames],
    ['resyncs', c.resyncs], ['feature latency p50 / p99 ms', `${fmt(c.feature_latency.p50_ms, 0)} / ${fmt(c.feature_latency.p99_ms, 0)}`],
    ['event latency p50 ms', fmt(c.event_latency.p50_ms, 0)], ['frames lost by this page', state.clientDropped],
  ];
  const table = $('health');
  table.replaceChildren(...rows.map(([k, v]) => {
    const tr = document.createElement('tr');
    const a = document.createElement('td'), b = document.createElement('td');
    text(a, k); text(b, String(v));
    tr.append(a, b);
    return tr;
  }));
}

function showParts(parts, names) {
  const box = $('parts');
  box.replaceChildren(...parts.map((s, i) => {
    const d = document.createElement('span');
    d.className = s === 'ok' ? 'ok' : s === 'distorted' || s === 'held' ? 'warn' : 'bad';
    d.dataset.status = s;
    text(d, `${names[i] || 'object'}: ${s}`);
    return d;
  }));
}

function addEvent(e) {
  state.events.push(e);
  const li = document.createElement('li');
  li.className = 'event';
  li.dataset.label = e.label;
  const l = document.createElement('span');
  l.className = 'label';
  text(l, e.label);
  const w = document.createElement('span');
  w.className = 'when';
  text(w, ` ${fmt(e.start, 1)}–${fmt(e.end, 1)} s, score ${fmt(e.score)}`);
  li.append(l, w);
  $('events').prepend(li);
}

let boneNames = [];
function onJson(m) {
  switch (m.type) {
    case 'hello':
      text($('mode'), m.mode);
      text($('source'), m.source || '');
      boneNames = m.rig.bones.map((b) => b.name);
      scene.setRig(m.rig);
      if (m.level !== undefined) $('level').value = String(m.level);
      if (state.mode) break; // a reconnection
      state.mode = m.mode;
      if (m.mode === 'live') $('live-panel').hidden = false;
      else $('clock').hidden = true;
      const start = m.mode === 'viewer' ? startViewer : m.mode === 'review' ? startReview : null;
      if (start) start(scene, state).then(() => { state.ready = true; }, (e) => { state.error = String(e); text($('conn'), String(e.message)); });
      else state.ready = true;
      break;
    case 'events':
      if (state.onEvents) state.onEvents(m);
      break;
    case 'tick':
      text($('clock'), `t = ${fmt(m.t, 1)} s`);
      showBars(m.classes);
      showHealth(m);
      showParts(m.parts, boneNames);
      break;
    case 'provisional':
      text($('provisional'), m.label ? `${m.label} (${fmt(m.score)})` : '–');
      break;
    case 'event':
      addEvent(m);
      break;
    case 'client':
      state.clientDropped = m.dropped;
      break;
    case 'end':
      text($('conn'), 'stream ended');
      break;
    default:
      break;
  }
}

function onBinary(buf) {
  let m;
  try { m = decodeBinary(buf); } catch (e) { state.badFrames++; return; }
  if (m.kind === 'poses') scene.setPoses(m.parts);
  else if (m.kind === 'mesh') scene.setMesh(m);
  else if (m.kind === 'ibs') scene.setIbs(m);
}

function connect() {
  const ws = new WebSocket(`ws://${location.host}/ws`);
  ws.binaryType = 'arraybuffer';
  ws.onopen = () => {
    $('conn').className = 'ok';
    text($('conn'), 'connected');
    ws.send(JSON.stringify({ type: 'hello', schema: SCHEMA }));
  };
  ws.onmessage = (ev) => (typeof ev.data === 'string' ? onJson(JSON.parse(ev.data)) : onBinary(ev.data));
  ws.onclose = (ev) => {
    $('conn').className = 'bad';
    text($('conn'), `offline${ev.reason ? ': ' + ev.reason : ''}`);
  };
  $('level').onchange = () => {
    if (state.mode === 'live') ws.send(JSON.stringify({ type: 'set_level', level: Number($('level').value) }));
  };
}
connect();
