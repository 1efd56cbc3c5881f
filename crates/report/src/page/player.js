// The modevo player: the front explorer (an SVG scatter of dis vs rem) and the 3D playback
// of recorded runs (three.js). The data is the JSON in #modevo-data, written by
// src/report/view.rs; its numbers are quantised and delta-coded (see there).
(function () {
  'use strict';
  const DATA = JSON.parse(document.getElementById('modevo-data').textContent);
  const Q = DATA.quanta;
  const RUN_COLOURS = ['#1f77b4', '#ff7f0e', '#2ca02c', '#d62728', '#9467bd', '#8c564b',
    '#e377c2', '#7f7f7f', '#bcbd22', '#17becf'];
  const $ = (id) => document.getElementById(id);

  // ---- decoding -------------------------------------------------------------------
  function cumsum(ints, width, scale) {
    const out = new Float64Array(ints.length);
    const acc = new Array(width).fill(0);
    for (let i = 0; i < ints.length; i++) {
      const k = i % width;
      acc[k] += ints[i];
      out[i] = acc[k] * scale;
    }
    return out;
  }

  function decodeRun(run, modules) {
    if (run.decoded) return run.decoded;
    const n = run.t.length;
    const com = cumsum(run.com, 3, Q.com);
    const raw = cumsum(run.pose, 7 * modules, 1);
    const pose = new Float64Array(raw.length);
    for (let i = 0; i < raw.length; i++) {
      pose[i] = raw[i] * ((i % 7) < 3 ? Q.position : Q.quat);
    }
    run.decoded = { n, com, pose };
    return run.decoded;
  }

  // ---- the 3D scene -----------------------------------------------------------------
  const canvas = $('view');
  const renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
  renderer.setPixelRatio(1);
  renderer.setSize(canvas.width, canvas.height, false);
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0xdde4ea);
  const camera = new THREE.PerspectiveCamera(45, canvas.width / canvas.height, 0.03, 100);
  camera.up.set(0, 0, 1);
  scene.add(new THREE.HemisphereLight(0xffffff, 0x667788, 0.7));
  const sun = new THREE.DirectionalLight(0xffffff, 0.8);
  sun.position.set(2, -3, 5);
  scene.add(sun);

  // The floor, then its grids (10 cm and 1 m) drawn over it without a depth test, then
  // everything else (render order), so the lines never fight the floor for depth.
  const floor = new THREE.Mesh(new THREE.PlaneGeometry(40, 40),
    new THREE.MeshLambertMaterial({ color: 0xc8c8c0 }));
  floor.renderOrder = -2;
  scene.add(floor);
  // In 0.5 m pieces: software GL (SwiftShader) drops whole lines that pass behind the camera.
  [[0.1, 5, 0xb4b4ac], [1, 10, 0x808078]].forEach(([step, half, colour]) => {
    const pts = [];
    for (let i = -Math.round(half / step); i <= Math.round(half / step); i++) {
      const v = i * step;
      for (let u = -half; u < half - 1e-9; u += 0.5) {
        pts.push(v, u, 0, v, u + 0.5, 0, u, v, 0, u + 0.5, v, 0);
      }
    }
    const geom = new THREE.BufferGeometry();
    geom.setAttribute('position', new THREE.Float32BufferAttribute(pts, 3));
    const grid = new THREE.LineSegments(geom, new THREE.LineBasicMaterial({
      color: colour, depthTest: false, depthWrite: false }));
    grid.renderOrder = -1;
    scene.add(grid);
  });

  const grids = scene.children.filter((o) => o.isLineSegments);
  // Ground that is not flat (a slope, a field, steps): a mesh of the robot's heights, in
  // place of the floor and its grids.
  let groundMesh = null;
  let groundData = null;
  /** Height of the drawn ground at (x, y): the nearest grid point's (0 on flat ground). */
  function groundZ(x, y) {
    const g = groundData;
    if (!g) return 0;
    const c = Math.min(g.n - 1, Math.max(0, Math.round((x - g.x0) / g.step)));
    const r = Math.min(g.n - 1, Math.max(0, Math.round((y - g.y0) / g.step)));
    return g.z[r * g.n + c] * 1e-4;
  }
  function setGround(g) {
    groundData = g;
    if (groundMesh) { scene.remove(groundMesh); groundMesh.geometry.dispose(); groundMesh = null; }
    floor.visible = !g;
    grids.forEach((l) => { l.visible = !g; });
    if (!g) return;
    const n = g.n;
    const pos = new Float32Array(3 * n * n);
    for (let r = 0; r < n; r++) {
      for (let c = 0; c < n; c++) {
        const k = r * n + c;
        pos[3 * k] = g.x0 + c * g.step;
        pos[3 * k + 1] = g.y0 + r * g.step;
        pos[3 * k + 2] = g.z[k] * 1e-4;
      }
    }
    // Two triangles per cell, split along the (−x, −y)–(+x, +y) diagonal as the engines do.
    const idx = [];
    for (let r = 0; r + 1 < n; r++) {
      for (let c = 0; c + 1 < n; c++) {
        const a = r * n + c, b = a + 1, d = a + n, e = d + 1;
        idx.push(a, b, e, a, e, d);
      }
    }
    const geom = new THREE.BufferGeometry();
    geom.setAttribute('position', new THREE.BufferAttribute(pos, 3));
    geom.setIndex(idx);
    geom.computeVertexNormals();
    groundMesh = new THREE.Mesh(geom, new THREE.MeshLambertMaterial({ color: 0xb0a68e }));
    groundMesh.renderOrder = -2;
    scene.add(groundMesh);
  }

  const startMark = new THREE.Mesh(new THREE.CircleGeometry(0.03, 24),
    new THREE.MeshBasicMaterial({ color: 0x2ca02c }));
  startMark.position.z = 0.001;
  scene.add(startMark);
  const target = new THREE.Group();
  const pole = new THREE.Mesh(new THREE.CylinderGeometry(0.006, 0.006, 0.3, 12),
    new THREE.MeshLambertMaterial({ color: 0xd62728 }));
  pole.rotation.x = Math.PI / 2;
  pole.position.z = 0.15;
  target.add(pole);
  const ring = new THREE.Mesh(new THREE.RingGeometry(0.04, 0.055, 32),
    new THREE.MeshBasicMaterial({ color: 0xd62728 }));
  ring.position.z = 0.001;
  target.add(ring);
  scene.add(target);

  // The whole path (grey) and the part travelled so far (blue), lifted 2 mm.
  const pathAll = new THREE.Line(new THREE.BufferGeometry(),
    new THREE.LineBasicMaterial({ color: 0x555555 }));
  const pathDone = new THREE.Line(new THREE.BufferGeometry(),
    new THREE.LineBasicMaterial({ color: 0x1f4fd0 }));
  scene.add(pathAll, pathDone);
  const comMark = new THREE.Mesh(new THREE.SphereGeometry(0.012, 12, 8),
    new THREE.MeshBasicMaterial({ color: 0x1f4fd0 }));
  scene.add(comMark);

  let robotGroup = null;
  let boxes = [];

  function moduleColour(i, failed) {
    if (failed) return 0xd62728;
    return i === 0 ? 0x4a6fa5 : [0x7fa7d9, 0x9cc3a5, 0xe0c27a, 0xb59ad6][i % 4];
  }

  function buildBody(shapes, failedModules) {
    if (robotGroup) {
      scene.remove(robotGroup);
      robotGroup.traverse((o) => { if (o.geometry) o.geometry.dispose(); });
    }
    robotGroup = new THREE.Group();
    boxes = shapes.map((s, i) => {
      const failed = failedModules.includes(i);
      const geom = new THREE.BoxGeometry(s.size[0], s.size[1], s.size[2]);
      const mesh = new THREE.Mesh(geom, new THREE.MeshLambertMaterial({
        color: moduleColour(i, failed), emissive: failed ? 0x401010 : 0x000000 }));
      mesh.add(new THREE.LineSegments(new THREE.EdgesGeometry(geom),
        new THREE.LineBasicMaterial({ color: 0x222222 })));
      if (failed && s.hinge) {
        const ball = new THREE.Mesh(new THREE.SphereGeometry(0.01, 12, 8),
          new THREE.MeshBasicMaterial({ color: 0xff0000 }));
        ball.position.set(s.hinge[0], s.hinge[1], s.hinge[2]);
        mesh.add(ball);
        const a = s.axis, h = s.hinge, L = 0.06;
        const axis = new THREE.BufferGeometry().setFromPoints([
          new THREE.Vector3(h[0] - L * a[0], h[1] - L * a[1], h[2] - L * a[2]),
          new THREE.Vector3(h[0] + L * a[0], h[1] + L * a[1], h[2] + L * a[2])]);
        mesh.add(new THREE.Line(axis, new THREE.LineBasicMaterial({ color: 0xff0000 })));
      }
      robotGroup.add(mesh);
      return mesh;
    });
    scene.add(robotGroup);
  }

  // ---- camera: orbit and follow -----------------------------------------------------
  const orbit = { az: -0.9, el: 0.45, dist: 1.2, look: new THREE.Vector3() };
  function placeCamera() {
    const c = Math.cos(orbit.el);
    camera.position.set(orbit.look.x + orbit.dist * c * Math.cos(orbit.az),
      orbit.look.y + orbit.dist * c * Math.sin(orbit.az),
      orbit.look.z + orbit.dist * Math.sin(orbit.el));
    camera.lookAt(orbit.look);
  }
  let drag = null;
  canvas.addEventListener('pointerdown', (e) => { drag = { x: e.clientX, y: e.clientY }; });
  window.addEventListener('pointerup', () => { drag = null; });
  window.addEventListener('pointermove', (e) => {
    if (!drag) return;
    orbit.az -= (e.clientX - drag.x) * 0.01;
    orbit.el = Math.min(1.5, Math.max(0.05, orbit.el + (e.clientY - drag.y) * 0.01));
    drag = { x: e.clientX, y: e.clientY };
  });
  canvas.addEventListener('wheel', (e) => {
    e.preventDefault();
    orbit.dist = Math.min(30, Math.max(0.1, orbit.dist * Math.exp(e.deltaY * 0.001)));
  }, { passive: false });

  // ---- state ------------------------------------------------------------------------
  const state = { robot: -1, run: 0, time: 0, frame: 0, playing: true, speed: 1, follow: true,
    framesDrawn: 0, ready: false, openedMs: 0 };

  function current() {
    const r = DATA.robots[state.robot];
    const run = r.playback.runs[state.run];
    const shapes = run.body || r.playback.modules;
    return { r, run, shapes, dec: decodeRun(run, shapes.length) };
  }

  function setPath(dec) {
    const pts = [];
    for (let k = 0; k < dec.n; k++) {
      const x = dec.com[3 * k], y = dec.com[3 * k + 1];
      pts.push(new THREE.Vector3(x, y, groundZ(x, y) + (groundData ? 0.004 : 0.002)));
    }
    pathAll.geometry.dispose();
    pathAll.geometry = new THREE.BufferGeometry().setFromPoints(pts);
    pathDone.geometry.dispose();
    pathDone.geometry = new THREE.BufferGeometry().setFromPoints(pts);
  }

  function fmt(x, d) { return (x === null || x === undefined) ? '–' : Number(x).toFixed(d); }

  function setRun(k) {
    state.run = k;
    $('run').value = String(k);
    const { r, run, shapes, dec } = current();
    buildBody(shapes, run.failed_modules);
    setPath(dec);
    const p = r.playback;
    startMark.position.set(p.start[0], p.start[1], groundZ(p.start[0], p.start[1]) + (groundData ? 0.004 : 0.001));
    target.position.set(p.target[0], p.target[1], groundZ(p.target[0], p.target[1]) + (groundData ? 0.003 : 0));
    const last = run.t[run.t.length - 1];
    state.time = Math.min(state.time, last);
    $('info').textContent = `${run.label}: ${run.stable ? '' : 'UNSTABLE, '}` +
      `distance ${fmt(run.dis, 3)} m` +
      (run.mode ? `, progress ${fmt(run.progress, 3)} m, distance to target ${fmt(run.rem, 3)} m` : '') +
      `; ${run.t.length} samples at ${fmt(p.hz, 0)} Hz over ${fmt(last, 2)} s`;
    drawFrame();
  }

  function selectRobot(i) {
    if (i < 0 || i >= DATA.robots.length) return;
    state.robot = i;
    const r = DATA.robots[i];
    $('robot-title').textContent = `${r.name}: dis ${fmt(r.dis, 3)} m, rem ${fmt(r.rem, 3)} m, ` +
      `worst progress ${fmt(r.worst_progress, 3)} m (${r.playback.modules.length} modules)`;
    const sel = $('run');
    sel.innerHTML = '';
    r.playback.runs.forEach((run, k) => {
      const o = document.createElement('option');
      o.value = String(k);
      o.textContent = run.label;
      sel.appendChild(o);
    });
    const s = r.playback.modules.reduce((m, x) => Math.max(m, x.size[0], x.size[1], x.size[2]), 0);
    orbit.dist = Math.max(0.5, 3.5 * s * Math.sqrt(r.playback.modules.length));
    state.time = 0;
    setGround(r.playback.ground || null);
    setRun(0);
    document.querySelectorAll('.pt').forEach((c) => {
      c.classList.toggle('selected', Number(c.dataset.robot) === i);
    });
  }

  function frameAt(t, times) {
    let k = Math.min(times.length - 1, Math.max(0, Math.floor(t * DATA.robots[state.robot].playback.hz)));
    while (k + 1 < times.length && times[k + 1] <= t + 1e-9) k++;
    while (k > 0 && times[k] > t + 1e-9) k--;
    return k;
  }

  function drawFrame() {
    const { run, shapes, dec } = current();
    const k = frameAt(state.time, run.t);
    state.frame = k;
    const m = shapes.length;
    for (let i = 0; i < m; i++) {
      const o = 7 * (k * m + i);
      const p = dec.pose;
      boxes[i].position.set(p[o], p[o + 1], p[o + 2]);
      boxes[i].quaternion.set(p[o + 4], p[o + 5], p[o + 6], p[o + 3]).normalize();
    }
    pathDone.geometry.setDrawRange(0, k + 1);
    const c = [dec.com[3 * k], dec.com[3 * k + 1], dec.com[3 * k + 2]];
    comMark.position.set(c[0], c[1], c[2]);
    if (state.follow) orbit.look.set(c[0], c[1], Math.max(0.05, c[2]));
    placeCamera();
    renderer.render(scene, camera);
    state.framesDrawn++;
    const last = run.t[run.t.length - 1];
    $('clock').textContent = `${state.time.toFixed(2)} s`;
    $('time').value = String(Math.round(1000 * (last > 0 ? state.time / last : 0)));
  }

  // ---- controls ---------------------------------------------------------------------
  $('play').addEventListener('click', () => {
    state.playing = !state.playing;
    $('play').textContent = state.playing ? 'Pause' : 'Play';
  });
  $('time').addEventListener('input', (e) => {
    const { run } = current();
    state.time = Number(e.target.value) / 1000 * run.t[run.t.length - 1];
    drawFrame();
  });
  $('speed').addEventListener('change', (e) => { state.speed = Number(e.target.value); });
  $('run').addEventListener('change', (e) => setRun(Number(e.target.value)));
  $('follow').addEventListener('change', (e) => { state.follow = e.target.checked; });

  let lastTick = null;
  function tick(now) {
    if (lastTick !== null && state.playing) {
      const { run } = current();
      const last = run.t[run.t.length - 1];
      state.time += Math.min(0.25, (now - lastTick) / 1000) * state.speed;
      if (state.time > last) state.time = 0;
    }
    lastTick = now;
    drawFrame();
    requestAnimationFrame(tick);
  }

  // ---- the front explorer -------------------------------------------------------------
  function ticks(lo, hi, n) {
    const span = hi - lo || 1;
    const step0 = span / n;
    const mag = Math.pow(10, Math.floor(Math.log10(step0)));
    const step = [1, 2, 5, 10].map((f) => f * mag).find((s) => s >= step0);
    const digits = Math.max(0, -Math.floor(Math.log10(step) + 1e-9));
    const out = [];
    for (let k = Math.ceil(lo / step); k * step <= hi + 1e-12; k++) out.push([k * step, digits]);
    return out;
  }

  function drawFront() {
    const pts = DATA.front;
    if (!pts.length) { $('front-panel').classList.add('empty'); return; }
    const W = 480, H = 340, L = 52, R = 12, T = 12, B = 40;
    const xs = pts.map((p) => p.rem), ys = pts.map((p) => p.dis);
    const pad = (lo, hi) => { const d = (hi - lo) || Math.abs(hi) || 1; return [lo - 0.08 * d, hi + 0.08 * d]; };
    const [x0, x1] = pad(Math.min(...xs), Math.max(...xs));
    const [y0, y1] = pad(Math.min(...ys), Math.max(...ys));
    const sx = (v) => L + (v - x0) / (x1 - x0) * (W - L - R);
    const sy = (v) => H - B - (v - y0) / (y1 - y0) * (H - T - B);
    const NS = 'http://www.w3.org/2000/svg';
    const svg = document.createElementNS(NS, 'svg');
    svg.setAttribute('width', W); svg.setAttribute('height', H);
    svg.setAttribute('viewBox', `0 0 ${W} ${H}`);
    const el = (name, attrs, text) => {
      const e = document.createElementNS(NS, name);
      for (const k in attrs) e.setAttribute(k, attrs[k]);
      if (text !== undefined) e.textContent = text;
      svg.appendChild(e);
      return e;
    };
    el('rect', { x: L, y: T, width: W - L - R, height: H - T - B, fill: '#fff', stroke: '#999' });
    const band = [Math.max(0.2, y0), Math.min(0.4, y1)];
    if (band[0] < band[1]) {
      el('rect', { x: L, y: sy(band[1]), width: W - L - R, height: sy(band[0]) - sy(band[1]), fill: '#eee' });
    }
    ticks(x0, x1, 5).forEach(([v, digits]) => {
      el('line', { x1: sx(v), x2: sx(v), y1: H - B, y2: H - B + 4, stroke: '#333' });
      el('text', { x: sx(v), y: H - B + 16, 'text-anchor': 'middle' }, v.toFixed(digits));
    });
    ticks(y0, y1, 6).forEach(([v, digits]) => {
      el('line', { x1: L - 4, x2: L, y1: sy(v), y2: sy(v), stroke: '#333' });
      el('text', { x: L - 6, y: sy(v) + 4, 'text-anchor': 'end' }, v.toFixed(digits));
    });
    el('text', { x: (L + W - R) / 2, y: H - 6, 'text-anchor': 'middle' }, 'rem (m): worst distance to the target');
    el('text', { x: 12, y: (T + H - B) / 2, 'text-anchor': 'middle', transform: `rotate(-90 12 ${(T + H - B) / 2})` }, 'dis (m)');
    const runs = [...new Set(pts.map((p) => p.run))];
    const tip = $('tooltip');
    pts.forEach((p, i) => {
      const colour = RUN_COLOURS[runs.indexOf(p.run) % RUN_COLOURS.length];
      const recorded = p.robot !== null;
      const c = el('circle', { cx: sx(p.rem), cy: sy(p.dis), r: recorded ? 6 : 4.5,
        fill: recorded ? colour : '#fff', stroke: colour, 'stroke-width': 1.5, 'class': 'pt',
        'data-point': i, 'data-robot': recorded ? p.robot : -1 });
      c.addEventListener('mouseenter', () => {
        tip.hidden = false;
        tip.textContent = `${p.run}, front robot ${p.index}\ndis ${p.dis.toFixed(4)} m\n` +
          `rem ${p.rem.toFixed(4)} m\nworst progress ${p.worst_progress.toFixed(4)} m\n` +
          (recorded ? `click to play (${DATA.robots[p.robot].name})` : 'not recorded');
        tip.style.left = `${sx(p.rem) + 10}px`;
        tip.style.top = `${sy(p.dis) + 40}px`;
        state.hovered = i;
      });
      c.addEventListener('mouseleave', () => { tip.hidden = true; state.hovered = null; });
      if (recorded) c.addEventListener('click', () => selectRobot(p.robot));
    });
    if (runs.length > 1) {
      runs.slice(0, 10).forEach((r, k) => {
        el('circle', { cx: W - R - 110, cy: T + 12 + 14 * k, r: 4, fill: RUN_COLOURS[k] });
        el('text', { x: W - R - 100, y: T + 16 + 14 * k }, r);
      });
    }
    $('front').appendChild(svg);
  }

  // ---- what the tests read --------------------------------------------------------------
  window.modevoView = {
    state,
    /** Vertices of the ground mesh drawn (0: the flat floor). */
    groundVertices() {
      return groundMesh ? groundMesh.geometry.getAttribute('position').count : 0;
    },
    /** The centre-of-mass path drawn for the current run (x, y per sample). */
    drawnPath() {
      const a = pathAll.geometry.getAttribute('position').array;
      const out = [];
      for (let i = 0; i < a.length; i += 3) out.push([a[i], a[i + 1]]);
      return out;
    },
    selectRobot,
    setRun,
  };

  // A link may choose the robot, the run and the time: index.html#robot=1&run=3&t=4.5&pause
  const wanted = new URLSearchParams(location.hash.slice(1));
  drawFront();
  selectRobot(Math.min(DATA.robots.length - 1, Math.max(0, Number(wanted.get('robot')) || 0)));
  const runWanted = Number(wanted.get('run')) || 0;
  if (runWanted > 0 && runWanted < DATA.robots[state.robot].playback.runs.length) setRun(runWanted);
  if (wanted.has('t')) { state.time = Math.max(0, Number(wanted.get('t')) || 0); drawFrame(); }
  if (wanted.has('pause')) $('play').click();
  state.ready = true;
  state.openedMs = performance.now();
  requestAnimationFrame(tick);
}());
