// softsole replay: draws the scene that cosim/replay.py packed into this page.
// three.js (vendored, MIT) arrives gzip + base64 in #replay-libs and is imported from
// blob URLs, so the page needs no network. Units: m, s, N; world z up.
// window.replay is the page's API (used by the tests and the screenshot helper).

const $ = (id) => document.getElementById(id);

function fail(msg) {
  const el = $('error');
  el.textContent = 'replay: ' + msg;
  el.style.display = 'block';
  console.error('replay: ' + msg);
}

async function gunzip(b64) {
  const bin = atob(b64);
  const bytes = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
  const stream = new Blob([bytes]).stream().pipeThrough(new DecompressionStream('gzip'));
  return await new Response(stream).arrayBuffer();
}

const TYPED = { f4: Float32Array, f8: Float64Array, u1: Uint8Array, i4: Int32Array };

async function unpack(spec) {
  const buf = await gunzip(spec.b64);
  const a = new TYPED[spec.dtype](buf);
  a.shape = spec.shape;
  return a;
}

async function loadThree() {
  const libs = JSON.parse($('replay-libs').textContent);
  const text = async (b64) => new TextDecoder().decode(await gunzip(b64));
  const url = (src) => URL.createObjectURL(new Blob([src], { type: 'text/javascript' }));
  const core = url(await text(libs.core));
  const mod = url((await text(libs.module)).split("'./three.core.js'").join(JSON.stringify(core)));
  const orbit = url((await text(libs.orbit)).split("from 'three'").join('from ' + JSON.stringify(mod)));
  const THREE = await import(mod);
  const { OrbitControls } = await import(orbit);
  return { THREE, OrbitControls };
}

// coolwarm-like ramp, s in [0, 1]
const RAMP = [[0.231, 0.298, 0.753], [0.553, 0.690, 0.996], [0.949, 0.796, 0.718],
              [0.957, 0.604, 0.482], [0.706, 0.016, 0.149]];
function ramp(s, out) {
  s = Math.min(1, Math.max(0, s)) * (RAMP.length - 1);
  const i = Math.min(RAMP.length - 2, Math.floor(s)), a = s - i;
  for (let k = 0; k < 3; k++) out[k] = RAMP[i][k] * (1 - a) + RAMP[i + 1][k] * a;
  return out;
}

const SIDE_COLOR = { right: 0xe0883a, left: 0x4a7fc1, centre: 0x9aa3ad };

async function main() {
  const S = JSON.parse($('replay-scene').textContent);
  const { THREE, OrbitControls } = await loadThree();
  THREE.Object3D.DEFAULT_UP.set(0, 0, 1);

  const T = await unpack(S.t);
  const F = T.length;
  const POS = await unpack(S.pos), QUAT = await unpack(S.quat);
  const B = S.frames_names.length;
  const M = {};
  for (const [k, v] of Object.entries(S.markers)) M[k] = await unpack(v);
  const COMP = await unpack(S.sole.compression);
  const PTS = await unpack(S.sole.points);
  const NP = PTS.length / 3;
  const SS = S.sole.surface;  // the flexible soles' deformed foam (replay_flexible.js)
  const SURF = SS ? {
    X: await unpack(SS.nodes), SH: await unpack(SS.shape), Q: await unpack(SS.eta),
    bottom: await unpack(SS.bottom), foam: await unpack(SS.foam), NB: SS.n_bottom, NM: SS.shape.shape[2],
  } : null;
  const PH = S.phases ? await unpack(S.phases.codes) : null;

  // ------------------------------------------------------------------ renderer
  const canvas = $('view');
  let renderer;
  try {
    renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
  } catch (e) {
    fail('WebGL is not available in this browser (' + e.message + ')');
    return;
  }
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0xf4f5f7);
  const camera = new THREE.PerspectiveCamera(35, 1, 0.01, 60);
  scene.add(new THREE.HemisphereLight(0xffffff, 0x8a8f99, 2.2));
  const sun = new THREE.DirectionalLight(0xffffff, 1.6);
  sun.position.set(2, -3, 5);
  scene.add(sun);

  // ------------------------------------------------------------------ terrain
  const ter = S.terrain;
  const [ax0, ax1, ay0, ay1] = ter.area;
  const groundZ = ter.z;
  const plane = new THREE.Mesh(new THREE.PlaneGeometry(ax1 - ax0, ay1 - ay0),
    new THREE.MeshLambertMaterial({ color: 0xd9dcd3 }));
  plane.position.set((ax0 + ax1) / 2, (ay0 + ay1) / 2, groundZ);
  plane.name = 'ground';
  scene.add(plane);
  const grid = new THREE.GridHelper(Math.max(ax1 - ax0, ay1 - ay0), Math.round(Math.max(ax1 - ax0, ay1 - ay0) / 0.1),
    0xb9bdb4, 0xc8ccc3);
  grid.rotation.x = Math.PI / 2;
  grid.position.set((ax0 + ax1) / 2, (ay0 + ay1) / 2, groundZ + 0.0005);
  grid.name = 'grid';
  scene.add(grid);
  if (ter.plank) {
    const p = ter.plank, h = Math.max(0.002, p.top - groundZ);
    const plank = new THREE.Mesh(new THREE.BoxGeometry(p.x_end - p.x_start, p.y[1] - p.y[0], h),
      new THREE.MeshLambertMaterial({ color: 0xb58b5a }));
    plank.position.set((p.x_start + p.x_end) / 2, (p.y[0] + p.y[1]) / 2, p.top - h / 2);
    plank.name = 'plank';
    scene.add(plank);
  }
  if (ter.gravel) {
    const g = ter.gravel;
    const C = await unpack(g.centers), A = await unpack(g.semi_axes), Y = await unpack(g.yaw);
    const n = Y.length;
    const stones = new THREE.InstancedMesh(new THREE.SphereGeometry(1, 12, 8),
      new THREE.MeshLambertMaterial({ color: 0xffffff }), n);
    const m = new THREE.Matrix4(), q = new THREE.Quaternion(), z = new THREE.Vector3(0, 0, 1);
    const col = new THREE.Color();
    for (let i = 0; i < n; i++) {
      q.setFromAxisAngle(z, Y[i]);
      m.compose(new THREE.Vector3(C[3 * i], C[3 * i + 1], C[3 * i + 2]), q,
        new THREE.Vector3(A[3 * i], A[3 * i + 1], A[3 * i + 2]));
      stones.setMatrixAt(i, m);
      const v = 0.52 + 0.18 * (((i * 2654435761) >>> 0) % 1000) / 1000;
      stones.setColorAt(i, col.setRGB(v, v * 0.95, v * 0.88));
    }
    stones.name = 'stones';
    scene.add(stones);
  }

  // ------------------------------------------------------------------ robot
  const frames = [];
  const byName = {};
  for (const b of S.bodies) byName[b.name] = b;
  for (let j = 0; j < B; j++) {
    const name = S.frames_names[j];
    const grp = new THREE.Group();
    grp.name = name;
    const b = byName[name];
    if (b) {
      const geo = new THREE.BoxGeometry(b.box[0], b.box[1], b.box[2]);
      const dark = name.endsWith('_foot');
      const c = new THREE.Color(SIDE_COLOR[b.side]);
      if (dark) c.multiplyScalar(0.75);
      const mesh = new THREE.Mesh(geo, new THREE.MeshLambertMaterial({ color: c }));
      mesh.position.set(b.center[0], b.center[1], b.center[2]);
      mesh.name = name + ':box';
      grp.add(mesh);
      const edges = new THREE.LineSegments(new THREE.EdgesGeometry(geo),
        new THREE.LineBasicMaterial({ color: 0x2b3038, transparent: true, opacity: 0.5 }));
      edges.position.copy(mesh.position);
      grp.add(edges);
    }
    scene.add(grp);
    frames.push(grp);
  }
  // soles: foam block + contact points on the sole frames (flexible soles: the deformed foam)
  const sole = S.sole;
  const soleMeshes = [];
  const pitch = sole.pitch;
  for (const [f, frameName] of [[0, 'r_sole'], [1, 'l_sole']]) {
    const grp = frames[S.frames_names.indexOf(frameName)];
    if (SURF) {
      soleMeshes.push(makeFlexibleSole(THREE, SURF, grp, frameName));
      continue;
    }
    if (sole.thickness > 0) {
      const foam = new THREE.Mesh(new THREE.BoxGeometry(sole.length, sole.width, sole.thickness),
        new THREE.MeshLambertMaterial({ color: 0x3a3f47, transparent: true, opacity: 0.28, depthWrite: false }));
      foam.position.set(0, 0, -sole.thickness / 2);
      foam.name = frameName + ':foam';
      grp.add(foam);
    }
    const pts = new THREE.InstancedMesh(new THREE.BoxGeometry(0.75 * pitch[0], 0.75 * pitch[1], 0.0015),
      new THREE.MeshBasicMaterial({ color: 0xffffff }), NP);
    const m = new THREE.Matrix4();
    for (let i = 0; i < NP; i++) {
      m.makeTranslation(PTS[3 * i], PTS[3 * i + 1], PTS[3 * i + 2] - 0.0008);
      pts.setMatrixAt(i, m);
      pts.setColorAt(i, new THREE.Color(0x3b4cc0));
    }
    pts.name = frameName + ':points';
    grp.add(pts);
    soleMeshes.push(pts);
  }

  // ------------------------------------------------------------------ markers
  const sphere = (r, color, wire, name) => {
    const s = new THREE.Mesh(new THREE.SphereGeometry(r, 20, 14),
      new THREE.MeshBasicMaterial({ color, wireframe: !!wire, depthTest: false }));
    s.name = name;
    s.renderOrder = 10;
    scene.add(s);
    return s;
  };
  const disc = (r, color, ring, name) => {
    const geo = ring ? new THREE.RingGeometry(r * 0.6, r, 32) : new THREE.CircleGeometry(r, 32);
    const d = new THREE.Mesh(geo, new THREE.MeshBasicMaterial({ color, side: THREE.DoubleSide, depthTest: false }));
    d.name = name;
    d.renderOrder = 10;
    scene.add(d);
    return d;
  };
  const mk = {
    com: sphere(0.025, 0xd62728, false, 'com'),
    com_ref: M.com_ref ? sphere(0.032, 0x2ca02c, true, 'com_ref') : null,
    zmp_meas: M.zmp_meas ? disc(0.014, 0x9b1fb5, false, 'zmp_meas') : null,
    zmp_ref: M.zmp_ref ? disc(0.022, 0x17becf, true, 'zmp_ref') : null,
  };
  const cops = [], arrows = [];
  for (const [f, foot] of [[0, 'right'], [1, 'left']]) {
    cops.push(sphere(0.008, 0x111111, false, 'cop_' + foot));
    const a = new THREE.ArrowHelper(new THREE.Vector3(0, 0, 1), new THREE.Vector3(), 0.1, 0xf2b705, 0.04, 0.025);
    a.name = 'force_' + foot;
    for (const part of [a.line, a.cone]) { part.material.depthTest = false; part.renderOrder = 11; }
    scene.add(a);
    arrows.push(a);
  }
  const supGeo = new THREE.BufferGeometry();
  supGeo.setAttribute('position', new THREE.BufferAttribute(new Float32Array(8 * 3), 3));
  const support = new THREE.LineLoop(supGeo, new THREE.LineBasicMaterial({ color: 0x1f77b4, depthTest: false }));
  support.name = 'support';
  support.renderOrder = 9;
  support.frustumCulled = false;
  scene.add(support);
  const pathLine = async (spec, color, name) => {
    const P = await unpack(spec);
    const g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.BufferAttribute(P, 3));
    const l = new THREE.Line(g, new THREE.LineBasicMaterial({ color, transparent: true, opacity: 0.6 }));
    l.name = name;
    scene.add(l);
    return l;
  };
  await pathLine(S.paths.com, 0xd62728, 'com_path');
  if (S.paths.com_ref) await pathLine(S.paths.com_ref, 0x2ca02c, 'com_ref_path');
  if (S.fall) {
    const [fx, fy] = S.fall.xy;
    const ring = disc(0.15, 0xb3261e, true, 'fall');
    ring.position.set(fx, fy, groundZ + 0.003);
    const pole = new THREE.Mesh(new THREE.CylinderGeometry(0.006, 0.006, 1.2, 8),
      new THREE.MeshBasicMaterial({ color: 0xb3261e }));
    pole.rotation.x = Math.PI / 2;
    pole.position.set(fx, fy, groundZ + 0.6);
    pole.name = 'fall_pole';
    scene.add(pole);
  }

  const rgb = [0, 0, 0], col = new THREE.Color();
  // ------------------------------------------------------------------ sole map (2-D panel)
  const solePanel = $('sole-map');
  const sctx = solePanel.getContext('2d');
  function drawSoles(i, j, a) {
    const W = solePanel.width, H = solePanel.height;
    const sc = Math.min((H - 24) / sole.length, (W / 2 - 16) / sole.width);
    sctx.clearRect(0, 0, W, H);
    sctx.font = '11px system-ui, sans-serif';
    sctx.textAlign = 'center';
    sctx.fillStyle = '#1d232b';
    for (const [f, label, cxf] of [[0, 'right', 0.75], [1, 'left', 0.25]]) {
      const cx = W * cxf, cy = 4 + (H - 20) / 2;
      sctx.strokeStyle = '#6b7280';
      sctx.strokeRect(cx - (sole.width / 2) * sc, cy - (sole.length / 2) * sc, sole.width * sc, sole.length * sc);
      for (let p = 0; p < NP; p++) {
        const c = (COMP[(i * 2 + f) * NP + p] * (1 - a) + COMP[(j * 2 + f) * NP + p] * a) / 255;
        ramp(c, rgb);
        sctx.fillStyle = `rgb(${(255 * rgb[0]) | 0},${(255 * rgb[1]) | 0},${(255 * rgb[2]) | 0})`;
        const u = cx - PTS[3 * p + 1] * sc, v = cy - PTS[3 * p] * sc;
        sctx.fillRect(u - 0.4 * pitch[1] * sc, v - 0.4 * pitch[0] * sc, 0.8 * pitch[1] * sc, 0.8 * pitch[0] * sc);
      }
      sctx.fillStyle = '#1d232b';
      sctx.fillText(label, cx, H - 4);
    }
  }

  // ------------------------------------------------------------------ state at t
  const pa = new THREE.Vector3(), pb = new THREE.Vector3();
  const qa = new THREE.Quaternion(), qb = new THREE.Quaternion();

  function frameAt(t) {
    if (!(t > T[0])) return [0, 1, 0];
    if (t >= T[F - 1]) return [F - 1, F - 1, 0];
    let lo = 0, hi = F - 1;
    while (hi - lo > 1) { const mid = (lo + hi) >> 1; if (T[mid] <= t) lo = mid; else hi = mid; }
    return [lo, hi, (t - T[lo]) / (T[hi] - T[lo])];
  }
  function vec(A, n, i, k, out) { const o = (i * n + k) * 3; return out.set(A[o], A[o + 1], A[o + 2]); }
  function lerpAt(A, n, k, i, j, a, out) {
    vec(A, n, i, k, pa); vec(A, n, j, k, pb);
    const okA = Number.isFinite(pa.x), okB = Number.isFinite(pb.x);
    if (okA && okB) return out.lerpVectors(pa, pb, a);
    if (okA && (a < 0.5 || !okB)) return out.copy(pa);
    if (okB) return out.copy(pb);
    return null;
  }
  const tmp = new THREE.Vector3(), fv = new THREE.Vector3();
  let current = 0;

  function apply(t) {
    current = Math.min(Math.max(t, 0), S.duration);
    const [i, j, a] = frameAt(current);
    for (let k = 0; k < B; k++) {
      const g = frames[k];
      vec(POS, B, i, k, pa); vec(POS, B, j, k, pb);
      g.position.lerpVectors(pa, pb, a);
      let o = (i * B + k) * 4; qa.set(QUAT[o], QUAT[o + 1], QUAT[o + 2], QUAT[o + 3]);
      o = (j * B + k) * 4; qb.set(QUAT[o], QUAT[o + 1], QUAT[o + 2], QUAT[o + 3]);
      g.quaternion.slerpQuaternions(qa, qb, a);
    }
    for (let f = 0; f < 2; f++) {
      const pts = soleMeshes[f];
      if (SURF) {
        deformFlexibleSole(SURF, pts, f, i, j, a, (ff, p, out) =>
          ramp((COMP[(i * 2 + ff) * NP + p] * (1 - a) + COMP[(j * 2 + ff) * NP + p] * a) / 255, out));
        continue;
      }
      for (let p = 0; p < NP; p++) {
        const c = (COMP[(i * 2 + f) * NP + p] * (1 - a) + COMP[(j * 2 + f) * NP + p] * a) / 255;
        ramp(c, rgb);
        pts.setColorAt(p, col.setRGB(rgb[0], rgb[1], rgb[2]));
      }
      pts.instanceColor.needsUpdate = true;
    }
    drawSoles(i, j, a);
    const place = (obj, A, n, k) => {
      if (!obj) return;
      const v = lerpAt(A, n, k, i, j, a, tmp);
      obj.visible = v !== null;
      if (v) obj.position.copy(v);
    };
    place(mk.com, M.com, 1, 0);
    place(mk.com_ref, M.com_ref, 1, 0);
    place(mk.zmp_meas, M.zmp_meas, 1, 0);
    place(mk.zmp_ref, M.zmp_ref, 1, 0);
    for (let f = 0; f < 2; f++) {
      const c = lerpAt(M.cop, 2, f, i, j, a, new THREE.Vector3());
      const force = lerpAt(M.force, 2, f, i, j, a, fv);
      const mag = force ? force.length() : 0;
      const show = c !== null && mag > 1.0;
      cops[f].visible = show;
      arrows[f].visible = show;
      if (show) {
        cops[f].position.copy(c);
        arrows[f].position.copy(c);
        arrows[f].setDirection(force.clone().divideScalar(mag));
        const len = Math.max(0.02, mag * S.force_scale_m_per_n);
        arrows[f].setLength(len, Math.min(0.04, 0.4 * len), Math.min(0.025, 0.25 * len));
      }
    }
    const near = a < 0.5 ? i : j;
    const cnt = M.support_count[near];
    const arr = supGeo.attributes.position.array;
    for (let v = 0; v < 8 * 3; v++) arr[v] = M.support[near * 24 + v];
    supGeo.attributes.position.needsUpdate = true;
    supGeo.setDrawRange(0, cnt);
    support.visible = cnt >= 2;
    if (follow.checked) setView(viewSel.value, false);
    $('slider').value = current;
    $('time').textContent = `t = ${current.toFixed(3)} s / ${S.duration.toFixed(2)} s`;
    $('phase').textContent = PH ? S.phases.names[PH[near]] : '';
  }

  // ------------------------------------------------------------------ camera
  const COMP_PATH = await unpack(S.paths.com);
  let cx = 0, cy = 0;
  for (let i = 0; i < F; i++) { cx += COMP_PATH[3 * i]; cy += COMP_PATH[3 * i + 1]; }
  const centre = new THREE.Vector3(cx / F, cy / F, groundZ + 0.62);
  const VIEWS = {
    three_quarter: [2.0, -2.6, 0.9], side: [0, -4.6, 0.25], front: [4.6, 0, 0.25], top: [0.001, -0.001, 5.0],
  };
  const controls = new OrbitControls(camera, renderer.domElement);
  const follow = $('follow'), viewSel = $('viewsel');
  // setView(name[, distance in m]): a preset camera looking at the walk's centre
  function setView(name, reset = true) {
    if (!VIEWS[name]) throw new Error('unknown view ' + name + '; allowed: ' + Object.keys(VIEWS).join(', '));
    const target = centre.clone();
    if (follow.checked) { target.x = mk.com.position.x; target.y = mk.com.position.y; }
    let off = camera.position.clone().sub(controls.target);
    if (reset !== false) {
      off = new THREE.Vector3(...VIEWS[name]);
      if (typeof reset === 'number' && reset > 0) off.setLength(reset);
    }
    controls.target.copy(target);
    camera.position.copy(target).add(off);
    camera.lookAt(target);
    controls.update();
    viewSel.value = name;
  }

  function resize() {
    const w = window.innerWidth, h = window.innerHeight;
    renderer.setSize(w, h, false);
    camera.aspect = w / h;
    camera.updateProjectionMatrix();
  }
  function render() { renderer.render(scene, camera); }
  let pending = false;
  function requestRender() {
    if (pending) return;
    pending = true;
    requestAnimationFrame(() => { pending = false; render(); });
  }
  controls.addEventListener('change', requestRender);
  window.addEventListener('resize', () => { resize(); requestRender(); });

  // ------------------------------------------------------------------ playback
  let playing = false, last = 0, speed = 1;
  function loop(now) {
    if (!playing) return;
    const dt = (now - last) / 1000;
    last = now;
    let t = current + dt * speed;
    if (t >= S.duration) { t = S.duration; pause(); }
    apply(t);
    render();
    if (playing) requestAnimationFrame(loop);
  }
  function play() {
    if (playing) return;
    if (current >= S.duration) apply(0);
    playing = true;
    $('play').textContent = 'pause';
    last = performance.now();
    requestAnimationFrame(loop);
  }
  function pause() { playing = false; $('play').textContent = 'play'; }
  function setTime(t) { apply(Number(t)); render(); return current; }

  // ------------------------------------------------------------------ HUD
  const run = S.run;
  $("run-title").textContent = `${run.scenario} · ${run.mode} mode · ${run.sole} sole · seed ${run.seed}`;
  const vd = $('verdict');
  vd.textContent = S.verdict.text;
  vd.className = S.verdict.kind;
  $('failure').textContent = [S.verdict.failure, S.verdict.error].filter(Boolean).join('; ') +
    (S.non_sole_contact_t !== null ? ` · non-sole contact from ${S.non_sole_contact_t.toFixed(2)} s` : '');
  const tbl = $('metrics');
  for (const [label, value] of S.verdict.metrics) {
    const tr = tbl.insertRow();
    tr.insertCell().textContent = label;
    tr.insertCell().textContent = value;
  }
  const legend = $('legend');
  const item = (color, text, ring) => {
    const d = document.createElement('div');
    const sw = document.createElement('span');
    sw.className = 'sw';
    sw.style.background = ring ? 'transparent' : color;
    if (ring) sw.style.border = '3px solid ' + color;
    d.appendChild(sw);
    d.appendChild(document.createTextNode(text));
    legend.appendChild(d);
  };
  item('#d62728', 'COM (true) and its path');
  if (M.com_ref) item('#2ca02c', 'COM reference', true);
  if (M.zmp_meas) item('#9b1fb5', 'ZMP measured (F/T sensors)');
  if (M.zmp_ref) item('#17becf', 'ZMP reference', true);
  item('#f2b705', `contact force at CoP (${(S.force_scale_m_per_n * 1000).toFixed(0)} mm per N)`);
  item('#1f77b4', 'support polygon', true);
  item('#e0883a', 'right leg · arm');
  item('#4a7fc1', 'left leg · arm');
  if (S.fall) item('#b3261e', `fall at ${S.fall.t.toFixed(2)} s`, true);
  const note = document.createElement('div');
  note.style.display = 'block';
  note.innerHTML = '';
  note.appendChild(document.createTextNode(
    `sole: ${sole.note}, 0 … ${(sole.compression_scale_m * 1000).toFixed(2)} mm ` +
    `(deepest ${(sole.compression_max_m * 1000).toFixed(2)} mm)`));
  const rampDiv = document.createElement('div');
  rampDiv.id = 'ramp';
  note.appendChild(rampDiv);
  legend.appendChild(note);

  const slider = $('slider');
  slider.max = S.duration;
  slider.addEventListener('input', () => { pause(); setTime(slider.value); });
  $('play').addEventListener('click', () => (playing ? pause() : play()));
  $('speed').addEventListener('change', (e) => { speed = Number(e.target.value); });
  viewSel.addEventListener('change', () => { setView(viewSel.value); render(); });
  follow.addEventListener('change', () => { setView(viewSel.value, false); render(); });
  if (S.fall) {
    const tick = $('fall-tick');
    tick.style.display = 'block';
    tick.style.left = `${(100 * S.fall.t) / S.duration}%`;
    const btn = $('goto-fall');
    btn.style.display = 'inline-block';
    btn.addEventListener('click', () => { pause(); setTime(S.fall.t); });
  }
  window.addEventListener('keydown', (e) => {
    if (e.target.tagName === 'SELECT') return;
    if (e.code === 'Space') { e.preventDefault(); playing ? pause() : play(); }
    const step = F > 1 ? T[1] - T[0] : 0.02;
    if (e.code === 'ArrowRight') { pause(); setTime(current + step); }
    if (e.code === 'ArrowLeft') { pause(); setTime(current - step); }
  });

  resize();
  apply(0);
  setView('three_quarter');
  render();

  function screenRect(name) {
    const obj = scene.getObjectByName(name);
    if (!obj) throw new Error('no object named ' + name);
    obj.updateWorldMatrix(true, true);
    const box = new THREE.Box3().setFromObject(obj);
    const w = window.innerWidth, h = window.innerHeight;
    let x0 = Infinity, y0 = Infinity, x1 = -Infinity, y1 = -Infinity;
    for (const sx of [box.min.x, box.max.x]) for (const sy of [box.min.y, box.max.y])
      for (const sz of [box.min.z, box.max.z]) {
        const v = new THREE.Vector3(sx, sy, sz).project(camera);
        const px = ((v.x + 1) / 2) * w, py = ((1 - v.y) / 2) * h;
        x0 = Math.min(x0, px); x1 = Math.max(x1, px); y0 = Math.min(y0, py); y1 = Math.max(y1, py);
      }
    return { x0, y0, x1, y1, visible: obj.visible };
  }
  window.replay = {
    ready: true, THREE, scene, camera, renderer, controls, setTime, setView, play, pause, render,
    get time() { return current; },
    get playing() { return playing; },
    frameTimes: Array.from(T),
    ticks: Array.from(await unpack(S.ticks)),
    duration: S.duration,
    fall: S.fall,
    bodyNames: S.bodies.map((b) => b.name),
    worldPosition(name) {
      const o = scene.getObjectByName(name);
      if (!o) throw new Error('no object named ' + name);
      const v = new THREE.Vector3();
      o.getWorldPosition(v);
      return [v.x, v.y, v.z];
    },
    screenRect,
  };
}

main().catch((e) => fail(e && e.stack ? e.stack : String(e)));
