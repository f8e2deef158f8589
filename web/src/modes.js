// The viewer (one session) and review (the interaction log) modes: the page's /api/ calls.
import { decodeBinary } from './protocol.js';
import { Player, splitPoses } from './player.js';

const $ = (id) => document.getElementById(id);

async function get(path, binary = false) {
  const r = await fetch(path, { cache: 'no-store' });
  if (!r.ok) throw new Error(`${path}: ${r.status} ${(await r.text()).slice(0, 200)}`);
  return binary ? r.arrayBuffer() : r.json();
}
async function post(path, body) {
  const r = await fetch(path, { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify(body) });
  const j = await r.json().catch(() => ({}));
  if (!r.ok) throw new Error(j.error || `${path}: ${r.status}`);
  return j;
}

function player(scene) {
  $('player').hidden = false;
  return new Player(scene, { play: $('play'), speed: $('speed'), time: $('vtime'), timeline: $('timeline'), cursor: $('tl-cursor'), range: $('tl-range') });
}

function list(el, items, fmt) {
  el.replaceChildren(...items.map((x) => { const li = document.createElement('li'); li.textContent = fmt(x); li.dataset.label = x.label; return li; }));
}

export async function startViewer(scene, state) {
  $('viewer-panel').hidden = false;
  const p = player(scene);
  state.player = p;
  const info = await get('/api/session');
  p.load(splitPoses(await get('/api/frames', true)), 0, info.duration);
  const segs = (a) => {
    p.marks(a, 'seg');
    list($('segments'), a, (s) => `${s.label} ${s.start.toFixed(2)}–${s.end.toFixed(2)} s`);
  };
  const events = (e) => {
    p.marks(e, 'evt');
    list($('vevents'), e, (s) => `${s.label} ${s.start.toFixed(2)}–${s.end.toFixed(2)} s (score ${s.score.toFixed(2)})`);
  };
  segs(info.annotations);
  if (info.events) events(info.events);
  else $('vevents').firstElementChild.textContent = info.events_pending ? 'recognising…' : 'no database given (bisector view SESSION --db DB)';
  state.onEvents = (m) => (m.error ? ($('vevents').firstElementChild.textContent = m.error) : events(m.events));

  const rs = $('range-start'), re = $('range-end');
  const showRange = () => p.range(Number(rs.value), Number(re.value));
  rs.oninput = re.oninput = showRange;
  $('mark-start').onclick = () => { rs.value = p.t.toFixed(2); showRange(); };
  $('mark-end').onclick = () => { re.value = p.t.toFixed(2); showRange(); };
  $('label-btn').onclick = async () => {
    try {
      const r = await post('/api/annotate', { start: Number(rs.value), end: Number(re.value), label: $('range-label').value });
      segs(r.annotations);
      $('label-status').textContent = `segment #${r.id} written`;
    } catch (e) { $('label-status').textContent = String(e.message); }
  };
  $('ibs-btn').onclick = async () => {
    $('ibs-status').textContent = 'computing…';
    try {
      const m = decodeBinary(await get(`/api/ibs?t=${p.t.toFixed(3)}&level=${$('level').value}`, true));
      scene.setIbs(m);
      $('ibs-status').textContent = `${m.faces.length / 3} faces at ${m.time.toFixed(2)} s`;
    } catch (e) { $('ibs-status').textContent = String(e.message); }
  };
}

export async function startReview(scene, state) {
  $('review-panel').hidden = false;
  const p = player(scene);
  state.player = p;
  let classes = [];
  const refresh = async () => {
    const r = await get('/api/log');
    classes = r.classes;
    const rows = r.log.map((e) => {
      const tr = document.createElement('tr');
      tr.dataset.id = e.id;
      tr.dataset.state = e.state;
      if (e.state !== 'logged') tr.className = `done ${e.state}`;
      const td = (...kids) => { const c = document.createElement('td'); c.append(...kids); return c; };
      const sel = document.createElement('select');
      for (const c of new Set([e.label, ...classes])) { const o = document.createElement('option'); o.value = o.textContent = c; sel.append(o); }
      const playBtn = document.createElement('button');
      playBtn.textContent = 'play';
      playBtn.className = 'play-log';
      playBtn.disabled = !e.playable;
      playBtn.title = e.playable ? e.source : `its recording is not here (${e.source})`;
      playBtn.onclick = async () => {
        for (const x of document.querySelectorAll('#log tr')) x.classList.remove('current');
        tr.classList.add('current');
        scene.setRig(await get(`/api/log/rig?id=${e.id}`));
        try { scene.setMesh(decodeBinary(await get(`/api/log/mesh?id=${e.id}`, true))); } catch (err) { /* no object */ }
        p.load(splitPoses(await get(`/api/log/frames?id=${e.id}`, true)));
        p.marks([{ start: 0, end: e.end - e.start, label: e.label }], 'evt');
        p.play();
      };
      const promote = document.createElement('button');
      promote.className = 'promote';
      promote.textContent = e.promoted_clip !== null ? `clip ${e.promoted_clip}` : 'promote';
      promote.disabled = e.state !== 'logged';
      promote.onclick = async () => {
        try {
          const r2 = await post('/api/promote', { id: e.id, label: sel.value });
          $('review-status').textContent = `interaction ${r2.id} is now clip ${r2.clip} (${r2.label})`;
          await refresh();
        } catch (err) { $('review-status').textContent = String(err.message); }
      };
      const reject = document.createElement('button');
      reject.className = 'reject';
      reject.textContent = e.state === 'rejected' ? 'rejected' : 'reject';
      reject.disabled = e.state !== 'logged';
      reject.title = e.state === 'rejected'
        ? `rejected${e.reject_reason ? `: ${e.reject_reason}` : ''}`
        : 'record that it is not what it was recognised as (bisector db reject), with the reason above';
      reject.onclick = async () => {
        try {
          const r2 = await post('/api/reject', { id: e.id, reason: $('reject-reason').value });
          $('review-status').textContent = `interaction ${r2.id} rejected${r2.reason ? ` (${r2.reason})` : ''}`;
          await refresh();
        } catch (err) { $('review-status').textContent = String(err.message); }
      };
      const what = document.createElement('div');
      const b = document.createElement('b');
      b.textContent = `#${e.id} ${e.label}`;
      const small = document.createElement('div');
      small.className = 'status';
      small.textContent = `${(e.end - e.start).toFixed(1)} s, distance ${e.score.toPrecision(3)}`
        + (e.state === 'rejected' ? `, rejected${e.reject_reason ? `: ${e.reject_reason}` : ''}` : '');
      what.append(b, small);
      const actions = document.createElement('div');
      actions.className = 'actions';
      actions.append(playBtn, sel, promote, reject);
      tr.append(td(what), td(actions));
      return tr;
    });
    $('log').replaceChildren(...rows);
    if (!rows.length) $('review-status').textContent = 'the interaction log is empty';
  };
  await refresh();
}
