// mvpd's live viewer: the rig's cameras and capture volume in 3D, the skeletons of the pose
// stream, the pipeline status, and one tile per camera with its preview image and the skeletons
// projected into it through that camera's calibration.
//
// Data: GET scene.json (cameras, volume; once), GET snapshot.json (skeleton, latest status and
// previews; on every (re)connection), the stream GET events (Server-Sent Events, one JSON message
// each: frame, skeleton, status, preview), preview/<camera>.jpg (the latest image of a camera).
// <body> keeps data-cameras, data-persons, data-frames (and data-preview-images,
// data-projection-error, data-state) current for automated checks.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/OrbitControls.js';
import { CSS2DRenderer, CSS2DObject } from 'three/addons/CSS2DRenderer.js';
import { projectPoint, unprojectPixel, projectionError } from './projection.js';

const body = document.body;
const MAX_JOINTS = 32;   // per person; more are not drawn
const MAX_BONES = 64;
const STALE_MS = 5000;   // no status for this long: the panel says "stale"

const state = {
  scene: null,           // scene.json
  bones: [],             // [[a, b], ...] from the skeleton topic
  frames: 0,
  lastFrame: null,
  lastStatus: null,
  lastStatusAt: 0,
  latencies: [],         // publish_ns - stamp_ns of the last frames, ms (ring of 100)
  viewerLatencies: [],   // receive_ns - stamp_ns, ms
  frameTimes: [],        // performance.now() of the last frames, for the receive rate
  previewImages: new Set(),
  tilesDirty: true,
  history: new Map(),    // seq -> frame, the last HISTORY frames (a tile draws its image's frame)
};
const HISTORY = 64;
const IMAGE_WAIT_MS = 3000;  // a new image waits this long at most for the frame of its set
window.mvpdViewer = state;  // for tests and the browser console

// ---- colours ---------------------------------------------------------------------------------

// Track id -> a colour that stays the same for that id (golden-ratio hues); id 0 (untracked) grey.
function trackColor(id) {
  if (!id) return new THREE.Color(0.85, 0.85, 0.85);
  return new THREE.Color().setHSL((id * 0.618033988749895) % 1, 0.75, 0.55);
}
const DIM = new THREE.Color(0.22, 0.22, 0.22);

// ---- the 3D scene ----------------------------------------------------------------------------

const container = document.getElementById('scene');
const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(window.devicePixelRatio || 1);
container.appendChild(renderer.domElement);
const labels = new CSS2DRenderer();
labels.domElement.style.position = 'absolute';
labels.domElement.style.top = '0';
labels.domElement.style.pointerEvents = 'none';
container.appendChild(labels.domElement);

const scene3 = new THREE.Scene();
scene3.background = new THREE.Color(0x14161a);
const camera3 = new THREE.PerspectiveCamera(50, 1, 0.05, 200);
camera3.up.set(0, 0, 1);  // the rig's world is z-up
camera3.position.set(6, -8, 5);
const controls = new OrbitControls(camera3, renderer.domElement);
controls.enableDamping = true;

function resize() {
  const w = Math.max(1, container.clientWidth), h = Math.max(1, container.clientHeight);
  renderer.setSize(w, h);
  labels.setSize(w, h);
  camera3.aspect = w / h;
  camera3.updateProjectionMatrix();
}
window.addEventListener('resize', resize);

function label(text, cls) {
  const div = document.createElement('div');
  div.className = 'label ' + (cls || '');
  div.textContent = text;
  return new CSS2DObject(div);
}

const mm = (v) => new THREE.Vector3(v[0] / 1000, v[1] / 1000, v[2] / 1000);

function buildStatic(doc) {
  const vol = doc.volume;
  const size = vol.size.map((s) => s / 1000), center = vol.center.map((c) => c / 1000);
  // Ground grid on z = 0 covering the volume and the cameras, 0.5 m cells.
  let extent = Math.max(size[0], size[1]);
  for (const c of doc.cameras) {
    extent = Math.max(extent, 2 * Math.abs(c.center[0] / 1000 - center[0]) + 1,
                      2 * Math.abs(c.center[1] / 1000 - center[1]) + 1);
  }
  extent = Math.ceil(extent);
  const grid = new THREE.GridHelper(extent, extent * 2, 0x3a4048, 0x262a30);
  grid.rotation.x = Math.PI / 2;  // GridHelper lies in x-z; the floor here is x-y
  grid.position.set(center[0], center[1], 0);
  scene3.add(grid);
  scene3.add(new THREE.AxesHelper(1));  // x red, y green, z blue, 1 m
  const volume = new THREE.LineSegments(
      new THREE.EdgesGeometry(new THREE.BoxGeometry(size[0], size[1], size[2])),
      new THREE.LineBasicMaterial({ color: 0x4a90d9, transparent: true, opacity: 0.6 }));
  volume.position.set(center[0], center[1], center[2]);
  scene3.add(volume);

  for (const cam of doc.cameras) {
    // Frustum: centre to the image corners at 0.4 m depth.
    const depth = 400;
    const corners = [[0, 0], [cam.width, 0], [cam.width, cam.height], [0, cam.height]]
        .map(([u, v]) => mm(unprojectPixel(cam, u, v, depth)));
    const c = mm(cam.center);
    const pts = [];
    for (let i = 0; i < 4; ++i) pts.push(c, corners[i], corners[i], corners[(i + 1) % 4]);
    // A mark on the image's top edge shows which way is up in the image.
    const top = mm(unprojectPixel(cam, cam.width / 2, -cam.height * 0.15, depth));
    pts.push(corners[0], top, top, corners[1]);
    const frustum = new THREE.LineSegments(new THREE.BufferGeometry().setFromPoints(pts),
                                           new THREE.LineBasicMaterial({ color: 0x9fd3ff }));
    frustum.userData.camera = cam.name;
    scene3.add(frustum);
    const l = label(cam.name, 'camera');
    l.position.copy(c).add(new THREE.Vector3(0, 0, 0.12));
    scene3.add(l);
  }
  body.dataset.cameras = String(doc.cameras.length);

  // Look at the volume from outside the cameras.
  controls.target.set(center[0], center[1], Math.min(center[2], 1));
  const r = Math.max(extent, size[2]) * 0.8;
  camera3.position.set(center[0] + 0.6 * r, center[1] - 0.9 * r, 0.7 * r);
  controls.update();
}

// Shared by every drawn person: a bone is a unit cylinder along y, a joint a sphere.
const BONE_GEOMETRY = new THREE.CylinderGeometry(1, 1, 1, 8, 1);
const JOINT_GEOMETRY = new THREE.SphereGeometry(1, 12, 8);
const BONE_RADIUS = 0.018, JOINT_RADIUS = 0.04;  // metres
const Y_AXIS = new THREE.Vector3(0, 1, 0);

// One drawn person, reused from frame to frame: two instanced meshes (bones, joints) and a label,
// updated in place, so drawing allocates nothing per frame.
class PersonView {
  constructor() {
    this.boneMaterial = new THREE.MeshBasicMaterial({ color: 0xffffff });
    this.bones = new THREE.InstancedMesh(BONE_GEOMETRY, this.boneMaterial, MAX_BONES);
    this.joints = new THREE.InstancedMesh(JOINT_GEOMETRY, new THREE.MeshBasicMaterial(),
                                          MAX_JOINTS);
    this.bones.frustumCulled = this.joints.frustumCulled = false;
    this.label = label('');
    this.matrix = new THREE.Matrix4();
    this.color = new THREE.Color();
    this.a = new THREE.Vector3();
    this.b = new THREE.Vector3();
    this.mid = new THREE.Vector3();
    this.scale = new THREE.Vector3();
    this.quat = new THREE.Quaternion();
    scene3.add(this.bones, this.joints, this.label);
    this.hide();
  }
  hide() {
    this.bones.visible = this.joints.visible = this.label.visible = false;
  }
  show(person, bones) {
    const j = person.joints, n = Math.min(MAX_JOINTS, Math.floor(j.length / 4));
    const base = trackColor(person.id);
    const finite = (i) => Number.isFinite(j[4 * i]) && Number.isFinite(j[4 * i + 1]) &&
                          Number.isFinite(j[4 * i + 2]);
    let top = -1, shown = 0;
    for (let i = 0; i < n; ++i) {
      if (!finite(i)) continue;
      this.scale.setScalar(JOINT_RADIUS);
      this.matrix.compose(this.a.set(j[4 * i], j[4 * i + 1], j[4 * i + 2]),
                          this.quat.identity(), this.scale);
      this.joints.setMatrixAt(shown, this.matrix);
      // Shaded by confidence: dark at 0, the track's colour at 1.
      const conf = Math.max(0, Math.min(1, j[4 * i + 3] ?? 0));
      this.joints.setColorAt(shown, this.color.copy(DIM).lerp(base, conf));
      ++shown;
      if (top < 0 || j[4 * i + 2] > j[4 * top + 2]) top = i;
    }
    this.joints.count = shown;
    this.joints.instanceMatrix.needsUpdate = true;
    if (this.joints.instanceColor) this.joints.instanceColor.needsUpdate = true;
    let count = 0;
    for (const [ia, ib] of bones) {
      if (ia >= n || ib >= n || count >= MAX_BONES || !finite(ia) || !finite(ib)) continue;
      this.a.set(j[4 * ia], j[4 * ia + 1], j[4 * ia + 2]);
      this.b.set(j[4 * ib], j[4 * ib + 1], j[4 * ib + 2]);
      this.mid.addVectors(this.a, this.b).multiplyScalar(0.5);
      this.b.sub(this.a);
      const length = this.b.length();
      if (!(length > 1e-6)) continue;
      this.quat.setFromUnitVectors(Y_AXIS, this.b.divideScalar(length));
      this.matrix.compose(this.mid, this.quat, this.scale.set(BONE_RADIUS, length, BONE_RADIUS));
      this.bones.setMatrixAt(count++, this.matrix);
    }
    this.bones.count = count;
    this.bones.instanceMatrix.needsUpdate = true;
    this.boneMaterial.color.copy(base);
    this.label.element.textContent = person.id ? String(person.id) : 'id 0';
    this.label.element.style.color = '#' + base.getHexString();
    if (top >= 0) this.label.position.set(j[4 * top], j[4 * top + 1], j[4 * top + 2] + 0.2);
    this.bones.visible = this.joints.visible = true;
    this.label.visible = top >= 0;
  }
}
const people = [];

function drawFrame(frame) {
  const persons = frame.persons;
  while (people.length < persons.length) people.push(new PersonView());
  for (let i = 0; i < people.length; ++i) {
    if (i < persons.length) people[i].show(persons[i], state.bones);
    else people[i].hide();
  }
  body.dataset.persons = String(persons.length);
}

// ---- preview tiles ---------------------------------------------------------------------------

const tiles = new Map();  // camera name -> {cam, canvas, ctx, image}

function buildTiles(doc) {
  const root = document.getElementById('tiles');
  const width = (doc.preview && doc.preview.width) || 320;
  for (const cam of doc.cameras) {
    const div = document.createElement('div');
    div.className = 'tile';
    const canvas = document.createElement('canvas');
    canvas.width = width;
    canvas.height = Math.round(width * cam.height / cam.width);
    const name = document.createElement('span');
    name.className = 'label camera';
    name.textContent = cam.name;
    div.append(canvas, name);
    root.append(div);
    tiles.set(cam.name, { cam, canvas, ctx: canvas.getContext('2d'), image: null });
  }
}

// A tile shows its camera's image with the skeletons of the same frame set (the preview's seq is
// the pose frame's seq), so what it shows is the calibration, not the latency: a new image is
// held back until its frame has arrived (at most IMAGE_WAIT_MS). Without an image, or without
// that frame, the latest frame is drawn.
function drawTile(tile) {
  const { cam, canvas, ctx } = tile;
  const p = tile.pending;
  if (p && (state.history.has(p.seq) || performance.now() - p.at > IMAGE_WAIT_MS)) {
    tile.image = p.image;
    tile.imageSeq = p.seq;
    tile.pending = null;
  }
  ctx.fillStyle = '#000';
  ctx.fillRect(0, 0, canvas.width, canvas.height);
  if (tile.image) ctx.drawImage(tile.image, 0, 0, canvas.width, canvas.height);
  const frame = (tile.image && state.history.get(tile.imageSeq)) || state.lastFrame;
  if (!frame) return;
  // Calibration pixels -> tile pixels (the preview is the camera image, downscaled).
  const sx = canvas.width / cam.width, sy = canvas.height / cam.height;
  ctx.lineWidth = 2;
  for (const p of frame.persons) {
    const j = p.joints, n = Math.floor(j.length / 4);
    const uv = new Array(n);
    for (let i = 0; i < n; ++i) {
      if (!Number.isFinite(j[4 * i]) || !Number.isFinite(j[4 * i + 1]) ||
          !Number.isFinite(j[4 * i + 2])) {
        uv[i] = null;
        continue;
      }
      const q = projectPoint(cam, [j[4 * i] * 1000, j[4 * i + 1] * 1000, j[4 * i + 2] * 1000]);
      uv[i] = q[2] > 0 ? [q[0] * sx, q[1] * sy] : null;  // behind the camera: not drawn
    }
    const color = '#' + trackColor(p.id).getHexString();
    ctx.strokeStyle = color;
    ctx.beginPath();
    for (const [a, b] of state.bones) {
      if (!uv[a] || !uv[b]) continue;
      ctx.moveTo(uv[a][0], uv[a][1]);
      ctx.lineTo(uv[b][0], uv[b][1]);
    }
    ctx.stroke();
    ctx.fillStyle = color;
    for (let i = 0; i < n; ++i) {
      if (!uv[i]) continue;
      ctx.globalAlpha = 0.25 + 0.75 * Math.max(0, Math.min(1, j[4 * i + 3] ?? 0));
      ctx.fillRect(uv[i][0] - 2, uv[i][1] - 2, 4, 4);
    }
    ctx.globalAlpha = 1;
  }
}

function onPreview(m) {
  const tile = tiles.get(m.camera);
  if (!tile) return;
  const img = new Image();
  img.onload = () => {
    tile.pending = { image: img, seq: m.seq, at: performance.now() };
    state.previewImages.add(m.camera);
    body.dataset.previewImages = String(state.previewImages.size);
    state.tilesDirty = true;
  };
  img.src = 'preview/' + encodeURIComponent(m.camera) + '.jpg?seq=' + m.seq;
}

// ---- status panel ----------------------------------------------------------------------------

function median(values, q) {
  if (!values.length) return NaN;
  const s = [...values].sort((a, b) => a - b);
  return s[Math.min(s.length - 1, Math.floor(q * s.length))];
}
const fmt = (v, d = 1) => (Number.isFinite(v) ? v.toFixed(d) : '–');
function pushBounded(list, v, n = 100) {
  list.push(v);
  if (list.length > n) list.shift();
}

function renderStatus() {
  const s = state.lastStatus;
  const stale = !s || performance.now() - state.lastStatusAt > STALE_MS;
  const word = !s ? (state.connected ? 'waiting' : 'disconnected') : stale ? 'stale' : s.state;
  const el = document.getElementById('state');
  el.textContent = word;
  el.className = 'state ' + word;
  body.dataset.state = word;
  const times = state.frameTimes;
  const rate = times.length > 1 ? (times.length - 1) / ((times[times.length - 1] - times[0]) / 1000)
                                : NaN;
  const rows = [
    ['inference', s ? fmt(s.inference_fps) + ' sets/s' : '–'],
    ['inference p50 / p99', s ? fmt(s.inference_p50_ms, 0) + ' / ' + fmt(s.inference_p99_ms, 0) +
                                ' ms' : '–'],
    ['end-to-end p50 / p99', fmt(median(state.latencies, 0.5), 0) + ' / ' +
                             fmt(median(state.latencies, 0.99), 0) + ' ms'],
    ['to this viewer p50', fmt(median(state.viewerLatencies, 0.5), 0) + ' ms'],
    ['sync drops', s ? String(s.sync_drops) : '–'],
    ['published / drops', s ? s.frames_published + ' / ' + s.publish_drops : '–'],
    ['frames received', String(state.frames) + ' (' + fmt(rate) + '/s)'],
    ['persons', body.dataset.persons],
  ];
  document.querySelector('#pipeline tbody').innerHTML =
      rows.map(([k, v]) => `<tr><td>${k}</td><td>${v}</td></tr>`).join('');
  const cams = s ? s.cameras : [];
  const tb = document.querySelector('#cameras tbody');
  tb.replaceChildren(...cams.map((c) => {
    const tr = document.createElement('tr');
    for (const v of [c.name, fmt(c.fps), String(c.frames), String(c.drops)]) {
      const td = document.createElement('td');
      td.textContent = v;
      tr.append(td);
    }
    return tr;
  }));
}

// ---- the stream ------------------------------------------------------------------------------

function handle(m) {
  switch (m.type) {
    case 'frame':
      state.frames += 1;
      state.lastFrame = m;
      state.history.set(m.seq, m);
      if (state.history.size > HISTORY) state.history.delete(state.history.keys().next().value);
      body.dataset.frames = String(state.frames);
      pushBounded(state.latencies, (m.publish_ns - m.stamp_ns) / 1e6);
      pushBounded(state.viewerLatencies, (m.receive_ns - m.stamp_ns) / 1e6);
      pushBounded(state.frameTimes, performance.now(), 30);
      drawFrame(m);
      state.tilesDirty = true;
      break;
    case 'skeleton':
      state.bones = m.bones;
      break;
    case 'status':
      state.lastStatus = m;
      state.lastStatusAt = performance.now();
      break;
    case 'preview':
      onPreview(m);
      break;
  }
}

function connect() {
  const events = new EventSource('events');
  events.onopen = async () => {
    state.connected = true;
    // What was published before this connection: the skeleton, the latest status and images.
    try {
      const snapshot = await (await fetch('snapshot.json', { cache: 'no-store' })).json();
      for (const m of snapshot) handle(m);
    } catch (e) {
      console.warn('snapshot', e);
    }
  };
  events.onmessage = (e) => handle(JSON.parse(e.data));
  events.onerror = () => { state.connected = false; };  // EventSource reconnects by itself
}

async function main() {
  resize();
  const doc = await (await fetch('scene.json', { cache: 'no-store' })).json();
  state.scene = doc;
  document.getElementById('rig').textContent = doc.rig;
  body.dataset.projectionError = String(projectionError(doc));
  buildStatic(doc);
  buildTiles(doc);
  connect();
  setInterval(renderStatus, 500);
  renderStatus();
  renderer.setAnimationLoop(() => {
    controls.update();
    renderer.render(scene3, camera3);
    labels.render(scene3, camera3);
    if (state.tilesDirty) {
      state.tilesDirty = false;
      for (const t of tiles.values()) drawTile(t);
    }
  });
}

main().catch((e) => {
  body.dataset.state = 'error';
  document.getElementById('state').textContent = 'error: ' + e.message;
  console.error(e);
});
