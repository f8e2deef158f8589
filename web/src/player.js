// Playback of recorded poses (viewer and review modes): play, pause, speed, seek on a
// timeline with labelled segments and recognised events.
import { decodeBinary } from './protocol.js';

const POSES_BYTES = 460; // one poses frame (docs/monitor.md)

export function splitPoses(buf) {
  const frames = [];
  for (let o = 0; o + POSES_BYTES <= buf.byteLength; o += POSES_BYTES) frames.push(decodeBinary(buf.slice(o, o + POSES_BYTES)));
  return frames;
}

export class Player {
  constructor(scene, els) {
    this.scene = scene;
    this.els = els;
    this.frames = [];
    this.t = 0;
    this.t0 = 0;
    this.t1 = 0;
    this.playing = false;
    this.onFrame = null;
    els.play.onclick = () => (this.playing ? this.pause() : this.play());
    els.timeline.onclick = (ev) => {
      const r = els.timeline.getBoundingClientRect();
      this.seek(this.t0 + ((ev.clientX - r.left) / r.width) * (this.t1 - this.t0));
    };
    let last = performance.now();
    const loop = (now) => {
      const dt = (now - last) / 1000;
      last = now;
      if (this.playing) {
        this.t += dt * Number(els.speed.value);
        if (this.t >= this.t1) { this.t = this.t1; this.pause(); }
        this.show();
      }
      requestAnimationFrame(loop);
    };
    requestAnimationFrame(loop);
  }
  load(frames, t0, t1) {
    this.frames = frames;
    this.t0 = t0 ?? (frames.length ? frames[0].time : 0);
    this.t1 = t1 ?? (frames.length ? frames[frames.length - 1].time : 0);
    this.pause();
    this.seek(this.t0);
  }
  play() { if (this.t >= this.t1) this.t = this.t0; this.playing = true; this.els.play.textContent = 'pause'; }
  pause() { this.playing = false; this.els.play.textContent = 'play'; }
  seek(t) { this.t = Math.min(this.t1, Math.max(this.t0, t)); this.show(); }
  x(t) { return `${(100 * (t - this.t0)) / Math.max(1e-9, this.t1 - this.t0)}%`; }
  frameAt(t) {
    const f = this.frames;
    if (!f.length) return null;
    let lo = 0, hi = f.length - 1;
    while (lo < hi) { const mid = (lo + hi) >> 1; if (f[mid].time < t) lo = mid + 1; else hi = mid; }
    return f[lo];
  }
  show() {
    const f = this.frameAt(this.t);
    if (f) this.scene.setPoses(f.parts);
    this.els.time.textContent = `${this.t.toFixed(2)} s`;
    this.els.cursor.style.left = this.x(this.t);
    if (this.onFrame) this.onFrame(this.t);
  }
  /// Blocks on the timeline: [{start, end, label}], class 'seg' (top row) or 'evt' (bottom row).
  marks(items, cls) {
    for (const old of this.els.timeline.querySelectorAll(`.${cls}`)) old.remove();
    for (const m of items) {
      const d = document.createElement('div');
      d.className = cls;
      d.dataset.label = m.label;
      d.style.left = this.x(m.start);
      d.style.width = `calc(${this.x(m.end)} - ${this.x(m.start)})`;
      d.textContent = m.label;
      d.title = `${m.label} ${m.start.toFixed(2)}–${m.end.toFixed(2)} s`;
      this.els.timeline.append(d);
    }
  }
  range(a, b) {
    const r = this.els.range;
    if (!(b > a)) { r.style.width = '0'; return; }
    r.style.left = this.x(a);
    r.style.width = `calc(${this.x(b)} - ${this.x(a)})`;
  }
}
