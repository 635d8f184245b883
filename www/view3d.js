// The 3-D trajectory (three.js, orbit controls). Renders on demand (on change), not in a loop,
// so an idle page costs no CPU.

import * as THREE from './gen/vendor/three/three.module.js';
import { OrbitControls } from './gen/vendor/three/OrbitControls.js';
import { colorOf, COLORS } from './colors.js';

const BG = 0x0e1a24;

function webglAvailable() {
  try {
    const c = document.createElement('canvas');
    return !!(c.getContext('webgl2') || c.getContext('webgl'));
  } catch {
    return false;
  }
}

function niceStep(span) {
  const raw = span / 8;
  const p = 10 ** Math.floor(Math.log10(raw || 1));
  for (const m of [1, 2, 5, 10]) if (m * p >= raw) return m * p;
  return 10 * p;
}

export class View3D {
  /** `container`: the element to fill; `msg`: where to say that WebGL is missing. */
  constructor(container, msg) {
    this.container = container;
    this.ok = webglAvailable();
    this.points = 0;
    if (!this.ok) {
      msg.textContent = 'This browser cannot draw 3-D graphics (no WebGL); the top view shows the path.';
      return;
    }
    msg.textContent = '';
    this.renderer = new THREE.WebGLRenderer({ antialias: true });
    this.renderer.setPixelRatio(Math.min(2, window.devicePixelRatio || 1));
    this.renderer.setClearColor(BG, 1);
    container.appendChild(this.renderer.domElement);
    this.scene = new THREE.Scene();
    this.camera = new THREE.PerspectiveCamera(45, 1, 0.01, 1e5);
    this.camera.up.set(0, 0, 1); // ENU: z is up
    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.controls.enableDamping = false;
    // On a touch screen one finger moving up or down scrolls the page (the view is full width on
    // a phone: it must not trap the scroll); sideways it orbits, two fingers zoom and pan.
    // (OrbitControls sets touch-action: none when it connects; this replaces it.)
    this.renderer.domElement.style.touchAction = 'pan-y';
    // Shift + arrow: 10° a press (the default turns 2π/height, under 1° on a 340-px view)
    this.keyRotateFor = () => {
      this.controls.keyRotateSpeed = (10 / 360) * (this.renderer.domElement.clientHeight || 340);
    };
    this.controls.addEventListener('change', () => this.render());
    // Keyboard: the view takes focus; arrows pan, Shift + arrows orbit (OrbitControls), + and −
    // zoom.
    const canvas = this.renderer.domElement;
    canvas.tabIndex = 0;
    canvas.setAttribute('role', 'img');
    canvas.setAttribute('aria-label', 'Trajectory in 3-D. Keys: arrows pan, Shift and arrows orbit, + and − zoom');
    this.controls.listenToKeyEvents(canvas);
    canvas.addEventListener('keydown', (e) => {
      // dollyIn(s) scales the camera's distance by s (three's wheel passes s < 1 to come closer)
      if (e.key === '+' || e.key === '=') this.controls.dollyIn(0.8);
      else if (e.key === '-' || e.key === '_') this.controls.dollyIn(1.25);
      else return;
      e.preventDefault();
    });
    this.group = new THREE.Group();
    this.scene.add(this.group);
    this.scene.add(new THREE.AmbientLight(0xffffff, 1.5));
    new ResizeObserver(() => this.resize()).observe(container);
    this.resize();
  }

  resize() {
    if (!this.ok) return;
    const w = this.container.clientWidth || 300;
    const h = this.container.clientHeight || 300;
    this.renderer.setSize(w, h, false);
    this.keyRotateFor?.();
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    this.render();
  }

  render() {
    if (this.ok) this.renderer.render(this.scene, this.camera);
  }

  clear() {
    if (!this.ok) return;
    for (const o of [...this.group.children]) {
      this.group.remove(o);
      o.geometry?.dispose(); // shared by the line and its dots: disposing twice is harmless
      o.material?.dispose();
    }
    this.points = 0;
  }

  /**
   * Draw `path` (see app.js `preparePath`): decimated positions, colour parameters, rest markers,
   * loop closures, an optional reference path. `mode`: 'time' or 'mag'.
   */
  setPath(path, mode) {
    this.path = path;
    if (!this.ok) return;
    this.clear();
    const { p, n, box } = path;
    const c = [(box.min[0] + box.max[0]) / 2, (box.min[1] + box.max[1]) / 2, (box.min[2] + box.max[2]) / 2];
    const ext = Math.max(box.max[0] - box.min[0], box.max[1] - box.min[1], box.max[2] - box.min[2], 0.5);
    this.center = c;
    this.ext = ext;
    const at = (x, y, z) => new THREE.Vector3(x - c[0], y - c[1], z - c[2]);

    // Ground grid (the x–y plane at the lowest point).
    const step = niceStep(ext * 1.4);
    const size = Math.ceil((ext * 1.4) / step) * step;
    const grid = new THREE.GridHelper(size, Math.round(size / step), 0x3d5566, 0x22343f);
    grid.rotation.x = Math.PI / 2;
    grid.position.set(0, 0, box.min[2] - c[2]);
    this.group.add(grid);
    this.gridStep = step;

    // The path.
    const pos = new Float32Array(3 * n);
    for (let i = 0; i < n; i++) {
      pos[3 * i] = p[3 * i] - c[0];
      pos[3 * i + 1] = p[3 * i + 1] - c[1];
      pos[3 * i + 2] = p[3 * i + 2] - c[2];
    }
    const g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.BufferAttribute(pos, 3));
    g.setAttribute('color', new THREE.BufferAttribute(new Float32Array(3 * n), 3));
    this.line = new THREE.Line(g, new THREE.LineBasicMaterial({ vertexColors: true }));
    this.group.add(this.line);
    // WebGL lines are one pixel wide: dots on the same vertices make the path readable.
    this.dots = new THREE.Points(g, new THREE.PointsMaterial({ vertexColors: true, size: 3, sizeAttenuation: false }));
    this.group.add(this.dots);
    this.points = n;

    // The reference (simulation truth / reference file), dashed.
    if (path.ref && path.ref.length >= 6) {
      const m = path.ref.length / 3;
      const rp = new Float32Array(path.ref.length);
      for (let i = 0; i < m; i++) {
        rp[3 * i] = path.ref[3 * i] - c[0];
        rp[3 * i + 1] = path.ref[3 * i + 1] - c[1];
        rp[3 * i + 2] = path.ref[3 * i + 2] - c[2];
      }
      const rg = new THREE.BufferGeometry();
      rg.setAttribute('position', new THREE.BufferAttribute(rp, 3));
      // white, drawn over the estimate (no depth test) so that a drifting estimate cannot hide it
      const rl = new THREE.Line(rg, new THREE.LineDashedMaterial({ color: 0xffffff, dashSize: ext / 60, gapSize: ext / 90, depthTest: false, transparent: true }));
      rl.renderOrder = 2;
      rl.computeLineDistances();
      this.group.add(rl);
    }

    const r = ext * 0.012;
    const ball = (v, color, scale = 1) => {
      const m = new THREE.Mesh(new THREE.SphereGeometry(r * scale, 16, 12), new THREE.MeshBasicMaterial({ color }));
      m.position.copy(v);
      this.group.add(m);
    };
    // Rest periods: horizontal rings (they often sit where the path starts and ends).
    for (const q of path.rest) {
      const m = new THREE.Mesh(new THREE.RingGeometry(r * 3.2, r * 4.2, 40), new THREE.MeshBasicMaterial({ color: COLORS.rest, side: THREE.DoubleSide }));
      m.position.copy(at(q[0], q[1], q[2]));
      this.group.add(m);
    }
    ball(at(p[0], p[1], p[2]), COLORS.start, 1.9);
    ball(at(p[3 * n - 3], p[3 * n - 2], p[3 * n - 1]), COLORS.end, 1.9);
    for (const [a, b] of path.loops) {
      const lg = new THREE.BufferGeometry().setFromPoints([at(...a), at(...b)]);
      const ll = new THREE.Line(lg, new THREE.LineDashedMaterial({ color: COLORS.loop, dashSize: ext / 40, gapSize: ext / 60 }));
      ll.computeLineDistances();
      this.group.add(ll);
    }

    // Camera: from the south-east, above, the whole path in view.
    const d = ext * 1.15;
    this.camera.near = ext / 1000;
    this.camera.far = ext * 100;
    this.camera.position.set(d * 0.6, -d * 0.9, d * 0.7);
    this.controls.target.set(0, 0, 0);
    this.camera.updateProjectionMatrix();
    this.controls.update();
    this.setMode(mode);
  }

  setMode(mode) {
    if (!this.ok || !this.line) return;
    const col = this.line.geometry.getAttribute('color');
    const u = mode === 'mag' ? this.path.uMag : this.path.uTime;
    for (let i = 0; i < this.path.n; i++) {
      const [r, g, b] = colorOf(mode, u[i]);
      col.setXYZ(i, r / 255, g / 255, b / 255);
    }
    col.needsUpdate = true;
    this.render();
  }

  /** For tests: render the path alone and count the pixels that differ from the background. */
  pathPixels() {
    if (!this.ok || !this.line) return 0;
    const others = this.group.children.filter((o) => o !== this.line && o !== this.dots && o.visible);
    for (const o of others) o.visible = false;
    this.render();
    const gl = this.renderer.getContext();
    const w = gl.drawingBufferWidth;
    const h = gl.drawingBufferHeight;
    const px = new Uint8Array(4 * w * h);
    gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, px);
    const br = (BG >> 16) & 255;
    const bg = (BG >> 8) & 255;
    const bb = BG & 255;
    let lit = 0;
    for (let i = 0; i < px.length; i += 4) {
      if (Math.abs(px[i] - br) + Math.abs(px[i + 1] - bg) + Math.abs(px[i + 2] - bb) > 30) lit++;
    }
    for (const o of others) o.visible = true;
    this.render();
    return lit;
  }
}
