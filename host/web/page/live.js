// The live attitude page: the stream (/events) drives the numbers, flags, counters, the 3D
// model and the strip charts. Read-only: the page never sends anything but GET requests.
'use strict';

// NED -> three.js. three.js is right-handed with y up; we take x = East, y = Up, z = South, so
// the camera (south of the board, looking north) sees North into the screen and East to the
// right. A NED vector (n, e, d) is (e, -d, -n) there, and the attitude quaternion body(FRD) ->
// NED, (w; x, y, z), becomes (w; y, -z, -x). The model is built in that frame too: nose (body x)
// towards -z, right (body y) towards +x, down (body z) towards -y.
function nedToThree(v) { return [v[1], -v[2], -v[0]]; }
function quatNedToThree(q) { return { w: q[0], x: q[2], y: -q[3], z: -q[1] }; }

// Rotates v by the unit quaternion q ({w, x, y, z}).
function rotate(q, v) {
  const ix = q.w * v[0] + q.y * v[2] - q.z * v[1];
  const iy = q.w * v[1] + q.z * v[0] - q.x * v[2];
  const iz = q.w * v[2] + q.x * v[1] - q.y * v[0];
  const iw = -q.x * v[0] - q.y * v[1] - q.z * v[2];
  return [ix * q.w + iw * -q.x + iy * -q.z - iz * -q.y,
          iy * q.w + iw * -q.y + iz * -q.x - ix * -q.z,
          iz * q.w + iw * -q.z + ix * -q.y - iy * -q.x];
}

const NOSE_BODY = [1, 0, 0], RIGHT_BODY = [0, 1, 0];
const FLAG_BITS = { initialised: 1, at_rest: 2, mag_disturbed: 4, accel_rejected: 8, gated: 16 };

// The 3D view: three.js (WebGL) when the browser has WebGL, else the same model drawn as a
// wireframe on a 2D canvas.
class ModelView {
  constructor(canvas) {
    this.canvas = canvas;
    this.frames = 0;
    try {
      this.initThree();
      this.kind = 'webgl';
    } catch (e) {
      this.ctx = canvas.getContext('2d');
      this.kind = '2d (no WebGL: ' + e.message + ')';
    }
    canvas.dataset.renderer = this.kind.split(' ')[0];
    document.getElementById('renderer').textContent = this.kind;
  }

  initThree() {
    if (typeof THREE === 'undefined') throw new Error('three.js did not load');
    const r = new THREE.WebGLRenderer({ canvas: this.canvas, antialias: true,
                                         preserveDrawingBuffer: true });
    this.renderer = r;
    r.setClearColor(0xdfe6e9);
    this.scene = new THREE.Scene();
    this.camera = new THREE.PerspectiveCamera(40, this.canvas.width / this.canvas.height, 0.1, 100);
    this.camera.position.set(0, 2.2, 4.5);
    this.camera.lookAt(0, 0, 0);
    this.scene.add(new THREE.AmbientLight(0xffffff, 0.6));
    const sun = new THREE.DirectionalLight(0xffffff, 0.6);
    sun.position.set(2, 5, 3);
    this.scene.add(sun);
    this.scene.add(new THREE.GridHelper(6, 12, 0x90a4ae, 0xb0bec5));
    const model = new THREE.Group();
    // The board: 1.6 long (nose), 1.0 wide (right), 0.08 thick; top green, bottom grey.
    const board = new THREE.Mesh(new THREE.BoxGeometry(1.0, 0.08, 1.6), [
      new THREE.MeshLambertMaterial({ color: 0x2e7d32 }), new THREE.MeshLambertMaterial({ color: 0x2e7d32 }),
      new THREE.MeshLambertMaterial({ color: 0x43a047 }), new THREE.MeshLambertMaterial({ color: 0x616161 }),
      new THREE.MeshLambertMaterial({ color: 0x2e7d32 }), new THREE.MeshLambertMaterial({ color: 0x2e7d32 })]);
    model.add(board);
    const nose = new THREE.Mesh(new THREE.ConeGeometry(0.18, 0.5, 16),
                                new THREE.MeshLambertMaterial({ color: 0xd32f2f }));
    nose.rotation.x = -Math.PI / 2;  // the cone's tip (+y) to -z: the nose
    nose.position.set(0, 0, -1.05);
    model.add(nose);
    const right = new THREE.Mesh(new THREE.BoxGeometry(0.3, 0.12, 0.3),
                                 new THREE.MeshLambertMaterial({ color: 0x1565c0 }));
    right.position.set(0.65, 0, 0);  // a blue block on the right (starboard) edge
    model.add(right);
    this.model = model;
    this.scene.add(model);
  }

  // q: body -> NED (w, x, y, z).
  pose(q) {
    const t = quatNedToThree(q);
    let nose, right;
    if (this.renderer) {
      this.model.quaternion.set(t.x, t.y, t.z, t.w);
      this.renderer.render(this.scene, this.camera);
      const n = new THREE.Vector3(0, 0, -1).applyQuaternion(this.model.quaternion);
      const r = new THREE.Vector3(1, 0, 0).applyQuaternion(this.model.quaternion);
      nose = [n.x, n.y, n.z];
      right = [r.x, r.y, r.z];
    } else {
      nose = rotate(t, nedToThree(NOSE_BODY));
      right = rotate(t, nedToThree(RIGHT_BODY));
      this.drawWire(t);
    }
    this.frames += 1;
    this.canvas.dataset.frames = String(this.frames);
    this.canvas.dataset.nose = nose.map((x) => x.toFixed(4)).join(',');
    this.canvas.dataset.right = right.map((x) => x.toFixed(4)).join(',');
    const b = this.canvas.getBoundingClientRect();
    this.canvas.dataset.rect = [b.left + window.scrollX, b.top + window.scrollY, b.width, b.height]
      .map((x) => x.toFixed(0)).join(',');
  }

  drawWire(t) {
    const c = this.ctx, w = this.canvas.width, h = this.canvas.height;
    c.fillStyle = '#dfe6e9';
    c.fillRect(0, 0, w, h);
    // Orthographic view from the camera's direction (south, above): screen x = x, y = up.
    const view = (p) => {
      const v = rotate(t, p);
      const el = Math.atan2(2.2, 4.5);
      const ys = v[1] * Math.cos(el) - v[2] * Math.sin(el);
      return [w / 2 + 110 * v[0], h / 2 - 110 * ys];
    };
    const corners = [];
    for (const x of [-0.5, 0.5]) for (const y of [-0.04, 0.04]) for (const z of [-0.8, 0.8]) corners.push([x, y, z]);
    c.strokeStyle = '#2e7d32';
    c.lineWidth = 2;
    for (let i = 0; i < 8; i++) {
      for (let j = i + 1; j < 8; j++) {
        const d = [0, 1, 2].filter((k) => corners[i][k] !== corners[j][k]).length;
        if (d !== 1) continue;
        const a = view(corners[i]), b = view(corners[j]);
        c.beginPath(); c.moveTo(a[0], a[1]); c.lineTo(b[0], b[1]); c.stroke();
      }
    }
    const n = view([0, 0, -1.3]), o = view([0, 0, 0]), r = view([0.8, 0, 0]);
    c.strokeStyle = '#d32f2f'; c.beginPath(); c.moveTo(o[0], o[1]); c.lineTo(n[0], n[1]); c.stroke();
    c.strokeStyle = '#1565c0'; c.beginPath(); c.moveTo(o[0], o[1]); c.lineTo(r[0], r[1]); c.stroke();
  }
}

// Roll, pitch and yaw over the last 60 s of board time, one strip each.
class StripChart {
  constructor(canvas) {
    this.canvas = canvas;
    this.ctx = canvas.getContext('2d');
    this.points = [];
  }

  add(t, angles) {
    this.points.push([t, angles]);
    while (this.points.length > 0 && t - this.points[0][0] > 60) this.points.shift();
  }

  draw() {
    const c = this.ctx, w = this.canvas.width, h = this.canvas.height;
    c.fillStyle = '#fff';
    c.fillRect(0, 0, w, h);
    if (this.points.length === 0) return;
    const tEnd = this.points[this.points.length - 1][0];
    const names = ['roll', 'pitch', 'yaw'], colours = ['#d32f2f', '#388e3c', '#1565c0'];
    const rowH = h / 3;
    for (let k = 0; k < 3; k++) {
      const top = k * rowH;
      let lim = k === 2 ? 180 : 10;
      for (const p of this.points) lim = Math.max(lim, Math.abs(p[1][k]));
      const y = (v) => top + rowH / 2 - (v / lim) * (rowH / 2 - 4);
      c.strokeStyle = '#ccc';
      c.beginPath(); c.moveTo(50, y(0)); c.lineTo(w, y(0)); c.stroke();
      c.fillStyle = '#333';
      c.font = '12px sans-serif';
      c.fillText(names[k] + ' \u00b1' + lim.toFixed(0) + '\u00b0', 2, top + 14);
      c.strokeStyle = colours[k];
      c.beginPath();
      this.points.forEach((p, i) => {
        const x = 50 + ((p[0] - (tEnd - 60)) / 60) * (w - 50);
        if (i === 0) c.moveTo(x, y(p[1][k])); else c.lineTo(x, y(p[1][k]));
      });
      c.stroke();
    }
    c.fillStyle = '#666';
    c.fillText('last 60 s', w - 60, h - 4);
  }
}

function show(id, text) { document.getElementById(id).textContent = text; }

function update(view, chart, e) {
  show('roll', e.roll_deg.toFixed(2));
  show('pitch', e.pitch_deg.toFixed(2));
  show('yaw', e.yaw_deg.toFixed(2));
  show('t', e.t_s.toFixed(3) + ' s');
  show('rate', e.rate_hz.toFixed(1) + ' Hz');
  show('lost', String(e.lost));
  show('drops', String(e.web_dropped));
  show('std', e.std_deg.toFixed(2) + ' deg');
  show('bias', e.bias_dps.map((b) => b.toFixed(3)).join(', ') + ' deg/s (x, y, z)');
  show('cal', e.cal || 'not given');
  show('status', e.status);
  const link = document.getElementById('link');
  link.textContent = e.link;
  link.className = e.link === 'down' ? 'down' : '';
  for (const el of document.querySelectorAll('.flag')) {
    el.classList.toggle('on', (e.flags & FLAG_BITS[el.dataset.flag]) !== 0);
  }
  document.body.dataset.t = e.t_s.toFixed(6);
  view.pose(e.q);
  chart.add(e.t_s, [e.roll_deg, e.pitch_deg, e.yaw_deg]);
  chart.draw();
}

function main() {
  const events = new EventSource('/events');
  const view = new ModelView(document.getElementById('model'));
  const chart = new StripChart(document.getElementById('strip'));
  view.pose([1, 0, 0, 0]);  // drawn before the first event: level, nose north
  events.onmessage = (m) => update(view, chart, JSON.parse(m.data));
  events.onerror = () => {
    const link = document.getElementById('link');
    link.textContent = 'stream lost (the program ended or is unreachable); retrying';
    link.className = 'down';
  };
}

main();
