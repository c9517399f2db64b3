// smac_opt viewer (three.js is inlined gzipped, base64): draws a Scene (smac_opt/viz/scene.py) shipped as JSON + base64 typed arrays.
// Lengths in block sides L, z up; times in simulated seconds. One InstancedMesh for all blocks,
// instanced links / feet / joints for all robots, so a 17,000-block run is a handful of draw calls.
// base64 -> bytes by the browser's own data: URL decoder, then gunzip by its DecompressionStream
const inflate = async b64 => new Response((await fetch('data:application/octet-stream;base64,' + b64)).body
  .pipeThrough(new DecompressionStream('gzip'))).arrayBuffer();
const marks = { start: performance.now() };  // ms since navigation start, for benchmarks/viewer.py
const THREE = await import(URL.createObjectURL(new Blob(
  [await inflate(document.getElementById('three-src').textContent.trim())], { type: 'text/javascript' })));
const D = JSON.parse(document.getElementById('smac-data').textContent);

// one gzipped buffer; each array is {o: byte offset, n: count, d: dtype} into it
marks.three = performance.now();
const BUF = await inflate(D.bin);
marks.inflated = performance.now();
const TYPES = { float64: Float64Array, float32: Float32Array, int32: Int32Array, int16: Int16Array,
                int8: Int8Array, uint8: Uint8Array };
const arr = a => new TYPES[a.d](BUF, a.o, a.n);
function undelta(d, width) {  // int16 differences along the samples -> values (wrapping mod 2^16)
  const out = new Int16Array(d.length);
  for (let j = 0; j < width && j < d.length; j++) out[j] = d[j];
  for (let i = width; i < d.length; i++) out[i] = out[i - width] + d[i];
  return out;
}

// ---- data -----------------------------------------------------------------------------------------
const ids = arr(D.blocks), B = ids.length;
const ch = { t: arr(D.ch.t), b: arr(D.ch.b), s: arr(D.ch.s), x: arr(D.ch.x), y: arr(D.ch.y), z: arr(D.ch.z),
             r: arr(D.ch.r) };
const C = ch.t.length;
const placedT = arr(D.info.placed_t), placedBy = arr(D.info.placed_by);
const PS = D.pscale, NP = 7;
const robots = D.robots.map(r => ({ id: r.id, colour: r.colour, t: arr(r.t), p: undelta(arr(r.p), NP * 3),
                                    a: arr(r.a), stopped: r.stopped_at === null ? Infinity : r.stopped_at }));
const events = D.events.map(e => ({ t: arr(e.t), k: arr(e.k), b: arr(e.b) }));
marks.decoded = performance.now();

// ---- three.js scene -------------------------------------------------------------------------------
const app = document.getElementById('app');
const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
app.appendChild(renderer.domElement);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0xf3f4f6);
const camera = new THREE.PerspectiveCamera(40, 1, 0.05, 5000);
camera.up.set(0, 0, 1);
scene.add(new THREE.HemisphereLight(0xffffff, 0x8090a0, 2.2));
const sun = new THREE.DirectionalLight(0xffffff, 1.6);
sun.position.set(0.4, -0.7, 1.0);
scene.add(sun);

const lo = D.bounds[0], hi = D.bounds[1];
const flo = D.frame[0], fhi = D.frame[1];  // floor, feeds, structure: what the first view frames
const centre = new THREE.Vector3((flo[0] + fhi[0]) / 2, (flo[1] + fhi[1]) / 2, (flo[2] + fhi[2]) / 2);
const size = Math.max(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2], 4);

if (D.floor) {
  const [x0, y0, x1, y1] = D.floor, w = x1 + 1 - x0, h = y1 + 1 - y0;
  const floor = new THREE.Mesh(new THREE.BoxGeometry(w, h, 0.06),
                               new THREE.MeshLambertMaterial({ color: 0xc9ccd1 }));
  floor.position.set(x0 + w / 2, y0 + h / 2, -0.03);
  scene.add(floor);
  const pts = [];
  for (let x = x0; x <= x1 + 1; x++) pts.push(x, y0, 0.002, x, y1 + 1, 0.002);
  for (let y = y0; y <= y1 + 1; y++) pts.push(x0, y, 0.002, x1 + 1, y, 0.002);
  const g = new THREE.BufferGeometry();
  g.setAttribute('position', new THREE.Float32BufferAttribute(pts, 3));
  scene.add(new THREE.LineSegments(g, new THREE.LineBasicMaterial({ color: 0xa9adb3 })));
  for (const [fx, fy] of D.feeds) {
    const m = new THREE.Mesh(new THREE.PlaneGeometry(0.9, 0.9), new THREE.MeshBasicMaterial({ color: 0xb8860b }));
    m.position.set(fx + 0.5, fy + 0.5, 0.004);
    scene.add(m);
  }
}

const palette = D.palette.map(p => new THREE.Color(p[1]));
const blockMesh = new THREE.InstancedMesh(new THREE.BoxGeometry(0.94, 0.94, 0.94),
                                          new THREE.MeshLambertMaterial({ color: 0xffffff }), Math.max(B, 1));
blockMesh.count = B;
blockMesh.instanceMatrix.setUsage(THREE.DynamicDrawUsage);
blockMesh.frustumCulled = false;
scene.add(blockMesh);
// instances move: one fixed sphere around the whole scene (three.js would compute it once, at the
// first render, from the blocks present then, and raycasts would then miss every later block)
const everything = new THREE.Sphere(new THREE.Vector3((lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2),
                                    Math.hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]) / 2 + 2);
blockMesh.boundingSphere = everything;
for (let i = 0; i < B; i++) blockMesh.setColorAt(i, palette[0]);

const R = robots.length;
function instanced(geometry, n) {
  const m = new THREE.InstancedMesh(geometry, new THREE.MeshLambertMaterial({ color: 0xffffff }), Math.max(n, 1));
  m.count = n;
  m.frustumCulled = false;
  m.boundingSphere = everything;
  scene.add(m);
  return m;
}
const linkMesh = instanced(new THREE.CylinderGeometry(0.12, 0.12, 1, 14), R * 6);
const footMesh = instanced(new THREE.CylinderGeometry(0.4, 0.4, 0.08, 24), R * 2);
const jointMesh = instanced(new THREE.SphereGeometry(0.17, 16, 12), R * 3);
robots.forEach((r, k) => {
  const c = new THREE.Color(r.colour), dark = new THREE.Color(0x444444);
  for (let j = 0; j < 6; j++) linkMesh.setColorAt(k * 6 + j, c);
  for (let j = 0; j < 2; j++) footMesh.setColorAt(k * 2 + j, dark);
  for (let j = 0; j < 3; j++) jointMesh.setColorAt(k * 3 + j, dark);
});
for (const path of D.paths) {
  const p = arr(path.p);
  const g = new THREE.BufferGeometry();
  g.setAttribute('position', new THREE.BufferAttribute(p, 3));
  scene.add(new THREE.Line(g, new THREE.LineBasicMaterial({ color: path.colour })));
  const dots = instanced(new THREE.SphereGeometry(0.12, 12, 8), p.length / 3), c = new THREE.Color(path.colour);
  for (let i = 0; i < p.length / 3; i++) {
    dots.setMatrixAt(i, new THREE.Matrix4().makeTranslation(p[3 * i], p[3 * i + 1], p[3 * i + 2]));
    dots.setColorAt(i, c);
  }
}

// ---- state at time t --------------------------------------------------------------------------------
const st = new Uint8Array(B), cx = new Int32Array(B), cy = new Int32Array(B), cz = new Int32Array(B), car = new Int16Array(B);
let applied = 0, shownT = -Infinity;
// resting blocks by cell, and those hidden because a carried block overlaps their cell (a feed's next
// block under the block just picked there): no two boxes drawn in one another (Scene.drawn_at)
const resting = new Map(), hidden = [], hiddenBy = new Map();
const cellKey = (x, y, z) => ((x + 2048) * 4096 + (y + 2048)) * 4096 + (z + 2048);  // a number: no string per block
function rewind() { st.fill(0); car.fill(-1); applied = 0; }
rewind();
const M = new THREE.Matrix4(), ZERO = new THREE.Matrix4().makeScale(0, 0, 0);
const V = new THREE.Vector3(), V2 = new THREE.Vector3(), Q = new THREE.Quaternion(), S = new THREE.Vector3();
const YAX = new THREE.Vector3(0, 1, 0), XA = new THREE.Vector3(), YA = new THREE.Vector3(), ZA = new THREE.Vector3();
const counts = new Array(palette.length).fill(0);

function robotSample(r, t, out) {  // out: Float64Array(7*3 + 12): points then axes, interpolated
  const T = r.t, n = T.length;
  let lo = 0, hi = n - 1;
  if (t <= T[0]) { hi = 0; } else if (t >= T[n - 1]) { lo = hi = n - 1; }
  else { while (hi - lo > 1) { const mid = (lo + hi) >> 1; if (T[mid] <= t) lo = mid; else hi = mid; } }
  const w = hi === lo ? 0 : (t - T[lo]) / Math.max(T[hi] - T[lo], 1e-12);
  for (let j = 0; j < NP * 3; j++) out[j] = PS * ((1 - w) * r.p[lo * NP * 3 + j] + w * r.p[hi * NP * 3 + j]);
  for (let j = 0; j < 12; j++) out[NP * 3 + j] = ((1 - w) * r.a[lo * 12 + j] + w * r.a[hi * 12 + j]) / 127;
  return out;
}
const poses = robots.map(() => new Float64Array(NP * 3 + 12));

function setTime(t) {
  t = Math.max(0, Math.min(D.t_end, t));
  if (t < shownT) rewind();
  let moved = false;
  while (applied < C && ch.t[applied] <= t + 1e-9) {
    const i = ch.b[applied];
    st[i] = ch.s[applied]; cx[i] = ch.x[applied]; cy[i] = ch.y[applied]; cz[i] = ch.z[applied]; car[i] = ch.r[applied];
    applied++; moved = true;
  }
  const full = moved || shownT === -Infinity || t < shownT;
  shownT = t;
  robots.forEach((r, k) => robotSample(r, t, poses[k]));
  counts.fill(0);
  if (full) resting.clear();
  for (const i of hidden) if (!full && st[i] !== 0 && car[i] < 0) {  // shown again unless hidden below
    M.makeTranslation(cx[i] + 0.5, cy[i] + 0.5, cz[i] + 0.5); blockMesh.setMatrixAt(i, M);
  }
  hidden.length = 0;
  const carried = [];
  for (let i = 0; i < B; i++) {
    counts[st[i]]++;
    if (car[i] >= 0 && st[i] !== 0) {
      const k = car[i] >> 1, foot = car[i] & 1, P = poses[k], o = foot === 0 ? 0 : (NP - 1) * 3, a = NP * 3 + foot * 6;
      XA.set(P[a], P[a + 1], P[a + 2]).normalize();
      ZA.set(P[a + 3], P[a + 4], P[a + 5]).normalize();
      YA.crossVectors(ZA, XA);
      M.makeBasis(XA, YA, ZA).setPosition(P[o] - 0.5 * ZA.x, P[o + 1] - 0.5 * ZA.y, P[o + 2] - 0.5 * ZA.z);
      blockMesh.setMatrixAt(i, M);
      blockMesh.setColorAt(i, palette[st[i]]);
      carried.push(P[o] - 0.5 * ZA.x, P[o + 1] - 0.5 * ZA.y, P[o + 2] - 0.5 * ZA.z, i);
    } else if (full) {
      if (st[i] === 0) blockMesh.setMatrixAt(i, ZERO);
      else {
        M.makeTranslation(cx[i] + 0.5, cy[i] + 0.5, cz[i] + 0.5); blockMesh.setMatrixAt(i, M);
        resting.set(cellKey(cx[i], cy[i], cz[i]), i);
      }
      blockMesh.setColorAt(i, palette[st[i]]);
    }
  }
  hiddenBy.clear();
  for (let c = 0; c < carried.length; c += 4) {  // the cells whose centre is within 1 L on every axis
    const px = carried[c], py = carried[c + 1], pz = carried[c + 2];
    for (const x of [Math.floor(px - 0.5), Math.ceil(px - 0.5)])
      for (const y of [Math.floor(py - 0.5), Math.ceil(py - 0.5)])
        for (const z of [Math.floor(pz - 0.5), Math.ceil(pz - 0.5)]) {
          const i = resting.get(cellKey(x, y, z));
          if (i === undefined || st[i] === 0 || car[i] >= 0 || hidden.includes(i)) continue;
          if (Math.max(Math.abs(x + 0.5 - px), Math.abs(y + 0.5 - py), Math.abs(z + 0.5 - pz)) >= D.overlap) continue;
          blockMesh.setMatrixAt(i, ZERO);
          hidden.push(i);
          hiddenBy.set(carried[c + 3], i);
        }
  }
  blockMesh.instanceMatrix.needsUpdate = true;
  if (blockMesh.instanceColor) blockMesh.instanceColor.needsUpdate = true;
  robots.forEach((r, k) => {
    const P = poses[k], gone = t >= r.stopped;
    for (let j = 0; j < 6; j++) {
      V.set(P[j * 3], P[j * 3 + 1], P[j * 3 + 2]);
      V2.set(P[j * 3 + 3], P[j * 3 + 4], P[j * 3 + 5]);
      const len = V.distanceTo(V2);
      if (gone || len < 1e-6) { linkMesh.setMatrixAt(k * 6 + j, ZERO); continue; }
      const dir = V2.clone().sub(V).divideScalar(len);
      Q.setFromUnitVectors(YAX, dir);
      M.compose(V.add(V2).multiplyScalar(0.5), Q, S.set(1, len, 1));
      linkMesh.setMatrixAt(k * 6 + j, M);
    }
    for (let f = 0; f < 2; f++) {
      const o = f === 0 ? 0 : (NP - 1) * 3, a = NP * 3 + f * 6 + 3;
      ZA.set(P[a], P[a + 1], P[a + 2]).normalize();
      Q.setFromUnitVectors(YAX, ZA);
      M.compose(V.set(P[o] + 0.04 * ZA.x, P[o + 1] + 0.04 * ZA.y, P[o + 2] + 0.04 * ZA.z), Q, S.set(1, 1, 1));
      footMesh.setMatrixAt(k * 2 + f, gone ? ZERO : M);
    }
    for (let j = 0; j < 3; j++) {
      M.makeTranslation(P[(j + 2) * 3], P[(j + 2) * 3 + 1], P[(j + 2) * 3 + 2]);
      jointMesh.setMatrixAt(k * 3 + j, gone ? ZERO : M);
    }
  });
  for (const m of [linkMesh, footMesh, jointMesh]) m.instanceMatrix.needsUpdate = true;
  ui.update(t);
}

// ---- camera: orbit (drag), pan (right drag or shift), zoom (wheel) ------------------------------------
const orbit = { target: centre.clone(), r: size * 1.55, az: -Math.PI / 3, el: 0.55 };
let moved = false;  // the user turned, panned or zoomed: a resize keeps the view
function fitCamera() {  // the distance at which all 8 corners of the frame box are in view, 6 % margin
  const ce = Math.cos(orbit.el);
  const back = new THREE.Vector3(ce * Math.cos(orbit.az), ce * Math.sin(orbit.az), Math.sin(orbit.el));
  const right = new THREE.Vector3(0, 0, 1).cross(back).normalize(), up = back.clone().cross(right);
  const tanV = Math.tan(THREE.MathUtils.degToRad(camera.fov) / 2) / 1.06, tanH = tanV * camera.aspect;
  orbit.target.copy(centre);
  let r = 1;
  for (const x of [flo[0], fhi[0]]) for (const y of [flo[1], fhi[1]]) for (const z of [flo[2], fhi[2]]) {
    const v = new THREE.Vector3(x, y, z).sub(centre);
    const depth = v.dot(back);
    r = Math.max(r, depth + Math.abs(v.dot(right)) / tanH, depth + Math.abs(v.dot(up)) / tanV);
  }
  orbit.r = r;
}
function placeCamera() {
  const ce = Math.cos(orbit.el);
  camera.position.set(orbit.target.x + orbit.r * ce * Math.cos(orbit.az), orbit.target.y + orbit.r * ce * Math.sin(orbit.az),
                      orbit.target.z + orbit.r * Math.sin(orbit.el));
  camera.lookAt(orbit.target);
}
let drag = null;
renderer.domElement.addEventListener('pointerdown', e => {
  drag = { x: e.clientX, y: e.clientY, pan: e.button === 2 || e.shiftKey };
  moved = true;
  renderer.domElement.setPointerCapture(e.pointerId);
});
renderer.domElement.addEventListener('pointerup', () => { drag = null; });
renderer.domElement.addEventListener('contextmenu', e => e.preventDefault());
renderer.domElement.addEventListener('pointermove', e => {
  mouse.x = e.clientX; mouse.y = e.clientY; hoverDirty = true;
  if (!drag) return;
  const dx = e.clientX - drag.x, dy = e.clientY - drag.y;
  drag.x = e.clientX; drag.y = e.clientY;
  if (drag.pan) {
    const s = orbit.r / renderer.domElement.clientHeight;
    const right = new THREE.Vector3().setFromMatrixColumn(camera.matrixWorld, 0);
    const up = new THREE.Vector3().setFromMatrixColumn(camera.matrixWorld, 1);
    orbit.target.addScaledVector(right, -dx * s).addScaledVector(up, dy * s);
  } else {
    orbit.az -= dx * 0.008;
    orbit.el = Math.max(-1.45, Math.min(1.45, orbit.el + dy * 0.008));
  }
  placeCamera();
});
renderer.domElement.addEventListener('wheel', e => {
  e.preventDefault();
  moved = true;
  orbit.r = Math.max(1, Math.min(size * 20, orbit.r * Math.exp(e.deltaY * 0.001)));
  placeCamera();
}, { passive: false });

// ---- hover info ---------------------------------------------------------------------------------------
const tip = document.getElementById('tip'), ray = new THREE.Raycaster(), mouse = { x: -1, y: -1 };
let hoverDirty = false;
function fmt(t) {
  const s = Math.max(0, Math.round(t)), h = Math.floor(s / 3600), m = Math.floor((s % 3600) / 60), x = s % 60;
  return D.time_label === 'time' ? `${h}:${String(m).padStart(2, '0')}:${String(x).padStart(2, '0')}` : `${t.toFixed(1)}`;
}
function describeAt(x, y) {  // hover text of the block drawn at page pixel (x, y), or null
  const rect = renderer.domElement.getBoundingClientRect();
  const nx = ((x - rect.left) / rect.width) * 2 - 1, ny = -((y - rect.top) / rect.height) * 2 + 1;
  if (nx < -1 || nx > 1 || ny < -1 || ny > 1) return null;
  ray.setFromCamera(new THREE.Vector2(nx, ny), camera);
  const hit = ray.intersectObject(blockMesh, false).find(h => st[h.instanceId] !== 0 && !hidden.includes(h.instanceId));
  if (!hit) return null;
  const i = hit.instanceId;
  if (D.labels) return D.labels[i];
  const where = car[i] >= 0 ? `held by R${robots[car[i] >> 1].id} (foot ${(car[i] & 1) + 1})`
                            : `cell (${cx[i]}, ${cy[i]}, ${cz[i]})`;
  let text = `block ${ids[i]} · ${D.palette[st[i]][0]} · ${where}`;
  if (hiddenBy.has(i)) {
    const j = hiddenBy.get(i);
    text += `<br>block ${ids[j]} (${D.palette[st[j]][0].split(' (')[0]}) lies in cell (${cx[j]}, ${cy[j]}, ${cz[j]}), drawn once this one clears it`;
  }
  if (!Number.isNaN(placedT[i])) text += `<br>placed at ${fmt(placedT[i])} by R${placedBy[i]}${placedT[i] > shownT ? ' (later)' : ''}`;
  return text;
}
function hover() {
  hoverDirty = false;
  const text = describeAt(mouse.x, mouse.y);
  if (text === null) { tip.style.display = 'none'; return; }
  tip.innerHTML = text;
  tip.style.display = 'block';
  tip.style.left = (mouse.x + 14) + 'px';
  tip.style.top = (mouse.y + 10) + 'px';
}

// ---- controls -----------------------------------------------------------------------------------------
const $ = id => document.getElementById(id);
const slider = $('time'), playBtn = $('play'), speedSel = $('speed'), robotSel = $('robot');
document.getElementById('title').textContent = D.title;
if (D.verdict) { $('verdict').textContent = D.verdict[1]; $('verdict').className = D.verdict[0]; }
else $('verdict').remove();
slider.max = D.t_end;
slider.step = D.t_end > 0 ? D.t_end / 10000 : 1;
const speeds = D.speeds;
for (const s of speeds) speedSel.add(new Option(D.time_label === 'time' ? `${s}× ` : `${s}/s`, s));
speedSel.value = D.speed;
robots.forEach(r => robotSel.add(new Option(`R${r.id}`, r.id)));
if (!R || !events.some(e => e.t.length)) { $('jump').disabled = true; robotSel.disabled = true; }
const legend = $('legend');
let legendKey = null;
const ui = {
  update(t) {
    slider.value = t;
    $('clock').textContent = D.time_label === 'time' ? `${fmt(t)} / ${fmt(D.t_end)}` : `${D.time_label} ${fmt(t)} / ${fmt(D.t_end)}`;
    const key = counts.join() + robots.map(r => t >= r.stopped).join();
    if (key === legendKey) return;  // rebuild the legend only when a count changes
    legendKey = key;
    legend.innerHTML = D.legend.map(([name, colour, codes]) =>
      `<div><span class="sw" style="background:${colour}"></span>${name}: ${codes.reduce((n, k) => n + counts[k], 0)}</div>`).join('') +
      (D.note ? `<div class="note">${D.note}</div>` : '') +
      (R <= 12 ? robots.map(r => `<div><span class="sw" style="background:${r.colour}"></span>R${r.id}${t >= r.stopped ? ' (stopped)' : ''}</div>`).join('')
               : `<div>${R} robots (${robots.filter(r => t >= r.stopped).length} stopped)</div>`) +
      D.paths.map(p => `<div><span class="sw" style="background:${p.colour}"></span>${p.name} (${p.p.n / 3} faces)</div>`).join('');
  },
};
let playing = false, last = null;
playBtn.onclick = () => { playing = !playing; playBtn.textContent = playing ? '❚❚' : '▶'; last = null; if (playing && shownT >= D.t_end) setTime(0); };
slider.oninput = () => { playing = false; playBtn.textContent = '▶'; setTime(parseFloat(slider.value)); };
$('jump').onclick = () => {
  const k = robots.findIndex(r => String(r.id) === robotSel.value), e = events[k];
  let j = 0;
  while (j < e.t.length && e.t[j] <= shownT + 1e-6) j++;
  if (j >= e.t.length) { $('event').textContent = `R${robots[k].id}: no later event`; return; }
  setTime(e.t[j]);
  $('event').textContent = `R${robots[k].id} at ${fmt(e.t[j])}: ${D.event_kinds[e.k[j]]}${e.b[j] >= 0 ? ' block ' + e.b[j] : ''}`;
};
window.addEventListener('keydown', e => { if (e.key === ' ') { e.preventDefault(); playBtn.onclick(); } });

function resize() {
  const w = app.clientWidth, h = app.clientHeight;
  renderer.setSize(w, h, false);
  camera.aspect = w / Math.max(h, 1);
  camera.updateProjectionMatrix();
  if (!moved) { fitCamera(); placeCamera(); }
}
window.addEventListener('resize', resize);
resize();
placeCamera();
function frame(now) {
  if (playing) {
    if (last !== null) {
      const t = shownT + (now - last) / 1000 * parseFloat(speedSel.value);
      setTime(t);
      if (t >= D.t_end) { playing = false; playBtn.textContent = '▶'; }
    }
    last = now;
  }
  if (hoverDirty) hover();
  renderer.render(scene, camera);
  requestAnimationFrame(frame);
}
const start = /[#&]t=([0-9.eE+-]+)/.exec(location.hash);
setTime(start ? parseFloat(start[1]) : 0);
renderer.render(scene, camera);
requestAnimationFrame(frame);

// for tests and scripting: set the time, render now, project a point (L) to page pixels
window.smacViewer = {
  tEnd: D.t_end, blocks: B, loadMs: performance.now(), marks,
  setTime(t) { setTime(t); renderer.render(scene, camera); return shownT; },
  time: () => shownT,
  describeAt,
  counts: () => counts.slice(),
  hidden: () => hidden.map(i => ids[i]),
  verdict: () => (D.verdict ? D.verdict.slice() : null),
  project(x, y, z) {
    const v = new THREE.Vector3(x, y, z).project(camera), rect = renderer.domElement.getBoundingClientRect();
    return [rect.left + (v.x + 1) / 2 * rect.width, rect.top + (1 - v.y) / 2 * rect.height];
  },
};
document.body.dataset.ready = '1';
