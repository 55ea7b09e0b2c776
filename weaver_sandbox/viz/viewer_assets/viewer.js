// The replay page of `weaver view` (weaver_sandbox/viz/viewer.py; design D-180, docs/design/viewer.md).
// The robot is built from the URDF text in the data (links' visuals, joints' origins and axes), posed by
// the recorded body pose and joint angles: the page's own forward kinematics is three.js's scene graph.
// Coordinates: the world frame 0 (z up, m); meshcat's scene root turns it into three.js's y-up frame.
// Tests read the page through window.weaverViewer (setTime, setFrame, linkPoses, info).
"use strict";
(function () {
  const THREE = MeshCat.THREE;
  const DATA = JSON.parse(document.getElementById("weaver-data").textContent);
  const N = DATA.t.length;
  const CONTACT_COLOR = 0xff7f0e;
  const AIR_COLOR = 0x202020;
  const viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
  viewer.set_property(["Background"], "top_color", [0.93, 0.95, 0.98]);
  viewer.set_property(["Background"], "bottom_color", [0.62, 0.67, 0.75]);
  viewer.set_property(["Grid"], "visible", false);  // the terrain carries its own 0.5 m checker

  // ---- URDF -> three.js scene graph (box, sphere, cylinder and capsule visuals) ----
  function numbers(text, n) {
    const v = (text || "").trim().split(/\s+/).filter((s) => s.length).map(Number);
    while (v.length < n) v.push(0);
    return v;
  }
  function originMatrix(el) {  // URDF <origin xyz rpy>: Trans(xyz) Rz(yaw) Ry(pitch) Rx(roll)
    const xyz = numbers(el && el.getAttribute("xyz"), 3), rpy = numbers(el && el.getAttribute("rpy"), 3);
    const m = new THREE.Matrix4().makeRotationFromEuler(new THREE.Euler(rpy[0], rpy[1], rpy[2], "ZYX"));
    return m.setPosition(xyz[0], xyz[1], xyz[2]);
  }
  function fixed(object, matrix) {
    object.matrixAutoUpdate = false;
    object.matrix.copy(matrix);
    return object;
  }
  function alongZ(geometry) { return geometry.rotateX(Math.PI / 2); }  // three's cylinders run along y
  function shape(geom, material) {
    const g = geom.firstElementChild, tag = g.tagName, r = Number(g.getAttribute("radius"));
    const len = Number(g.getAttribute("length"));
    if (tag === "box") {
      const s = numbers(g.getAttribute("size"), 3);
      return new THREE.Mesh(new THREE.BoxGeometry(s[0], s[1], s[2]), material);
    }
    if (tag === "sphere") return new THREE.Mesh(new THREE.SphereGeometry(r, 20, 14), material);
    if (tag === "cylinder") return new THREE.Mesh(alongZ(new THREE.CylinderGeometry(r, r, len, 20)), material);
    if (tag === "capsule") {
      const group = new THREE.Group();
      group.add(new THREE.Mesh(alongZ(new THREE.CylinderGeometry(r, r, len, 20, 1, true)), material));
      for (const z of [-len / 2, len / 2]) {
        const cap = new THREE.Mesh(new THREE.SphereGeometry(r, 20, 10), material);
        cap.position.z = z;
        group.add(cap);
      }
      return group;
    }
    console.warn("weaver view: URDF geometry not drawn:", tag);
    return new THREE.Group();
  }
  function buildRobot(urdfText) {
    const doc = new DOMParser().parseFromString(urdfText, "application/xml");
    const colors = {};
    for (const m of doc.querySelectorAll("robot > material")) {
      const c = numbers(m.querySelector("color").getAttribute("rgba"), 4);
      colors[m.getAttribute("name")] = new THREE.Color(c[0], c[1], c[2]);
    }
    const links = {}, joints = {}, feet = {};
    for (const link of doc.querySelectorAll("robot > link")) {
      const name = link.getAttribute("name"), group = new THREE.Group();
      group.name = name;
      for (const visual of link.querySelectorAll("visual")) {
        const matName = visual.querySelector("material").getAttribute("name");
        const material = new THREE.MeshPhongMaterial({ color: colors[matName] || 0x888888, shininess: 30 });
        if (name.endsWith("_foot")) feet[name] = material;  // own material per foot: coloured by contact
        group.add(fixed(shape(visual.querySelector("geometry"), material), originMatrix(visual.querySelector("origin"))));
      }
      links[name] = group;
    }
    const children = new Set();
    for (const joint of doc.querySelectorAll("robot > joint")) {
      const parent = links[joint.querySelector("parent").getAttribute("link")];
      const child = links[joint.querySelector("child").getAttribute("link")];
      const origin = fixed(new THREE.Group(), originMatrix(joint.querySelector("origin")));
      const motion = new THREE.Group();  // the joint's rotation about its axis, set per frame
      motion.userData.axis = new THREE.Vector3(...numbers(joint.querySelector("axis") &&
                                                          joint.querySelector("axis").getAttribute("xyz"), 3));
      parent.add(origin);
      origin.add(motion);
      motion.add(child);
      joints[joint.getAttribute("name")] = motion;
      children.add(child.name);
    }
    const root = Object.values(links).find((l) => !children.has(l.name));
    return { root, links, joints, feet };
  }

  const robot = buildRobot(DATA.urdf);
  const robotFrame = fixed(new THREE.Group(), new THREE.Matrix4());  // world <- body, set per frame
  robotFrame.add(robot.root);
  viewer.set_object(["weaver", "robot"], robotFrame);

  // ---- terrain: the height grid as one mesh, coloured by height with a 0.5 m checker ----
  function buildTerrain(t) {
    const bytes = Uint8Array.from(atob(t.heights_b64), (c) => c.charCodeAt(0));
    const view = new DataView(bytes.buffer), n = t.nx * t.ny;
    const pos = new Float32Array(3 * n), col = new Float32Array(3 * n);
    let lo = Infinity, hi = -Infinity;
    const h = new Float32Array(n);
    for (let k = 0; k < n; k++) {
      h[k] = view.getInt16(2 * k, true) * t.scale_m;
      lo = Math.min(lo, h[k]);
      hi = Math.max(hi, h[k]);
    }
    const low = new THREE.Color(0x8a9a6b), high = new THREE.Color(0xc49a6c), c = new THREE.Color();
    for (let j = 0; j < t.ny; j++) {
      for (let i = 0; i < t.nx; i++) {
        const k = j * t.nx + i, x = t.x0 + i * t.cell_m, y = t.y0 + j * t.cell_m;
        pos.set([x, y, h[k]], 3 * k);
        c.copy(low).lerp(high, hi > lo ? (h[k] - lo) / (hi - lo) : 0);
        const checker = (Math.floor(x / 0.5) + Math.floor(y / 0.5)) % 2 === 0 ? 1.0 : 0.9;
        col.set([c.r * checker, c.g * checker, c.b * checker], 3 * k);
      }
    }
    const index = new Uint32Array(6 * (t.nx - 1) * (t.ny - 1));
    let m = 0;
    for (let j = 0; j + 1 < t.ny; j++) {
      for (let i = 0; i + 1 < t.nx; i++) {
        const a = j * t.nx + i, b = a + 1, d = a + t.nx, e = d + 1;
        index.set([a, b, e, a, e, d], m);
        m += 6;
      }
    }
    const geometry = new THREE.BufferGeometry();
    geometry.setAttribute("position", new THREE.BufferAttribute(pos, 3));
    geometry.setAttribute("color", new THREE.BufferAttribute(col, 3));
    geometry.setIndex(new THREE.BufferAttribute(index, 1));
    geometry.computeVertexNormals();
    return new THREE.Mesh(geometry, new THREE.MeshLambertMaterial({ vertexColors: true }));
  }
  viewer.set_object(["weaver", "terrain"], buildTerrain(DATA.terrain));
  function buildFloor() {  // the flat floor beyond the grid (z0 = 0 for every built-in type), just below it;
    // lit per pixel (Phong): a Lambert material lights per vertex, and these vertices are 30 m away
    const canvas = document.createElement("canvas");
    canvas.width = canvas.height = 2;
    const ctx = canvas.getContext("2d");
    [["#7c8b60", 0, 0], ["#8a9a6b", 1, 0], ["#8a9a6b", 0, 1], ["#7c8b60", 1, 1]].forEach(([c, x, y]) => {
      ctx.fillStyle = c;
      ctx.fillRect(x, y, 1, 1);
    });
    const texture = new THREE.CanvasTexture(canvas);
    texture.magFilter = THREE.NearestFilter;
    texture.wrapS = texture.wrapT = THREE.RepeatWrapping;
    texture.repeat.set(30, 30);  // 60 m: one texture tile per metre, 0.5 m squares like the grid's checker
    const floor = new THREE.Mesh(new THREE.PlaneGeometry(60, 60), new THREE.MeshPhongMaterial({ map: texture, shininess: 0, specular: 0x000000 }));
    floor.position.set(Math.round(DATA.pos[0][0]), Math.round(DATA.pos[0][1]), -0.003);
    return floor;
  }
  viewer.set_object(["weaver", "floor"], buildFloor());

  // ---- body path: all of it faint, the part walked so far strong; contact marks under the feet ----
  function pathLine(color, opacity) {
    const pts = new Float32Array(3 * N);
    DATA.pos.forEach((p, k) => pts.set(p, 3 * k));
    const g = new THREE.BufferGeometry();
    g.setAttribute("position", new THREE.BufferAttribute(pts, 3));
    return new THREE.Line(g, new THREE.LineBasicMaterial({ color, transparent: opacity < 1, opacity }));
  }
  viewer.set_object(["weaver", "path", "planned"], pathLine(0x1f3f9f, 0.35));
  const walked = pathLine(0x1f3f9f, 1.0);
  viewer.set_object(["weaver", "path", "walked"], walked);
  const marks = new THREE.Group();
  const markMaterial = new THREE.MeshBasicMaterial({ color: CONTACT_COLOR, transparent: true, opacity: 0.8 });
  for (let l = 0; l < DATA.legs.length; l++) {
    marks.add(new THREE.Mesh(new THREE.RingGeometry(0.018, 0.03, 24), markMaterial));
  }
  viewer.set_object(["weaver", "contacts"], marks);

  // ---- posing a frame ----
  const linkNames = DATA.joints.concat(["foot"]);
  const toWorld = new THREE.Matrix4();
  function worldMatrix(object) {  // object's frame in the world frame 0 (undoing meshcat's y-up root)
    return new THREE.Matrix4().multiplyMatrices(toWorld.copy(viewer.scene.matrixWorld).invert(), object.matrixWorld);
  }
  let frame = 0;
  function poseFrame(i) {
    const p = DATA.pos[i], r = DATA.rpy[i], q = DATA.q[i];
    robotFrame.matrix.makeRotationFromEuler(new THREE.Euler(r[0], r[1], r[2], "ZYX")).setPosition(p[0], p[1], p[2]);
    DATA.legs.forEach((leg, l) => DATA.joints.forEach((joint, j) => {
      const motion = robot.joints[`${leg}_${joint}_joint`];
      motion.quaternion.setFromAxisAngle(motion.userData.axis, q[l * DATA.joints.length + j]);
    }));
    viewer.scene.updateMatrixWorld(true);
    DATA.legs.forEach((leg, l) => {
      const down = DATA.contact[i][l] === "1";
      robot.feet[`${leg}_foot`].color.setHex(down ? CONTACT_COLOR : AIR_COLOR);
      const mark = marks.children[l], foot = new THREE.Vector3().setFromMatrixPosition(worldMatrix(robot.links[`${leg}_foot`]));
      mark.visible = down;
      mark.position.set(foot.x, foot.y, foot.z + 0.002);
    });
    walked.geometry.setDrawRange(0, i + 1);
  }

  // ---- camera: behind and beside the start, following the body in x and y ----
  const three = (p) => new THREE.Vector3(p[0], p[2], -p[1]);  // world frame 0 -> three.js world
  viewer.camera.position.copy(three([DATA.pos[0][0] - 0.55, DATA.pos[0][1] - 0.95, DATA.pos[0][2] + 0.5]));
  viewer.controls.target.copy(three(DATA.pos[0]));
  function follow(i) {
    const d = three(DATA.pos[i]).sub(viewer.controls.target);
    d.y = 0;  // three's y is the world's z: keep the height, follow x and y
    viewer.camera.position.add(d);
    viewer.controls.target.add(d);
  }

  // ---- plots beside the view (SVG), the cursor at the shown time; a click seeks ----
  const SVG = "http://www.w3.org/2000/svg", W = 376, H = 96, M = { l: 44, r: 6, t: 6, b: 16 };
  const t0 = DATA.t[0], t1 = DATA.t[N - 1] > t0 ? DATA.t[N - 1] : t0 + 1;
  const xOf = (t) => M.l + (W - M.l - M.r) * (t - t0) / (t1 - t0);
  const cursors = [];
  function el(tag, attrs, parent) {
    const e = document.createElementNS(SVG, tag);
    for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
    if (parent) parent.appendChild(e);
    return e;
  }
  function text(parent, x, y, s, anchor) {
    const e = el("text", { x, y, "font-size": 10, fill: "#555", "text-anchor": anchor || "start" }, parent);
    e.textContent = s;
    return e;
  }
  function axes(title, unit, height) {
    const box = document.createElement("div");
    box.className = "plot";
    box.innerHTML = `<div class="title"></div>`;
    box.firstChild.textContent = `${title} (${unit})`;
    const svg = el("svg", { width: W, height, viewBox: `0 0 ${W} ${height}` });
    box.appendChild(svg);
    document.getElementById("plots").appendChild(box);
    el("rect", { x: M.l, y: M.t, width: W - M.l - M.r, height: height - M.t - M.b, fill: "#fafbfc", stroke: "#ccd" }, svg);
    text(svg, M.l, height - 4, `${t0.toFixed(1)} s`);
    text(svg, W - M.r, height - 4, `${t1.toFixed(1)} s`, "end");
    cursors.push(el("line", { y1: M.t, y2: height - M.b, stroke: "#000", "stroke-width": 1 }, svg));
    svg.addEventListener("click", (ev) => {
      const r = svg.getBoundingClientRect(), x = (ev.clientX - r.left) * W / r.width;
      setTime(t0 + (x - M.l) / (W - M.l - M.r) * (t1 - t0));
    });
    return svg;
  }
  function linePlot(plot) {
    const svg = axes(plot.title, plot.unit, H);
    const all = plot.lines.flatMap((line) => line[2].filter((v) => v !== null));
    let lo = Math.min(...all), hi = Math.max(...all);
    if (!(hi > lo)) { lo -= 0.5; hi += 0.5; }
    const yOf = (v) => M.t + (H - M.t - M.b) * (hi - v) / (hi - lo);
    text(svg, M.l - 3, M.t + 8, hi.toPrecision(3), "end");
    text(svg, M.l - 3, H - M.b, lo.toPrecision(3), "end");
    plot.lines.forEach(([name, color, values], k) => {
      const pts = values.map((v, i) => (v === null ? null : `${xOf(DATA.t[i]).toFixed(1)},${yOf(v).toFixed(1)}`));
      el("polyline", { points: pts.filter((s) => s).join(" "), fill: "none", stroke: color, "stroke-width": 1.2 }, svg);
      const label = text(svg, W - M.r - 4 - 40 * (plot.lines.length - 1 - k), M.t + 10, name, "end");
      label.setAttribute("fill", color);
    });
  }
  function gaitPlot() {  // one row per leg, a bar where its foot is on the ground
    const rowH = 9, height = M.t + M.b + rowH * DATA.legs.length;
    const svg = axes("feet on the ground", "legs 1-6", height);
    DATA.legs.forEach((leg, l) => {
      const y = M.t + l * rowH + 1;
      text(svg, M.l - 3, y + 7, `${l + 1}`, "end");
      let start = null;
      for (let i = 0; i <= N; i++) {
        const down = i < N && DATA.contact[i][l] === "1";
        if (down && start === null) start = i;
        if (!down && start !== null) {
          const x0 = xOf(DATA.t[start]), x1 = xOf(DATA.t[Math.min(i, N - 1)]);
          el("rect", { x: x0, y, width: Math.max(x1 - x0, 0.5), height: rowH - 2, fill: "#ff7f0e" }, svg);
          start = null;
        }
      }
    });
  }
  DATA.plots.forEach(linePlot);
  gaitPlot();

  // ---- info, slider, play ----
  document.getElementById("title").textContent = `${DATA.name}: ${DATA.status || "run"}`;
  const mt = DATA.metrics, fmt = (k, d, u) => (typeof mt[k] === "number" ? `${k} ${mt[k].toFixed(d)}${u}` : null);
  document.getElementById("info").textContent = [
    `terrain ${DATA.terrain.type}`, `${N} frames over ${(t1 - t0).toFixed(1)} s`,
    fmt("distance_m", 2, " m"), fmt("mean_velocity_mps", 3, " m/s"), fmt("cot", 2, ""),
  ].filter((s) => s).join(" | ");
  document.getElementById("legend").innerHTML =
    '<span><i style="background:#ff7f0e"></i>foot on the ground</span><span><i style="background:#202020"></i>' +
    'foot in the air</span><span><i style="background:#1f3f9f"></i>body path</span>';
  const slider = document.getElementById("slider"), timeLabel = document.getElementById("time");
  slider.max = String(N - 1);

  function setFrame(i) {
    frame = Math.max(0, Math.min(N - 1, Math.round(i)));
    poseFrame(frame);
    if (document.getElementById("follow").checked) follow(frame);
    slider.value = String(frame);
    timeLabel.textContent = `t = ${DATA.t[frame].toFixed(2)} s  (frame ${frame + 1}/${N})`;
    const x = xOf(DATA.t[frame]);
    cursors.forEach((c) => { c.setAttribute("x1", x); c.setAttribute("x2", x); });
    viewer.set_dirty();
    return frame;
  }
  function frameAt(t) {  // the last frame at or before t (the first one before the start)
    let lo = 0, hi = N - 1;
    while (lo < hi) {
      const mid = (lo + hi + 1) >> 1;
      if (DATA.t[mid] <= t) lo = mid; else hi = mid - 1;
    }
    return lo;
  }
  function setTime(t) { return DATA.t[setFrame(frameAt(t))]; }
  slider.addEventListener("input", () => setFrame(Number(slider.value)));

  let playing = false, playClock = 0, playStart = 0;
  const playButton = document.getElementById("play");
  function tick(now) {
    if (!playing) return;
    const t = playStart + (now - playClock) / 1000 * Number(document.getElementById("speed").value);
    setTime(t);
    if (t >= DATA.t[N - 1]) { togglePlay(); return; }
    requestAnimationFrame(tick);
  }
  function togglePlay() {
    playing = !playing;
    playButton.innerHTML = playing ? "&#10074;&#10074;" : "&#9654;";
    if (playing) {
      if (frame >= N - 1) setFrame(0);
      playStart = DATA.t[frame];
      playClock = performance.now();
      requestAnimationFrame(tick);
    }
  }
  playButton.addEventListener("click", togglePlay);
  document.getElementById("speed").addEventListener("change", () => { playStart = DATA.t[frame]; playClock = performance.now(); });
  document.addEventListener("keydown", (ev) => { if (ev.code === "Space") { ev.preventDefault(); togglePlay(); } });

  // ---- what tests read ----
  function pose(object) {
    const m = worldMatrix(object).elements;  // column-major
    return { position: [m[12], m[13], m[14]], rotation: [[m[0], m[4], m[8]], [m[1], m[5], m[9]], [m[2], m[6], m[10]]] };
  }
  function linkPoses() {  // world frames (m) of the body and of every leg link the page draws, as drawn now
    viewer.scene.updateMatrixWorld(true);
    return {
      frame, t: DATA.t[frame], body: pose(robot.root),
      legs: DATA.legs.map((leg) => linkNames.map((name) => ({ name: `${leg}_${name}`, ...pose(robot.links[`${leg}_${name}`]) }))),
      footColors: DATA.legs.map((leg) => robot.feet[`${leg}_foot`].color.getHex()),
      contact: DATA.legs.map((leg, l) => DATA.contact[frame][l] === "1"),
    };
  }
  setFrame(0);
  window.weaverViewer = { viewer, setTime, setFrame, linkPoses, frames: N, times: DATA.t, ready: true };
})();
