// The mcpc viewer page: plays the motion in window.MCPC_DATA (schema: viewer/README.md) with
// three.js and urdf-loader, and draws its curves with plotly.js, all linked to one time cursor.
// Tests and other tools drive it through window.mcpcViewer (see the end of this file).
(function () {
  'use strict';

  const api = {
    ready: false,        // true once the robot and the charts are drawn (or an error is shown)
    error: null,         // the message shown when the page cannot show the motion
    errors: [],          // script errors seen on the page
    warnings: [],
    duration: 0,
    charts: 0,
    robotMeshes: 0,
    obstacles: [],       // names of the obstacles drawn in the 3D view
    timings_ms: { script: performance.now() },  // page time when each part was done
  };
  window.mcpcViewer = api;

  const $ = (id) => document.getElementById(id);

  function showBanner(message, isNote) {
    const banner = $('banner');
    banner.hidden = false;
    if (isNote && !banner.classList.contains('error-shown')) banner.classList.add('note');
    if (!isNote) {
      banner.classList.remove('note');
      banner.classList.add('error-shown');
    }
    banner.textContent = (banner.textContent ? banner.textContent + '\n' : '') + message;
  }

  function fail(message) {
    api.error = message;
    showBanner(message, false);
    api.ready = true;
  }

  window.addEventListener('error', (event) => {
    api.errors.push(String(event.message));
    showBanner('page error: ' + event.message, false);
  });
  window.addEventListener('unhandledrejection', (event) => {
    api.errors.push(String(event.reason));
    showBanner('page error: ' + event.reason, false);
  });

  const data = window.MCPC_DATA;
  if (!data) {
    fail('this page has no data (window.MCPC_DATA is missing)');
    return;
  }
  document.title = 'mcpc · ' + (data.title || 'viewer');
  $('title').textContent = data.title || '';
  $('kind').textContent = data.kind || '';
  $('source').textContent = data.source || '';
  $('source').title = data.source || '';
  if (data.error) {
    fail(data.error);
    return;
  }
  if (typeof THREE === 'undefined' || typeof MCPC_URDFLoader === 'undefined' ||
      typeof Plotly === 'undefined') {
    fail('the viewer\'s scripts (three.js, urdf-loader, plotly.js) did not load');
    return;
  }
  for (const warning of data.warnings || []) {
    api.warnings.push(warning);
    showBanner('note: ' + warning, true);
  }

  // ------------------------------------------------------------------------------------------
  // Time line: sample lookup and linear interpolation, as `mcpc replay` interpolates motions.

  const T = data.t;
  const t0 = T[0];
  const t1 = T[T.length - 1];
  api.duration = t1 - t0;

  function locate(t) {
    if (!(t > T[0])) return { i: 0, s: 0 };
    if (t >= T[T.length - 1]) return { i: T.length - 1, s: 0 };
    let lo = 0;
    let hi = T.length - 1;
    while (hi - lo > 1) {
      const mid = (lo + hi) >> 1;
      if (T[mid] <= t) lo = mid; else hi = mid;
    }
    return { i: lo, s: (t - T[lo]) / (T[lo + 1] - T[lo]) };
  }
  function lerp(values, at) {
    const a = values[at.i];
    if (a === null || a === undefined) return null;
    if (at.s === 0) return a;
    const b = values[at.i + 1];
    return b === null || b === undefined ? a : a + (b - a) * at.s;
  }
  function nearest(values, at) {
    return values[at.s < 0.5 ? at.i : Math.min(at.i + 1, values.length - 1)];
  }

  // ------------------------------------------------------------------------------------------
  // The 3D scene (z up, as the robot's URDF and the world of mcpc).

  const container = $('scene');
  let renderer;
  try {
    renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  } catch (error) {
    fail('WebGL is not available in this browser, so the robot cannot be drawn: ' + error.message);
    return;
  }
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  container.appendChild(renderer.domElement);
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0xdfe3e8);
  const camera = new THREE.PerspectiveCamera(40, 1, 0.01, 100);
  camera.up.set(0, 0, 1);
  camera.position.set(2.3, -2.6, 1.6);
  const controls = new MCPC_OrbitControls(camera, renderer.domElement);
  controls.target.set(0, 0, 0.65);
  controls.update();

  const hemisphere = new THREE.HemisphereLight(0xffffff, 0x8a8f99, 1.6);
  hemisphere.position.set(0, 0, 1);
  scene.add(hemisphere);
  const sun = new THREE.DirectionalLight(0xffffff, 1.8);
  sun.position.set(2, -3, 5);
  scene.add(sun);
  const grid = new THREE.GridHelper(6, 30, 0x7d848c, 0xb6bcc4);
  grid.rotation.x = Math.PI / 2;
  scene.add(grid);
  const axes = new THREE.AxesHelper(0.25);
  scene.add(axes);

  function resize() {
    const width = Math.max(container.clientWidth, 10);
    const height = Math.max(container.clientHeight, 10);
    renderer.setSize(width, height, true);
    camera.aspect = width / height;
    camera.updateProjectionMatrix();
  }
  resize();
  new ResizeObserver(() => { resize(); render(); }).observe(container);

  // The robot, from its URDF text (primitives; meshes are not shipped with the data).
  const urdfLoader = new MCPC_URDFLoader();
  const missingMeshes = [];
  urdfLoader.loadMeshCb = (path, manager, material, done) => {
    missingMeshes.push(path);
    done(null, null);
  };
  let robot;
  try {
    robot = urdfLoader.parse(data.robot.urdf);
  } catch (error) {
    fail('the URDF ' + data.robot.urdf_path + ' does not load in the browser: ' + error.message);
    return;
  }
  if (!robot || !robot.joints || Object.keys(robot.joints).length === 0) {
    fail('the URDF ' + data.robot.urdf_path + ' gives no robot with joints in the browser');
    return;
  }
  if (missingMeshes.length > 0) {
    showBanner('note: ' + missingMeshes.length + ' mesh(es) of the URDF are not drawn (' +
               missingMeshes.slice(0, 3).join(', ') + (missingMeshes.length > 3 ? ', …' : '') + ')', true);
  }
  const jointNames = Object.keys(data.q);
  const notInUrdf = jointNames.filter((name) => !(name in robot.joints));
  if (notInUrdf.length > 0) {
    fail('joints of the data that the URDF ' + data.robot.urdf_path + ' does not have: ' +
         notInUrdf.join(', '));
    return;
  }
  for (const name of jointNames) robot.joints[name].ignoreLimits = true;  // show what the file says
  api.timings_ms.robot = performance.now();
  // The URDF's own colours; links without one get shades by limb so that the limbs read apart.
  const shades = { LEG: 0x8fa3b8, ARM: 0xa9b7c6, HEAD: 0xc9d1da, CHEST: 0x7c8ea3 };
  robot.traverse((object) => {
    if (!object.isMesh) return;
    api.robotMeshes += 1;
    let link = object;
    while (link && !link.isURDFLink) link = link.parent;
    const name = link ? (link.urdfName || link.name) : "";
    const material = object.material;
    const white = material && material.color && material.color.getHex() === 0xffffff;
    if (white || !material) {
      const key = Object.keys(shades).find((k) => name.includes(k));
      object.material = new THREE.MeshPhongMaterial({ color: key ? shades[key] : 0x6f8196, shininess: 40 });
    }
  });
  scene.add(robot);

  // Obstacles of the scenario.
  const obstacleGroup = new THREE.Group();
  scene.add(obstacleGroup);
  const obstacleMaterial = new THREE.MeshPhongMaterial({
    color: 0x9c8a74, transparent: true, opacity: 0.6, side: THREE.DoubleSide });
  for (const obstacle of data.obstacles || []) {
    const size = obstacle.size || [];
    let geometry = null;
    if (obstacle.type === 'box' && size.length >= 3) {
      geometry = new THREE.BoxGeometry(size[0], size[1], size[2]);
    } else if (obstacle.type === 'cylinder' && size.length >= 2) {
      geometry = new THREE.CylinderGeometry(size[0], size[0], size[1], 32);
      geometry.rotateX(Math.PI / 2);  // three.js cylinders run along y, the scenario's along z
    } else if (obstacle.type === 'plane') {
      geometry = new THREE.PlaneGeometry(size[0] || 6, size[1] || 6);
    }
    if (!geometry) {
      showBanner('note: obstacle ' + obstacle.name + ' (' + obstacle.type + ') has no usable size', true);
      continue;
    }
    const mesh = new THREE.Mesh(geometry, obstacleMaterial);
    mesh.position.fromArray(obstacle.position);
    const q = obstacle.quaternion;
    mesh.quaternion.set(q[1], q[2], q[3], q[0]);
    mesh.name = obstacle.name;
    obstacleGroup.add(mesh);
    api.obstacles.push(obstacle.name);
  }

  // Contact points (coloured by state), forces (arrows, in newtons) and friction cones.
  const activeMaterial = new THREE.MeshPhongMaterial({ color: 0x1f9d55 });
  const inactiveMaterial = new THREE.MeshPhongMaterial({ color: 0x9aa0a6 });
  const outsideConeMaterial = new THREE.MeshPhongMaterial({ color: 0xd95f02 });
  const coneMaterial = new THREE.MeshPhongMaterial({
    color: 0x3182bd, transparent: true, opacity: 0.22, side: THREE.DoubleSide, depthWrite: false });
  const coneHeight = 0.08;
  const pointGeometry = new THREE.SphereGeometry(0.014, 16, 12);
  const yAxis = new THREE.Vector3(0, 1, 0);
  const contactViews = [];
  for (const contact of data.contacts || []) {
    const coneGeometry = new THREE.ConeGeometry(contact.friction * coneHeight, coneHeight, 24, 1, true);
    coneGeometry.rotateX(Math.PI);                  // apex down ...
    coneGeometry.translate(0, coneHeight / 2, 0);   // ... at the contact point, opening along +y
    const points = contact.points.map((point) => {
      const marker = new THREE.Mesh(pointGeometry, inactiveMaterial);
      const arrow = new THREE.ArrowHelper(new THREE.Vector3(0, 0, 1), new THREE.Vector3(), 0.1, 0xe6550d);
      const cone = new THREE.Mesh(coneGeometry, coneMaterial);
      scene.add(marker, arrow, cone);
      return { point, marker, arrow, cone };
    });
    contactViews.push({ contact, points });
  }

  // Centre of mass, and its projection on the ground.
  const comMaterial = new THREE.MeshBasicMaterial({ color: 0xd62728, depthTest: false });
  const com = new THREE.Mesh(new THREE.SphereGeometry(0.025, 20, 14), comMaterial);
  com.renderOrder = 10;
  const comGround = new THREE.Mesh(new THREE.CircleGeometry(0.03, 24),
    new THREE.MeshBasicMaterial({ color: 0xd62728, transparent: true, opacity: 0.8, depthTest: false }));
  comGround.renderOrder = 10;
  const comLineGeometry = new THREE.BufferGeometry().setFromPoints([new THREE.Vector3(), new THREE.Vector3()]);
  const comLine = new THREE.Line(comLineGeometry,
    new THREE.LineBasicMaterial({ color: 0xd62728, transparent: true, opacity: 0.6, depthTest: false }));
  comLine.renderOrder = 10;
  scene.add(com, comGround, comLine);

  // Support polygon: the convex hull of the active contact points on the floor (z < 1 cm).
  const supportMaxPoints = 64;
  const supportGeometry = new THREE.BufferGeometry();
  supportGeometry.setAttribute('position', new THREE.BufferAttribute(new Float32Array(3 * supportMaxPoints), 3));
  const support = new THREE.LineLoop(supportGeometry, new THREE.LineBasicMaterial({ color: 0x1f9d55 }));
  support.frustumCulled = false;
  scene.add(support);
  function convexHull(points) {  // Andrew's monotone chain on (x, y)
    const p = points.slice().sort((a, b) => a[0] - b[0] || a[1] - b[1]);
    if (p.length < 3) return p;
    const cross = (o, a, b) => (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
    const lower = [];
    for (const q of p) {
      while (lower.length >= 2 && cross(lower[lower.length - 2], lower[lower.length - 1], q) <= 0) lower.pop();
      lower.push(q);
    }
    const upper = [];
    for (let i = p.length - 1; i >= 0; --i) {
      const q = p[i];
      while (upper.length >= 2 && cross(upper[upper.length - 2], upper[upper.length - 1], q) <= 0) upper.pop();
      upper.push(q);
    }
    return lower.slice(0, -1).concat(upper.slice(0, -1));
  }
  function drawSupport(points) {
    const hull = convexHull(points.filter((q) => Math.abs(q[2]) < 0.01)).slice(0, supportMaxPoints);
    const attribute = supportGeometry.attributes.position;
    hull.forEach((q, i) => attribute.setXYZ(i, q[0], q[1], 0.003));
    attribute.needsUpdate = true;
    supportGeometry.setDrawRange(0, hull.length);
    support.visible = hull.length >= 2 && $('show-com').checked;
  }

  // ------------------------------------------------------------------------------------------
  // State at time t.

  const state = { t: t0, playing: false, speed: 1, loop: true, forceScale: 0.001 };
  const tmp = new THREE.Vector3();
  const normal = new THREE.Vector3();

  function vec(channels, at) {
    return [lerp(channels[0], at), lerp(channels[1], at), lerp(channels[2], at)];
  }

  function applyTime(t) {
    state.t = Math.min(Math.max(t, t0), t1);
    const at = locate(state.t);
    for (const name of jointNames) robot.setJointValue(name, lerp(data.q[name], at));
    const p = vec(data.base.position, at);
    robot.position.set(p[0], p[1], p[2]);
    const bq = data.base.quaternion;
    robot.quaternion.set(lerp(bq[1], at), lerp(bq[2], at), lerp(bq[3], at), lerp(bq[0], at)).normalize();
    robot.updateMatrixWorld(true);

    const c = vec(data.com, at);
    const showCom = $('show-com').checked;
    com.visible = comGround.visible = comLine.visible = showCom;
    com.position.set(c[0], c[1], c[2]);
    comGround.position.set(c[0], c[1], 0.002);
    const line = comLineGeometry.attributes.position;
    line.setXYZ(0, c[0], c[1], c[2]);
    line.setXYZ(1, c[0], c[1], 0.002);
    line.needsUpdate = true;

    const showForces = $('show-forces').checked;
    const showCones = $('show-cones').checked;
    const supportPoints = [];
    for (const view of contactViews) {
      const contact = view.contact;
      const active = contact.active.length > 0 && nearest(contact.active, at) > 0.5;
      const n = vec(contact.normal, at);
      normal.set(n[0], n[1], n[2]);
      if (normal.lengthSq() < 1e-12) normal.set(0, 0, 1);
      normal.normalize();
      for (const { point, marker, arrow, cone } of view.points) {
        if (!point.p[0] || point.p[0].length === 0) {
          marker.visible = arrow.visible = cone.visible = false;
          continue;
        }
        const position = vec(point.p, at);
        marker.position.set(position[0], position[1], position[2]);
        marker.material = active ? activeMaterial : inactiveMaterial;
        marker.visible = true;
        if (active) supportPoints.push(position);
        cone.position.copy(marker.position);
        cone.quaternion.setFromUnitVectors(yAxis, normal);
        cone.visible = showCones && active;
        if (point.f && point.f[0].length > 0) {
          const f = vec(point.f, at);
          tmp.set(f[0], f[1], f[2]);
          const magnitude = tmp.length();
          // Outside its friction cone (or pulling): |f_t| > μ f_n.
          const fn = tmp.dot(normal);
          const ft = Math.sqrt(Math.max(magnitude * magnitude - fn * fn, 0));
          if (active && magnitude > 1e-3 && ft > contact.friction * fn + 1e-9) {
            marker.material = outsideConeMaterial;
          }
          arrow.visible = showForces && magnitude > 1e-3;
          if (arrow.visible) {
            const length = magnitude * state.forceScale;
            arrow.position.copy(marker.position);
            arrow.setDirection(tmp.divideScalar(magnitude));
            arrow.setLength(length, Math.min(0.05, 0.3 * length), Math.min(0.03, 0.2 * length));
          }
        } else {
          arrow.visible = false;
        }
      }
    }
    drawSupport(supportPoints);
    obstacleGroup.visible = $('show-obstacles').checked;
    $('time').value = String(state.t);
    $('time-label').textContent = state.t.toFixed(3) + ' s';
  }

  function render() {
    renderer.render(scene, camera);
  }

  // ------------------------------------------------------------------------------------------
  // Charts.

  const chartDivs = [];
  const chartsElement = $('charts');
  const limits = {};
  for (const joint of data.robot.joints) limits[joint.name] = joint;
  const times = T;

  function cursorShape(t) {
    return { type: 'line', xref: 'x', yref: 'paper', x0: t, x1: t, y0: 0, y1: 1,
             line: { color: '#d62728', width: 1.5 } };
  }
  function baseLayout(title, yTitle, extraShapes) {
    return {
      title: { text: title, font: { size: 13 }, x: 0.02, xanchor: 'left' },
      margin: { l: 58, r: 12, t: 30, b: 36 },
      xaxis: { title: { text: 't (s)', standoff: 4 }, range: [t0, t1], zeroline: false },
      yaxis: { title: { text: yTitle }, zeroline: false },
      legend: { orientation: 'h', y: -0.22, font: { size: 10 } },
      showlegend: true,
      shapes: [cursorShape(state.t)].concat(extraShapes || []),
      hovermode: 'x',
      uirevision: title,
    };
  }
  const plotConfig = { displaylogo: false, responsive: true, displayModeBar: 'hover',
                       modeBarButtonsToRemove: ['select2d', 'lasso2d'] };
  const chartPromises = [];
  function addChart(id, traces, layout) {
    let div = document.getElementById(id);
    if (!div) {
      div = document.createElement('div');
      div.id = id;
      div.className = 'chart';
      chartsElement.appendChild(div);
      chartDivs.push(div);
    }
    const promise = Plotly.react(div, traces, layout, plotConfig).then(() => {
      if (!div.mcpcClick) {
        div.on('plotly_click', (event) => {
          if (event.points && event.points.length > 0) setTime(Number(event.points[0].x));
        });
        div.mcpcClick = true;
      }
    });
    chartPromises.push(promise);
    return promise;
  }
  function constant(value) {
    return times.map(() => value);
  }
  function limitTrace(value, name) {
    return { x: times, y: constant(value), name, mode: 'lines', hoverinfo: 'skip',
             line: { color: '#888', dash: 'dash', width: 1 } };
  }

  const torqueJoints = Object.keys(data.tau || {});
  const estimated = ' · inverse dynamics';
  const torqueNote = data.tau_source === 'inverse dynamics' ? estimated : '';
  const measuredJoints = Object.keys(data.q_measured || {});

  // Joint picker: default the joint that moves most.
  const jointSelect = $('joint');
  let widest = jointNames[0];
  let widestRange = -1;
  for (const name of jointNames) {
    let low = Infinity, high = -Infinity;  // (no spread: long runs exceed the argument limit)
    for (const v of data.q[name]) {
      if (v === null) continue;
      low = Math.min(low, v);
      high = Math.max(high, v);
    }
    const range = high - low;
    if (range > widestRange) { widestRange = range; widest = name; }
  }
  for (const name of jointNames) {
    const option = document.createElement('option');
    option.value = option.textContent = name;
    jointSelect.appendChild(option);
  }
  jointSelect.value = widest;

  function jointCharts() {
    const name = jointSelect.value;
    const limit = limits[name] || {};
    const angleTraces = [{ x: times, y: data.q[name], name: measuredJoints.length ? 'planned' : 'q',
                           mode: 'lines', line: { color: '#1f77b4' } }];
    if (data.q_measured && data.q_measured[name]) {
      angleTraces.push({ x: times, y: data.q_measured[name], name: 'measured', mode: 'lines',
                         line: { color: '#ff7f0e' } });
    }
    if (limit.lower !== null && limit.lower !== undefined) angleTraces.push(limitTrace(limit.lower, 'lower limit'));
    if (limit.upper !== null && limit.upper !== undefined) angleTraces.push(limitTrace(limit.upper, 'upper limit'));
    addChart('chart-angle', angleTraces,
             baseLayout('Angle of ' + name + (measuredJoints.length ? ', planned and measured' : '') + ', limits', 'rad'));
    if (torqueJoints.length > 0) {
      const traces = [];
      if (data.tau[name]) {
        traces.push({ x: times, y: data.tau[name], name: 'τ', mode: 'lines', line: { color: '#2ca02c' } });
      }
      if (limit.effort !== null && limit.effort !== undefined) {
        traces.push(limitTrace(limit.effort, '+limit'), limitTrace(-limit.effort, '−limit'));
      }
      addChart('chart-torque-joint', traces,
               baseLayout('Torque of ' + name + ' and its limits' + torqueNote, 'N·m'));
    }
  }

  if (torqueJoints.length > 0) {
    const traces = [];
    for (const name of torqueJoints) {
      const effort = limits[name] && limits[name].effort;
      if (!effort) continue;
      traces.push({ x: times, y: data.tau[name].map((v) => (v === null ? null : 100 * v / effort)),
                    name, mode: 'lines', line: { width: 1 } });
    }
    const layout = baseLayout('Torques / their limits, all joints' + torqueNote, '%', [
      { type: 'line', xref: 'paper', x0: 0, x1: 1, y0: 100, y1: 100, line: { color: '#888', dash: 'dash', width: 1 } },
      { type: 'line', xref: 'paper', x0: 0, x1: 1, y0: -100, y1: -100, line: { color: '#888', dash: 'dash', width: 1 } }]);
    layout.showlegend = false;
    layout.hovermode = 'closest';
    addChart('chart-torques', traces, layout);
  }
  jointCharts();
  jointSelect.addEventListener('change', () => { jointCharts(); });

  // Contact forces: normal and tangential parts of each contact's total force, and μ·f_n.
  const forceContacts = (data.contacts || []).filter((c) => c.has_forces);
  if (forceContacts.length > 0) {
    const traces = [];
    const palette = ['#1f77b4', '#ff7f0e', '#2ca02c', '#9467bd', '#8c564b', '#e377c2'];
    forceContacts.forEach((contact, index) => {
      const color = palette[index % palette.length];
      const fn = [];
      const ft = [];
      const bound = [];
      for (let i = 0; i < times.length; ++i) {
        let fx = 0, fy = 0, fz = 0;
        for (const point of contact.points) {
          if (!point.f || point.f[0].length === 0) continue;
          fx += point.f[0][i] || 0; fy += point.f[1][i] || 0; fz += point.f[2][i] || 0;
        }
        const nx = contact.normal[0][i], ny = contact.normal[1][i], nz = contact.normal[2][i];
        const normalPart = fx * nx + fy * ny + fz * nz;
        const tx = fx - normalPart * nx, ty = fy - normalPart * ny, tz = fz - normalPart * nz;
        fn.push(normalPart);
        ft.push(Math.sqrt(tx * tx + ty * ty + tz * tz));
        bound.push(contact.friction * Math.max(normalPart, 0));
      }
      traces.push({ x: times, y: fn, name: contact.name + ' normal', mode: 'lines', line: { color } });
      traces.push({ x: times, y: ft, name: contact.name + ' tangential', mode: 'lines', line: { color, dash: 'dot' } });
      traces.push({ x: times, y: bound, name: contact.name + ' μ·normal', mode: 'lines', hoverinfo: 'skip',
                    line: { color, dash: 'dash', width: 1 } });
    });
    const forcesNote = forceContacts.some((c) => c.forces_source === 'inverse dynamics') ? estimated : '';
    addChart('chart-forces', traces,
             baseLayout('Contact forces, friction bound' + forcesNote, 'N'));
  }

  // Series of the file: collision distances, tracking error, drift, ...
  const groups = {};
  for (const series of data.series || []) {
    (groups[series.group] = groups[series.group] || []).push(series);
  }
  Object.keys(groups).forEach((group, index) => {
    const traces = groups[group].map((series) => ({ x: times, y: series.values, name: series.name, mode: 'lines' }));
    const unit = groups[group][0].unit;
    const extra = group === 'Collision distances'
      ? [{ type: 'line', xref: 'paper', x0: 0, x1: 1, y0: 0, y1: 0, line: { color: '#d62728', dash: 'dash', width: 1 } }]
      : [];
    addChart('chart-series-' + index, traces, baseLayout(group, unit, extra));
  });

  addChart('chart-com', [
    { x: times, y: data.com[0], name: 'x', mode: 'lines' },
    { x: times, y: data.com[1], name: 'y', mode: 'lines' },
    { x: times, y: data.com[2], name: 'z', mode: 'lines' }], baseLayout('Centre of mass (world)', 'm'));

  api.timings_ms.charts_requested = performance.now();
  let cursorPending = false;
  let lastCursorMs = 0;
  function updateCursors(force) {
    const now = performance.now();
    if (!force && now - lastCursorMs < 120) {
      if (!cursorPending) {
        cursorPending = true;
        setTimeout(() => { cursorPending = false; updateCursors(true); }, 130);
      }
      return;
    }
    lastCursorMs = now;
    for (const div of chartDivs) {
      Plotly.relayout(div, { 'shapes[0].x0': state.t, 'shapes[0].x1': state.t });
    }
  }

  // ------------------------------------------------------------------------------------------
  // Controls and the animation loop.

  const slider = $('time');
  slider.min = String(t0);
  slider.max = String(t1);
  slider.step = String(Math.max((t1 - t0) / 5000, 1e-4));
  function setPlaying(playing) {
    state.playing = playing;
    $('play').innerHTML = playing ? '&#10074;&#10074;' : '&#9654;';
    if (!playing) updateCursors(true);
  }
  function setTime(t) {
    applyTime(t);
    render();
    updateCursors(false);
  }
  $('play').addEventListener('click', () => {
    if (!state.playing && state.t >= t1) applyTime(t0);
    setPlaying(!state.playing);
  });
  slider.addEventListener('input', () => { setPlaying(false); setTime(Number(slider.value)); });
  $('speed').addEventListener('change', () => { state.speed = Number($('speed').value); });
  $('loop').addEventListener('change', () => { state.loop = $('loop').checked; });
  $('force-scale').addEventListener('change', () => { state.forceScale = Number($('force-scale').value); setTime(state.t); });
  for (const id of ['show-forces', 'show-cones', 'show-com', 'show-obstacles']) {
    $(id).addEventListener('change', () => setTime(state.t));
  }
  document.addEventListener('keydown', (event) => {
    const target = event.target;
    const native = target.tagName === 'BUTTON' || target.tagName === 'SELECT' ||
                   (target.tagName === 'INPUT' && target.type !== 'range');
    if (event.code === 'Space' && !native) {  // a focused button or box handles space itself
      event.preventDefault();
      $('play').click();
    }
  });

  let lastFrameMs = null;
  function frame(nowMs) {
    if (state.playing) {
      // At most 0.1 s of motion per frame: a throttled or hidden page does not jump ahead.
      const dt = lastFrameMs === null ? 0 : Math.min((nowMs - lastFrameMs) / 1000, 0.1);
      let t = state.t + dt * state.speed;
      if (t > t1) {
        if (state.loop) {
          t = api.duration > 0 ? t0 + ((t - t0) % api.duration) : t0;
        } else {
          t = t1;
          setPlaying(false);
        }
      }
      applyTime(t);
      updateCursors(false);
    }
    lastFrameMs = nowMs;
    controls.update();
    render();
    requestAnimationFrame(frame);
  }

  // Summary of the file (solver status, replay result, ...).
  const summary = $('summary');
  const rows = [['robot', data.robot.name + ' (' + data.robot.joints.length + ' joints, ' +
                 data.robot.mass_kg.toFixed(1) + ' kg)'],
                ['samples', T.length + ' over ' + api.duration.toFixed(3) + ' s']];
  for (const [key, value] of Object.entries(data.summary || {})) {
    if (value === null || typeof value === 'object') continue;
    rows.push([key, typeof value === 'number' ? String(Math.round(value * 1e6) / 1e6) : String(value)]);
  }
  for (const [key, value] of rows) {
    const tr = summary.insertRow();
    tr.insertCell().textContent = key;
    tr.insertCell().textContent = value;
  }

  applyTime(t0);
  // Frame the robot: look at the middle of its bounding box from the front right.
  const box = new THREE.Box3().setFromObject(robot);
  if (!box.isEmpty()) {
    const centre = box.getCenter(new THREE.Vector3());
    const size = box.getSize(new THREE.Vector3()).length();
    const distance = 0.62 * size / Math.tan((camera.fov * Math.PI / 180) / 2);
    controls.target.copy(centre);
    camera.position.copy(centre).add(new THREE.Vector3(1.0, -1.3, 0.35).normalize().multiplyScalar(distance));
    controls.update();
  }
  render();
  api.timings_ms.scene = performance.now();
  requestAnimationFrame(frame);

  // ------------------------------------------------------------------------------------------
  // What tests and tools use.

  api.setTime = (t) => { setPlaying(false); setTime(t); return state.t; };
  api.time = () => state.t;
  api.play = () => setPlaying(true);
  api.pause = () => setPlaying(false);
  api.setSpeed = (speed) => { state.speed = speed; $('speed').value = String(speed); };
  // The angle of every joint of the data as the drawn robot has it now (rad).
  api.jointValues = () => {
    const values = {};
    for (const name of jointNames) values[name] = robot.joints[name].angle;
    return values;
  };
  api.basePosition = () => robot.position.toArray();
  // World position of a URDF link of the drawn robot (urdf-loader's kinematics), or null.
  api.linkPosition = (name) => {
    const link = robot.links[name];
    return link ? link.getWorldPosition(new THREE.Vector3()).toArray() : null;
  };
  api.comPosition = () => com.position.toArray();
  Promise.all(chartPromises).then(() => {
    api.charts = chartsElement.querySelectorAll('.js-plotly-plot').length;
    api.timings_ms.charts = performance.now();
    api.ready = true;
  }, (error) => fail('the charts could not be drawn: ' + error));
})();
