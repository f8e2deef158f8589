// The 3-D view: body cylinders coloured by sensor status, the object mesh, the IBS.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

// Body cylinders by sensor state (PART_STATUS); a part without a pose keeps its last place.
export const STATUS_COLOUR = { ok: 0x9fb4cc, distorted: 0xf0b030, held: 0xe8e070, out_of_range: 0xb070e0, missing: 0xff5a4a, invalid: 0xff5a4a };
// A colour per body region: the golden-angle hue walk keeps neighbours apart at any level.
function regionColour(r) {
  const c = new THREE.Color();
  c.setHSL(((r * 137.508) % 360) / 360, 0.65, 0.55);
  return c;
}

export class Scene {
  constructor(canvas) {
    this.renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(window.devicePixelRatio || 1);
    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(0x14171c);
    this.camera = new THREE.PerspectiveCamera(45, 1, 0.01, 100);
    this.camera.up.set(0, 0, 1);
    this.camera.position.set(3, -3, 2);
    this.controls = new OrbitControls(this.camera, canvas);
    this.controls.target.set(0, 0, 1);
    this.scene.add(new THREE.HemisphereLight(0xffffff, 0x303040, 2.2));
    const sun = new THREE.DirectionalLight(0xffffff, 1.5);
    sun.position.set(2, -3, 5);
    this.scene.add(sun);
    const grid = new THREE.GridHelper(6, 12, 0x39424f, 0x262c35);
    grid.rotation.x = Math.PI / 2;
    this.scene.add(grid);
    this.bones = [];
    this.object = new THREE.Group();
    this.scene.add(this.object);
    this.ibs = null;
    this.framed = false;
    new ResizeObserver(() => this.resize()).observe(canvas);
    this.resize();
    const loop = () => { this.controls.update(); this.renderer.render(this.scene, this.camera); requestAnimationFrame(loop); };
    loop();
  }
  resize() {
    const c = this.renderer.domElement;
    const w = c.clientWidth || 800, h = c.clientHeight || 600;
    this.renderer.setSize(w, h, false);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
  }
  setRig(rig) {
    for (const b of this.bones) this.scene.remove(b);
    this.bones = rig.bones.map((b) => {
      const g = new THREE.CylinderGeometry(b.radius, b.radius, b.length, 20);
      g.translate(0, b.length / 2, 0); // the bone runs along its local +y from its origin
      const m = new THREE.Mesh(g, new THREE.MeshStandardMaterial({ color: STATUS_COLOUR.ok, roughness: 0.7 }));
      m.visible = false;
      this.scene.add(m);
      return m;
    });
  }
  setMesh(mesh) {
    this.object.clear();
    const g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.BufferAttribute(mesh.vertices, 3));
    g.setIndex(new THREE.BufferAttribute(mesh.faces, 1));
    g.computeVertexNormals();
    this.object.add(new THREE.Mesh(g, new THREE.MeshStandardMaterial({ color: 0xc8a878, roughness: 0.8, side: THREE.DoubleSide })));
    this.object.visible = false;
  }
  setPoses(parts) {
    const place = (obj, part) => {
      obj.visible = true;
      obj.position.set(part.p[0], part.p[1], part.p[2]);
      obj.quaternion.set(part.q[1], part.q[2], part.q[3], part.q[0]);
    };
    this.bones.forEach((m, i) => {
      const part = parts[i];
      m.material.color.setHex(STATUS_COLOUR[part.status] ?? STATUS_COLOUR.missing);
      if (part.ok) place(m, part);
    });
    const obj = parts[this.bones.length];
    if (obj && obj.ok) place(this.object, obj);
    // The camera follows the torso (its orbit around it is the user's).
    if (parts[1] && parts[1].ok) {
      const t = new THREE.Vector3(parts[1].p[0], parts[1].p[1], parts[1].p[2]);
      if (!this.framed) {
        this.controls.target.copy(t);
        this.camera.position.set(t.x + 2.6, t.y - 2.6, t.z + 1.2);
        this.framed = true;
      } else {
        const d = t.clone().sub(this.controls.target);
        this.controls.target.add(d);
        this.camera.position.add(d);
      }
    }
  }
  setIbs(ibs) {
    if (this.ibs) { this.scene.remove(this.ibs); this.ibs.geometry.dispose(); }
    const nf = ibs.faces.length / 3;
    const pos = new Float32Array(nf * 9), col = new Float32Array(nf * 9);
    for (let f = 0; f < nf; f++) {
      const c = regionColour(ibs.region[f]);
      for (let k = 0; k < 3; k++) {
        const v = ibs.faces[f * 3 + k];
        pos.set(ibs.vertices.subarray(v * 3, v * 3 + 3), f * 9 + k * 3);
        col.set([c.r, c.g, c.b], f * 9 + k * 3);
      }
    }
    const g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.BufferAttribute(pos, 3));
    g.setAttribute('color', new THREE.BufferAttribute(col, 3));
    g.computeVertexNormals();
    this.ibs = new THREE.Mesh(g, new THREE.MeshBasicMaterial({ vertexColors: true, side: THREE.DoubleSide, transparent: true, opacity: 0.55, depthWrite: false }));
    this.scene.add(this.ibs);
  }
}
