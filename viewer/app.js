// The page of `swarmcap view`: plays a take in 3-D (three.js). Its data is
// the JSON of BuildViewerData (src/swarmcap/view/viewer.h, docs/FORMATS.md):
// lengths are integers of data.scale_m metres; world Y is up.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

const data = JSON.parse(document.getElementById('swarmcap-data').textContent);
const S = data.scale_m;
const N = data.frames;
const NM = data.marker_names.length;

const COLOURS = {
  estimate: 0xff5a3c,
  truth: 0xf2f2f2,
  lost: '#ff4040',
  uncertain: '#ffb020',
};
// One hue per camera, for its frustum and its detections' rays.
const viewColour = (v) => new THREE.Color().setHSL((v * 0.618034) % 1, 0.75, 0.6);

const vec = (a, i = 0) => new THREE.Vector3(a[i] * S, a[i + 1] * S, a[i + 2] * S);

// ---- scene ----
const container = document.getElementById('view');
const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(window.devicePixelRatio || 1);
container.appendChild(renderer.domElement);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0x1d2026);
scene.add(new THREE.HemisphereLight(0xffffff, 0x404050, 2.2));
const sun = new THREE.DirectionalLight(0xffffff, 1.5);
sun.position.set(3, 6, 4);
scene.add(sun);

const centre = vec(data.centre);
const radius = Math.max(data.radius * S, 1.0);
const floorY = data.floor_y * S;

const grid = new THREE.GridHelper(2 * Math.ceil(radius * 1.2), 2 * Math.ceil(radius * 1.2), 0x59606c, 0x3a3f48);
grid.position.set(Math.round(centre.x), floorY, Math.round(centre.z));
scene.add(grid);
const axes = new THREE.AxesHelper(0.5);
axes.position.set(0, floorY, 0);
scene.add(axes);

const view3d = new THREE.PerspectiveCamera(45, 1, 0.01, 1000);
const controls = new OrbitControls(view3d, renderer.domElement);
controls.target.copy(centre);
{
  const az = THREE.MathUtils.degToRad(35), el = THREE.MathUtils.degToRad(28), d = 1.8 * radius;
  view3d.position.set(centre.x + d * Math.cos(el) * Math.sin(az), centre.y + d * Math.sin(el),
                      centre.z + d * Math.cos(el) * Math.cos(az));
}
controls.update();

// ---- cameras: frusta ----
const cameraGroup = new THREE.Group();
data.cameras.forEach((c, v) => {
  const o = vec(c.centre);
  const k = [0, 1, 2, 3].map((i) => vec(c.corners, 3 * i));
  const pts = [];
  for (let i = 0; i < 4; ++i) pts.push(o, k[i], k[i], k[(i + 1) % 4]);
  // A tick on the top edge tells up from down in the image.
  const top = k[0].clone().lerp(k[1], 0.5);
  const up = top.clone().sub(k[3].clone().lerp(k[2], 0.5)).multiplyScalar(0.2);
  pts.push(k[0].clone().lerp(k[1], 0.35), top.clone().add(up), top.clone().add(up), k[0].clone().lerp(k[1], 0.65));
  const g = new THREE.BufferGeometry().setFromPoints(pts);
  cameraGroup.add(new THREE.LineSegments(g, new THREE.LineBasicMaterial({ color: viewColour(v) })));
  const dot = new THREE.Mesh(new THREE.SphereGeometry(0.04 * Math.max(1, radius / 4), 10, 8),
                             new THREE.MeshBasicMaterial({ color: viewColour(v) }));
  dot.position.copy(o);
  cameraGroup.add(dot);
});
scene.add(cameraGroup);

// ---- detections: rays from each camera centre ----
let maxRays = 1;
for (const f of data.rays) {
  let n = 0;
  for (const ends of f) n += ends.length / 3;
  maxRays = Math.max(maxRays, n);
}
const rayPos = new Float32Array(maxRays * 6), rayCol = new Float32Array(maxRays * 6);
const rayGeom = new THREE.BufferGeometry();
rayGeom.setAttribute('position', new THREE.BufferAttribute(rayPos, 3).setUsage(THREE.DynamicDrawUsage));
rayGeom.setAttribute('color', new THREE.BufferAttribute(rayCol, 3).setUsage(THREE.DynamicDrawUsage));
const rays = new THREE.LineSegments(rayGeom, new THREE.LineBasicMaterial({
  vertexColors: true, transparent: true, opacity: 0.45, depthWrite: false }));
rays.frustumCulled = false;
scene.add(rays);
const centres = data.cameras.map((c) => vec(c.centre));
const colours = data.cameras.map((c, v) => viewColour(v));

function setRays(f) {
  let n = 0;
  (data.rays[f] || []).forEach((ends, v) => {
    const o = centres[v], c = colours[v];
    for (let i = 0; i < ends.length; i += 3, ++n) {
      rayPos.set([o.x, o.y, o.z, ends[i] * S, ends[i + 1] * S, ends[i + 2] * S], 6 * n);
      rayCol.set([c.r, c.g, c.b, c.r, c.g, c.b], 6 * n);
    }
  });
  rayGeom.setDrawRange(0, 2 * n);
  rayGeom.attributes.position.needsUpdate = true;
  rayGeom.attributes.color.needsUpdate = true;
  return n;
}

// ---- skeletons: bones as cylinders, markers as spheres ----
function makeSkeleton(colour, boneRadius, markerRadius, opacity) {
  const material = new THREE.MeshLambertMaterial({ color: colour, transparent: opacity < 1, opacity });
  const bones = new THREE.InstancedMesh(new THREE.CylinderGeometry(1, 1, 1, 10, 1), material, data.bones.length);
  const markers = new THREE.InstancedMesh(new THREE.SphereGeometry(1, 14, 10), material, NM);
  const group = new THREE.Group();
  group.add(bones, markers);
  const m = new THREE.Matrix4(), q = new THREE.Quaternion(), yAxis = new THREE.Vector3(0, 1, 0);
  const zero = new THREE.Matrix4().makeScale(0, 0, 0);
  const point = (a, k) => (a[3 * k] === null ? null : vec(a, 3 * k));
  return {
    group,
    set(frame) {
      group.visible = frame !== null && frame !== undefined;
      if (!group.visible) return;
      for (let k = 0; k < NM; ++k) {
        const p = point(frame, k);
        markers.setMatrixAt(k, p ? m.compose(p, q.identity(), new THREE.Vector3(markerRadius, markerRadius, markerRadius)) : zero);
      }
      data.bones.forEach(([a, b], i) => {
        const pa = point(frame, a), pb = point(frame, b);
        if (!pa || !pb) { bones.setMatrixAt(i, zero); return; }
        const dir = pb.clone().sub(pa), len = dir.length();
        q.setFromUnitVectors(yAxis, len > 0 ? dir.clone().divideScalar(len) : yAxis);
        bones.setMatrixAt(i, m.compose(pa.clone().add(pb).multiplyScalar(0.5), q,
                                       new THREE.Vector3(boneRadius, len, boneRadius)));
      });
      markers.instanceMatrix.needsUpdate = true;
      bones.instanceMatrix.needsUpdate = true;
      markers.computeBoundingSphere();
      bones.computeBoundingSphere();
    },
  };
}
const estimate = makeSkeleton(COLOURS.estimate, 0.018, 0.032, 1.0);
const truth = makeSkeleton(COLOURS.truth, 0.007, 0.018, 0.85);
scene.add(estimate.group, truth.group);

// ---- legend with toggles ----
const layers = [
  { key: 'estimate', label: 'estimate', colour: '#ff5a3c', obj: estimate.group, present: !!data.estimate_markers },
  { key: 'truth', label: 'truth', colour: '#f2f2f2', obj: truth.group, present: !!data.truth_markers },
  { key: 'cameras', label: 'cameras', colour: null, obj: cameraGroup, present: data.cameras.length > 0 },
  { key: 'rays', label: 'detections (rays)', colour: null, obj: rays, present: true },
];
const shown = {};
const legend = document.getElementById('legend');
for (const l of layers) {
  shown[l.key] = l.present;
  if (!l.present) continue;
  const row = document.createElement('label');
  const box = document.createElement('input');
  box.type = 'checkbox';
  box.checked = true;
  box.addEventListener('change', () => { shown[l.key] = box.checked; show(current); });
  const sw = document.createElement('span');
  sw.className = 'sw';
  // Frusta and rays take their camera's colour.
  sw.style.background = l.colour ??
    `linear-gradient(90deg, ${colours.map((c) => `#${c.getHexString()}`).join(', ') || '#888'})`;
  row.append(l.label, sw, box);
  legend.appendChild(row);
}
{
  // The cameras' names in their colours.
  const names = document.createElement('div');
  data.cameras.forEach((c, v) => {
    const n = document.createElement('span');
    n.textContent = ` ${c.name}`;
    n.style.color = `#${colours[v].getHexString()}`;
    names.appendChild(n);
  });
  legend.appendChild(names);
  const v = document.createElement('div');
  v.style.opacity = '0.6';
  v.textContent = `three.js ${data.three_version || THREE.REVISION}`;
  legend.appendChild(v);
}

// ---- the timeline: lost and uncertain frames marked ----
const slider = document.getElementById('slider');
slider.max = String(Math.max(0, N - 1));
const marks = document.getElementById('marks');
function drawMarks() {
  const w = marks.clientWidth, h = marks.clientHeight;
  marks.width = Math.max(1, Math.round(w * (window.devicePixelRatio || 1)));
  marks.height = Math.max(1, Math.round(h * (window.devicePixelRatio || 1)));
  const g = marks.getContext('2d');
  g.setTransform(marks.width / Math.max(w, 1), 0, 0, marks.height / Math.max(h, 1), 0, 0);
  g.fillStyle = '#30353e';
  g.fillRect(0, 0, w, h);
  if (!data.status || N === 0) return;
  const px = Math.max(1, w / N);
  data.status.forEach((s, f) => {
    if (s !== 'lost' && s !== 'uncertain') return;
    g.fillStyle = s === 'lost' ? COLOURS.lost : COLOURS.uncertain;
    g.fillRect((f / N) * w, 0, px, h);
  });
}
marks.addEventListener('click', (e) => {
  const r = marks.getBoundingClientRect();
  show(Math.floor(((e.clientX - r.left) / r.width) * N));
});

// ---- showing one frame ----
const title = document.getElementById('title');
title.textContent = `${data.take}` + (data.estimate ? `  \u00b7  estimate ${data.estimate}` : '');
const info = document.getElementById('info');
const label = document.getElementById('frame-label');
let current = 0;

function meanErrorMm(e, t) {
  if (!e || !t) return null;
  let sum = 0, n = 0;
  for (let k = 0; k < NM; ++k) {
    if (e[3 * k] === null || t[3 * k] === null) continue;
    sum += vec(e, 3 * k).distanceTo(vec(t, 3 * k));
    ++n;
  }
  return n ? (1000 * sum) / n : null;
}

function show(f) {
  if (N === 0) return;
  current = Math.min(N - 1, Math.max(0, Math.floor(Number.isFinite(f) ? f : 0)));
  const e = data.estimate_markers ? data.estimate_markers[current] : null;
  const t = data.truth_markers ? data.truth_markers[current] : null;
  estimate.set(e);
  truth.set(t);
  const nRays = setRays(current);
  estimate.group.visible = estimate.group.visible && shown.estimate;
  truth.group.visible = truth.group.visible && shown.truth;
  cameraGroup.visible = shown.cameras;
  rays.visible = shown.rays;
  slider.value = String(current);
  label.textContent = `frame ${current} / ${N - 1}   ${(current / data.fps).toFixed(2)} s`;
  const parts = [`${nRays} detections`];
  const status = data.status ? data.status[current] : null;
  if (status) parts.push(`status ${status}`);
  const fit = data.fitness ? data.fitness[current] : null;
  if (fit !== null && fit !== undefined) parts.push(`fitness ${fit.toPrecision(4)}`);
  const err = meanErrorMm(e, t);
  if (err !== null) parts.push(`error ${err.toFixed(1)} mm`);
  if (data.estimate_markers && !e) parts.push('no estimate');
  info.textContent = parts.join('  \u00b7  ');
  info.style.color = status === 'lost' ? COLOURS.lost : status === 'uncertain' ? COLOURS.uncertain : '';
  render();
}

function resize() {
  const w = Math.max(1, container.clientWidth), h = Math.max(1, container.clientHeight);
  renderer.setSize(w, h, false);
  view3d.aspect = w / h;
  view3d.updateProjectionMatrix();
  drawMarks();
  render();
}
function render() { renderer.render(scene, view3d); }

// ---- playback ----
let playing = false, last = 0, carry = 0;
const playButton = document.getElementById('play');
const speed = document.getElementById('speed');
function setPlaying(p) {
  playing = p && N > 1;
  playButton.textContent = playing ? 'pause' : 'play';
  last = performance.now();
  carry = 0;
}
function tick(now) {
  if (playing) {
    carry += ((now - last) / 1000) * data.fps * Number(speed.value);
    const step = Math.floor(carry);
    if (step > 0) { carry -= step; show((current + step) % N); }
  }
  last = now;
  requestAnimationFrame(tick);
}

document.getElementById('first').onclick = () => { setPlaying(false); show(0); };
document.getElementById('prev').onclick = () => { setPlaying(false); show(current - 1); };
document.getElementById('next').onclick = () => { setPlaying(false); show(current + 1); };
document.getElementById('last').onclick = () => { setPlaying(false); show(N - 1); };
playButton.onclick = () => setPlaying(!playing);
slider.addEventListener('input', () => { setPlaying(false); show(Number(slider.value)); });
window.addEventListener('keydown', (e) => {
  if (e.target instanceof HTMLSelectElement) return;
  const jump = e.shiftKey ? 10 : 1;
  const keys = {
    ArrowRight: () => show(current + jump), ArrowLeft: () => show(current - jump),
    Home: () => show(0), End: () => show(N - 1),
  };
  if (e.key === ' ') { e.preventDefault(); setPlaying(!playing); return; }
  if (keys[e.key]) { e.preventDefault(); setPlaying(false); keys[e.key](); }
});
controls.addEventListener('change', render);
window.addEventListener('resize', resize);

// ?frame=N opens frame N.
const asked = Number.parseInt(new URLSearchParams(window.location.search).get('frame') ?? '0', 10);
current = Number.isFinite(asked) ? asked : 0;
resize();
show(current);
document.body.dataset.frame = String(current);
requestAnimationFrame(tick);
