// Decoding the monitor's binary frames (docs/monitor.md, schema version 2).
export const SCHEMA = 2;
const MAGIC = 'BSMN';
export const KIND = { poses: 1, ibs: 2, mesh: 3 };
// A part's state (PartStatus): the first three have a pose to draw.
export const PART_STATUS = ['ok', 'missing', 'distorted', 'held', 'out_of_range', 'invalid'];
const HAS_POSE = new Set(['ok', 'distorted', 'held']);

export function decodeBinary(buf) {
  const dv = new DataView(buf);
  if (buf.byteLength < 8) throw new Error('short frame');
  const magic = String.fromCharCode(dv.getUint8(0), dv.getUint8(1), dv.getUint8(2), dv.getUint8(3));
  if (magic !== MAGIC) throw new Error('not a monitor frame');
  const version = dv.getUint16(4, true);
  if (version !== SCHEMA) throw new Error(`schema ${version}, the page speaks ${SCHEMA}`);
  const kind = dv.getUint16(6, true);
  let o = 8;
  if (kind === KIND.poses) {
    const time = dv.getFloat64(o, true); o += 8;
    o += 8; // frame_no
    const n = dv.getUint8(o); o += 1;
    const parts = [];
    for (let i = 0; i < n; i++) {
      const p = [dv.getFloat32(o, true), dv.getFloat32(o + 4, true), dv.getFloat32(o + 8, true)];
      const q = [dv.getFloat32(o + 12, true), dv.getFloat32(o + 16, true), dv.getFloat32(o + 20, true), dv.getFloat32(o + 24, true)];
      const status = PART_STATUS[dv.getUint8(o + 28)] || 'invalid';
      parts.push({ p, q, status, ok: HAS_POSE.has(status) });
      o += 29;
    }
    return { kind: 'poses', time, parts };
  }
  if (kind === KIND.ibs) {
    const time = dv.getFloat64(o, true); o += 16;
    const level = dv.getUint8(o); o += 1;
    const nv = dv.getUint32(o, true), nf = dv.getUint32(o + 4, true); o += 8;
    const vertices = new Float32Array(buf.slice(o, o + nv * 12)); o += nv * 12;
    const faces = new Uint32Array(buf.slice(o, o + nf * 12)); o += nf * 12;
    const region = new Uint8Array(buf.slice(o, o + nf)); o += nf;
    const weight = new Float32Array(buf.slice(o, o + nf * 4));
    return { kind: 'ibs', time, level, vertices, faces, region, weight };
  }
  if (kind === KIND.mesh) {
    const nv = dv.getUint32(o, true), nf = dv.getUint32(o + 4, true); o += 8;
    const vertices = new Float32Array(buf.slice(o, o + nv * 12)); o += nv * 12;
    const faces = new Uint32Array(buf.slice(o, o + nf * 12));
    return { kind: 'mesh', vertices, faces };
  }
  throw new Error(`unknown frame kind ${kind}`);
}
