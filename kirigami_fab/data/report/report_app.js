// report.html page script (kirigami_fab.io.report_html): reads the embedded data, draws M with
// three.js, folds it along the library's fold path, fills the tables. No network access.
import * as THREE from "three";
import { OrbitControls } from "three/addons/OrbitControls.js";

const body = document.body;
const DATA = JSON.parse(document.getElementById("report-data").textContent);

function decode(text, Type) {
  const bin = atob(text);
  const bytes = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
  return new Type(bytes.buffer);   // the page is little-endian data on little-endian machines
}

function el(tag, attrs, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) e.setAttribute(k, v);
  for (const c of children) e.append(c);
  return e;
}

function fmt(v) {
  if (typeof v !== "number") return String(v);
  if (Number.isInteger(v)) return String(v);
  const a = Math.abs(v);
  return a !== 0 && (a < 1e-3 || a >= 1e5) ? v.toExponential(3) : v.toPrecision(4);
}

// ---- the fold path (same maths as kirigami_fab.fold_path.FoldPath.vertices) --------------------
const NV = DATA.mesh.n_vertices, NF = DATA.mesh.n_faces;
const flat2 = decode(DATA.mesh.flat, Float64Array);
const folded = decode(DATA.mesh.folded, Float64Array);
const faces = decode(DATA.mesh.faces, Uint32Array);
const parent = decode(DATA.fold.parent, Int32Array);
const order = decode(DATA.fold.order, Uint32Array);
const rotvec = decode(DATA.fold.rotvec, Float64Array);
const centre = decode(DATA.fold.centre, Float64Array);
const advance = decode(DATA.fold.advance, Float64Array);
const flat = new Float64Array(NV * 3);
for (let v = 0; v < NV; v++) { flat[3 * v] = flat2[2 * v]; flat[3 * v + 1] = flat2[2 * v + 1]; }
const count = new Float64Array(NV);
for (let i = 0; i < 4 * NF; i++) count[faces[i]] += 1;

const R = new Float64Array(9 * NF), D = new Float64Array(3 * NF);

function rotationExp(x, y, z, out) {   // Rodrigues, row-major 3x3
  const th = Math.hypot(x, y, z);
  const s = th > 0 ? 1 / th : 1;
  const kx = x * s, ky = y * s, kz = z * s;
  const sn = Math.sin(th), c = 1 - Math.cos(th);
  out[0] = 1 - c * (ky * ky + kz * kz); out[1] = -sn * kz + c * kx * ky; out[2] = sn * ky + c * kx * kz;
  out[3] = sn * kz + c * kx * ky; out[4] = 1 - c * (kx * kx + kz * kz); out[5] = -sn * kx + c * ky * kz;
  out[6] = -sn * ky + c * kx * kz; out[7] = sn * kx + c * ky * kz; out[8] = 1 - c * (kx * kx + ky * ky);
}

function vertexMean(t, out) {
  const S = new Float64Array(9), sd = new Float64Array(3);
  for (let n = 0; n < NF; n++) {
    const f = order[n], o = 3 * f;
    rotationExp(t * rotvec[o], t * rotvec[o + 1], t * rotvec[o + 2], S);
    for (let i = 0; i < 3; i++) {   // x -> S (x - c) + c + t a
      sd[i] = centre[o + i] - (S[3 * i] * centre[o] + S[3 * i + 1] * centre[o + 1] + S[3 * i + 2] * centre[o + 2]) + t * advance[o + i];
    }
    const p = parent[f];
    if (p < 0) {
      R.set(S, 9 * f); D.set(sd, 3 * f);
    } else {            // T_f = T_p o S_f
      const r = 9 * p;
      for (let i = 0; i < 3; i++) {
        for (let j = 0; j < 3; j++) {
          R[9 * f + 3 * i + j] = R[r + 3 * i] * S[j] + R[r + 3 * i + 1] * S[3 + j] + R[r + 3 * i + 2] * S[6 + j];
        }
        D[3 * f + i] = R[r + 3 * i] * sd[0] + R[r + 3 * i + 1] * sd[1] + R[r + 3 * i + 2] * sd[2] + D[3 * p + i];
      }
    }
  }
  out.fill(0);
  for (let f = 0; f < NF; f++) {
    const r = 9 * f, d = 3 * f;
    for (let k = 0; k < 4; k++) {
      const v = faces[4 * f + k], x = flat[3 * v], y = flat[3 * v + 1], z = flat[3 * v + 2];
      out[3 * v] += R[r] * x + R[r + 1] * y + R[r + 2] * z + D[d];
      out[3 * v + 1] += R[r + 3] * x + R[r + 4] * y + R[r + 5] * z + D[d + 1];
      out[3 * v + 2] += R[r + 6] * x + R[r + 7] * y + R[r + 8] * z + D[d + 2];
    }
  }
  for (let v = 0; v < NV; v++) {
    if (count[v] > 0) { out[3 * v] /= count[v]; out[3 * v + 1] /= count[v]; out[3 * v + 2] /= count[v]; }
    else { out[3 * v] = flat[3 * v]; out[3 * v + 1] = flat[3 * v + 1]; out[3 * v + 2] = flat[3 * v + 2]; }
  }
  return out;
}

const correction = new Float64Array(3 * NV);   // folded - mean(1): t = 1 gives M exactly
vertexMean(1, correction);
for (let i = 0; i < 3 * NV; i++) correction[i] = folded[i] - correction[i];

function foldVertices(t, out) {
  vertexMean(t, out);
  for (let i = 0; i < 3 * NV; i++) out[i] += t * correction[i];
  return out;
}

function selfTest() {   // read back by the tests (kirigami_fab's tests/io/test_report_browser.py)
  const X = new Float64Array(3 * NV);
  let devFlat = 0, devFolded = 0;
  foldVertices(0, X);
  for (let i = 0; i < 3 * NV; i++) devFlat = Math.max(devFlat, Math.abs(X[i] - flat[i]));
  foldVertices(1, X);
  for (let i = 0; i < 3 * NV; i++) devFolded = Math.max(devFolded, Math.abs(X[i] - folded[i]));
  foldVertices(DATA.fold.probe_t, X);
  const probe = DATA.fold.probe_vertices.map(v => [X[3 * v], X[3 * v + 1], X[3 * v + 2]]);
  document.getElementById("selftest").textContent = JSON.stringify(
    { dev_flat: devFlat, dev_folded: devFolded, probe_t: DATA.fold.probe_t, probe_vertices: DATA.fold.probe_vertices, probe });
}

// ---- colours ----------------------------------------------------------------------------------
const VIRIDIS = ["#440154", "#482475", "#414487", "#355f8d", "#2a788e", "#21918c", "#22a884", "#44bf70", "#7ad151", "#bddf26", "#fde725"]
  .map(h => new THREE.Color(h));
const KIND_COLOURS = [new THREE.Color("#e8c07a"), new THREE.Color("#b9cde0"), new THREE.Color("#cfd8c0")];
const FAULT = new THREE.Color("#e01010"), DIM = new THREE.Color("#d0d0d0"), STEP = new THREE.Color("#ffb000");

function ramp(x) {
  x = Math.min(1, Math.max(0, x)) * (VIRIDIS.length - 1);
  const i = Math.min(VIRIDIS.length - 2, Math.floor(x));
  return VIRIDIS[i].clone().lerp(VIRIDIS[i + 1], x - i);
}

const fields = {};
for (const [name, f] of Object.entries(DATA.fields)) fields[name] = { ...f, values: decode(f.values, Float32Array) };
const kind = decode(DATA.mesh.kind, Uint8Array);
const stepOfFace = decode(DATA.assembly.step_of_face, Uint16Array);
const faulty = new Set();
for (const f of Object.values(DATA.faults)) for (const i of f.faces) faulty.add(i);

function normaliser(field) {
  if (field.scale === "log") {
    const hi = Math.max(field.max, 1e-300), lo = Math.max(hi * 1e-4, field.min, 1e-300);
    const a = Math.log10(lo), b = Math.log10(hi);
    return { lo, hi, map: v => (b > a ? (Math.log10(Math.max(v, lo)) - a) / (b - a) : 0) };
  }
  const lo = field.min, hi = field.max;
  return { lo, hi, map: v => (hi > lo ? (v - lo) / (hi - lo) : 0) };
}

// ---- page text ---------------------------------------------------------------------------------
function fillTables() {
  const rep = DATA.report;
  const verdict = document.getElementById("verdict");
  verdict.textContent = rep.converged ? "converged" : "NOT converged";
  verdict.classList.add(rep.converged ? "ok" : "bad");
  document.getElementById("failed").textContent = rep.failed.length ? "why: " + rep.failed.join("; ") : "";
  const m = rep.metrics;
  const rows = [
    ["converged", rep.converged, "converged"],
    ["iterations", rep.iterations, "iterations"],
    ["time (s)", rep.seconds, "seconds"],
    ["L-Err (isometry, paper Fig. 17)", m.l_err, "metrics.l_err"],
    ["Pl-Err max (planarity)", m.planarity_max, "metrics.planarity_max"],
    ["Pl-Err mean", m.planarity_avg, "metrics.planarity_avg"],
    ["Pr-Err max (distance to reference)", m.surface_err_max, "metrics.surface_err_max"],
    ["Pr-Err mean", m.surface_err_avg, "metrics.surface_err_avg"],
    ["closure max", m.closure_max, "metrics.closure_max"],
    ["flipped faces (M-bar)", m.flipped_faces, "metrics.flipped_faces"],
    ["overlapping pairs (M-bar)", m.overlapping_pairs, "metrics.overlapping_pairs"],
    ["colliding pairs (M)", m.colliding_pairs, "metrics.colliding_pairs"],
    ["collision depth max", m.collision_depth_max, "metrics.collision_depth_max"],
    ["box height min (/ mean edge)", m.box_height_min, "metrics.box_height_min"],
    ["box height max (/ mean edge)", m.box_height_max, "metrics.box_height_max"],
  ];
  for (const k of Object.keys(m)) if (!rows.some(r => r[2] === "metrics." + k)) rows.push([k, m[k], "metrics." + k]);
  const table = document.getElementById("metrics-table");
  for (const [label, value, key] of rows) {
    const td = el("td", key ? { "data-key": key, "data-value": JSON.stringify(value) } : {}, fmt(value));
    table.append(el("tr", {}, el("th", {}, label), td));
  }
  const ptable = document.getElementById("parameters-table");
  ptable.append(el("tr", {}, el("th", {}, "kind"), el("td", { "data-key": "type", "data-value": JSON.stringify(rep.type) }, rep.type)));
  for (const [k, v] of Object.entries(rep.counts)) ptable.append(el("tr", {}, el("th", {}, k.replace(/_/g, " ")), el("td", {}, fmt(v))));
  for (const [k, v] of Object.entries(rep.parameters)) {
    const text = typeof v === "object" ? JSON.stringify(v) : fmt(v);
    ptable.append(el("tr", {}, el("th", {}, k), el("td", {}, text.length > 160 ? text.slice(0, 160) + " …" : text)));
  }
  const fs = document.getElementById("fault-summary");
  const lines = Object.values(DATA.faults).filter(f => f.faces.length);
  fs.append(lines.length ? el("p", { class: "fail" }, "Faces at fault: " + lines.map(f => `${f.faces.length} ${f.label}`).join("; ") + ".")
                         : el("p", { class: "pass" }, "No face at fault (no flip, overlap or collision)."));
  document.getElementById("side-up").textContent = DATA.assembly.side_up;
  const steps = document.getElementById("steps");
  DATA.assembly.steps.forEach((s, i) => {
    const li = el("li", { "data-step": i }, el("b", {}, s.title + ": "), s.text);
    li.addEventListener("click", () => { selectStep(li.classList.contains("active") ? -1 : i); });
    steps.append(li);
  });
  if (DATA.assembly.joints.length) {
    const t = el("table", {}, el("tr", {}, el("th", {}, "joint"), el("th", {}, "parts"), el("th", {}, "faces (labels)")));
    for (const j of DATA.assembly.joints) t.append(el("tr", {}, el("td", {}, j.label), el("td", {}, j.parts.join(" + ")), el("td", {}, j.faces.join(", "))));
    document.getElementById("joints").append(el("h3", {}, "Joints of the split design"), t);
  }
  fillSheets();
}

function fillSheets() {
  const S = DATA.sheets;
  if (!S) return;
  document.getElementById("sheets-empty").remove();
  const info = document.getElementById("sheets-info");
  const mat = S.material;
  const mt = el("table", {});
  const add = (t, k, v) => t.append(el("tr", {}, el("th", {}, k), el("td", {}, v)));
  add(mt, "material", `${mat.name}: ${mat.description}`);
  add(mt, "thickness", `${mat.thickness_mm} mm`);
  add(mt, "kerf", `${mat.kerf_mm} mm (${mat.kerf_compensation === "geometry" ? "offset in the geometry" : "laser software compensates"})`);
  add(mt, "fold method", mat.fold_method);
  add(mt, "bed", `${mat.bed_mm[0]} x ${mat.bed_mm[1]} mm`);
  add(mt, "through cuts", `${(S.through_cut_length_mm / 1000).toFixed(3)} m`);
  add(mt, "all paths", `${(S.total_cut_length_mm / 1000).toFixed(3)} m`);
  add(mt, "laser time (estimate)", `${(S.estimated_job_seconds / 60).toFixed(1)} min`);
  const lt = el("table", {}, el("tr", {}, el("th", {}, "layer"), el("th", {}, "length (m)")));
  for (const [k, v] of Object.entries(S.cut_length_by_layer_mm)) lt.append(el("tr", {}, el("td", {}, k), el("td", {}, (v / 1000).toFixed(3))));
  const st = el("table", {}, el("tr", {}, el("th", {}, "sheet"), el("th", {}, "through cut (m)"), el("th", {}, "time (min)"), el("th", {}, "files")));
  for (const s of S.per_sheet) st.append(el("tr", {}, el("td", {}, s.index), el("td", {}, (s.through_cut_mm / 1000).toFixed(3)), el("td", {}, (s.seconds / 60).toFixed(1)), el("td", {}, s.files.join(" "))));
  const bt = el("table", {}, el("tr", {}, ...["part", "sheet", "faces", "tops", "sides", "flat", "size (mm)", "joints"].map(h => el("th", {}, h))));
  for (const p of S.bill) bt.append(el("tr", {}, el("td", {}, p.name), el("td", {}, p.sheet), el("td", {}, p.faces), el("td", {}, p.tops), el("td", {}, p.sides), el("td", {}, p.flat), el("td", {}, `${p.size_mm[0]} x ${p.size_mm[1]}${p.rotated ? " (turned)" : ""}`), el("td", {}, p.joints.join(" "))));
  info.append(el("div", {}, el("h3", {}, "Material and job"), mt), el("div", {}, el("h3", {}, "Cut lengths"), lt, el("h3", {}, "Per sheet"), st),
              el("div", {}, el("h3", {}, "Bill of parts"), bt));
  const layers = new Set([...document.querySelectorAll("svg.sheet .layer")].map(p => p.dataset.layer));
  const box = document.getElementById("layers");
  box.append(el("span", { class: "muted" }, "Layers: "));
  for (const name of layers) {
    const id = "layer-" + name;
    const cb = el("input", { type: "checkbox", id, checked: "" });
    cb.addEventListener("change", () => document.querySelectorAll(`svg.sheet .layer-${name}`).forEach(p => { p.style.display = cb.checked ? "" : "none"; }));
    box.append(el("label", { for: id }, cb, " " + name.toLowerCase().replace(/_/g, " ")));
  }
}

// ---- 3D -----------------------------------------------------------------------------------------
let scene, camera, renderer, controls, meshGeometry, lineGeometry, foldLines;
let currentT = 1, activeStep = -1;
const X = new Float64Array(3 * NV);
const TRI = [0, 1, 2, 0, 2, 3];

function faceColours() {
  const sel = document.getElementById("field").value;
  const showFaults = document.getElementById("show-faults").checked;
  const colours = meshGeometry.getAttribute("color").array;
  let map = null;
  if (sel !== "kind") {
    const n = normaliser(fields[sel]);
    map = n.map;
    document.getElementById("legend-lo").textContent = fmt(n.lo);
    document.getElementById("legend-hi").textContent = fmt(n.hi);
    document.getElementById("legend-label").textContent = fields[sel].label + (fields[sel].scale === "log" ? " (log scale)" : "");
    drawLegend(true);
  } else {
    document.getElementById("legend-lo").textContent = "top";
    document.getElementById("legend-hi").textContent = "flat";
    document.getElementById("legend-label").textContent = "face kind: top (sand), side (blue), flat (green)";
    drawLegend(false);
  }
  const values = map ? fields[sel].values : null;
  for (let f = 0; f < NF; f++) {
    let c = map ? ramp(map(values[f])) : KIND_COLOURS[kind[f]] || KIND_COLOURS[0];
    if (activeStep >= 0) c = stepOfFace[f] === activeStep ? STEP : stepOfFace[f] < activeStep ? c : DIM;
    if (showFaults && faulty.has(f)) c = FAULT;
    for (let k = 0; k < 6; k++) { colours[18 * f + 3 * k] = c.r; colours[18 * f + 3 * k + 1] = c.g; colours[18 * f + 3 * k + 2] = c.b; }
  }
  meshGeometry.getAttribute("color").needsUpdate = true;
  render();
}

function drawLegend(continuous) {
  const c = document.querySelector("#legend canvas"), g = c.getContext("2d");
  for (let x = 0; x < c.width; x++) {
    const col = continuous ? ramp(x / (c.width - 1)) : KIND_COLOURS[Math.min(2, Math.floor(3 * x / c.width))];
    g.fillStyle = "#" + col.getHexString();
    g.fillRect(x, 0, 1, c.height);
  }
}

function setT(t) {
  currentT = t;
  foldVertices(t, X);
  const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
  for (let v = 0; v < NV; v++) for (let i = 0; i < 3; i++) { lo[i] = Math.min(lo[i], X[3 * v + i]); hi[i] = Math.max(hi[i], X[3 * v + i]); }
  offset = [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), 0.5 * (lo[2] + hi[2])];   // the model stays in the middle
  const pos = meshGeometry.getAttribute("position").array;
  for (let f = 0; f < NF; f++) {
    for (let k = 0; k < 6; k++) {
      const v = faces[4 * f + TRI[k]];
      pos[18 * f + 3 * k] = X[3 * v] - offset[0]; pos[18 * f + 3 * k + 1] = X[3 * v + 1] - offset[1]; pos[18 * f + 3 * k + 2] = X[3 * v + 2] - offset[2];
    }
  }
  meshGeometry.getAttribute("position").needsUpdate = true;
  const lp = lineGeometry.getAttribute("position").array;
  for (let i = 0; i < 3 * NV; i++) lp[i] = X[i] - offset[i % 3];
  lineGeometry.getAttribute("position").needsUpdate = true;
  meshGeometry.computeBoundingSphere();
  document.getElementById("t-value").textContent = t.toFixed(2);
  body.dataset.t = String(t);
  render();
}

function render() { if (renderer) renderer.render(scene, camera); }

let offset = [0, 0, 0];

function edgeIndex(text) { return decode(text, Uint32Array); }

function init3D() {
  const holder = document.getElementById("viewer");
  try {
    renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  } catch (err) {
    document.getElementById("viewer-message").textContent = "This browser cannot draw WebGL, so the 3D view is off. " +
      "The tables below are complete. (" + String(err && err.message || err) + ")";
    body.dataset.webglError = String(err && err.message || err);
    return false;
  }
  document.getElementById("viewer-message").remove();
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  renderer.setSize(holder.clientWidth, holder.clientHeight);
  renderer.setClearColor(0xf4f6f8, 1);
  holder.append(renderer.domElement);
  scene = new THREE.Scene();
  // frame the larger end state (each frame is centred on the model, see setT)
  let radius = 0;
  for (const P of [flat, folded]) {
    const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
    for (let v = 0; v < NV; v++) for (let i = 0; i < 3; i++) { lo[i] = Math.min(lo[i], P[3 * v + i]); hi[i] = Math.max(hi[i], P[3 * v + i]); }
    radius = Math.max(radius, 0.5 * Math.hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]));
  }
  radius = radius || 1;
  camera = new THREE.PerspectiveCamera(35, holder.clientWidth / holder.clientHeight, radius / 100, radius * 100);
  camera.up.set(0, 0, 1);
  camera.position.set(radius * 1.42, -radius * 1.95, radius * 1.58);
  camera.lookAt(0, 0, 0);
  scene.add(new THREE.HemisphereLight(0xffffff, 0x667788, 1.6));
  const sun = new THREE.DirectionalLight(0xffffff, 1.6);
  sun.position.set(radius, -radius * 0.5, radius * 2);
  camera.add(sun);
  scene.add(camera);
  meshGeometry = new THREE.BufferGeometry();
  meshGeometry.setAttribute("position", new THREE.BufferAttribute(new Float32Array(18 * NF), 3));
  meshGeometry.setAttribute("color", new THREE.BufferAttribute(new Float32Array(18 * NF), 3));
  const material = new THREE.MeshPhongMaterial({ vertexColors: true, side: THREE.DoubleSide, flatShading: true, shininess: 12,
                                                 polygonOffset: true, polygonOffsetFactor: 1, polygonOffsetUnits: 1 });
  scene.add(new THREE.Mesh(meshGeometry, material));
  lineGeometry = new THREE.BufferGeometry();
  lineGeometry.setAttribute("position", new THREE.BufferAttribute(new Float32Array(3 * NV), 3));
  const lines = (text, colour, width) => {
    const g = new THREE.BufferGeometry();
    g.setAttribute("position", lineGeometry.getAttribute("position"));   // one shared position buffer
    g.setIndex(new THREE.BufferAttribute(edgeIndex(text), 1));
    return new THREE.LineSegments(g, new THREE.LineBasicMaterial({ color: colour, linewidth: width }));
  };
  foldLines = new THREE.Group();
  foldLines.add(lines(DATA.edges.mountain, 0xff00ff, 1), lines(DATA.edges.valley, 0x00beff, 1));
  scene.add(foldLines);
  scene.add(lines(DATA.edges.cut, 0x333333, 1));
  controls = new OrbitControls(camera, renderer.domElement);
  controls.addEventListener("change", render);
  window.addEventListener("resize", () => {
    camera.aspect = holder.clientWidth / holder.clientHeight;
    camera.updateProjectionMatrix();
    renderer.setSize(holder.clientWidth, holder.clientHeight);
    render();
  });
  return true;
}

function selectStep(i) {
  activeStep = i;
  document.querySelectorAll("#steps li").forEach(li => li.classList.toggle("active", Number(li.dataset.step) === i));
  document.querySelectorAll("svg.sheet .step").forEach(p => p.classList.toggle("active", Number(p.dataset.step) === i));
  if (meshGeometry) faceColours();
}

let playing = null;
function play(seconds = 4) {
  const button = document.getElementById("play"), slider = document.getElementById("fold");
  if (playing) { cancelAnimationFrame(playing); playing = null; button.textContent = "Play"; return; }
  button.textContent = "Pause";
  let start = null;
  const from = currentT >= 1 ? 0 : currentT;
  const step = now => {
    if (start === null) start = now;
    const t = Math.min(1, from + (now - start) / (1000 * seconds));
    slider.value = String(Math.round(1000 * t));
    setT(t);
    if (t < 1) playing = requestAnimationFrame(step);
    else { playing = null; button.textContent = "Play"; body.dataset.played = "1"; }
  };
  playing = requestAnimationFrame(step);
}

function main() {
  fillTables();
  selfTest();
  const select = document.getElementById("field");
  for (const [name, f] of Object.entries(fields)) select.append(el("option", { value: name }, f.label.split(" (")[0]));
  select.append(el("option", { value: "kind" }, "face kind (top, side, flat)"));
  const params = new URLSearchParams(location.hash.slice(1));   // e.g. #t=0.5&field=isometry&view=3d&step=2
  if (params.get("view") === "3d") body.classList.add("solo");   // the 3D view alone, filling the window
  if (params.get("field") && (fields[params.get("field")] || params.get("field") === "kind")) select.value = params.get("field");
  const t0 = params.has("t") ? Math.min(1, Math.max(0, Number(params.get("t")) || 0)) : 1;
  const drawn = init3D();
  if (drawn) {
    select.addEventListener("change", faceColours);
    document.getElementById("show-faults").addEventListener("change", faceColours);
    document.getElementById("show-folds").addEventListener("change", e => { foldLines.visible = e.target.checked; render(); });
    const slider = document.getElementById("fold");
    slider.value = String(Math.round(1000 * t0));
    slider.addEventListener("input", () => setT(Number(slider.value) / 1000));
    document.getElementById("play").addEventListener("click", () => play());
    setT(t0);
    faceColours();
  }
  if (params.has("step")) selectStep(Number(params.get("step")));   // e.g. #step=2: that folding step shown
  if (drawn && params.has("play")) play(Number(params.get("play")) || 4);   // #play=SECONDS
  body.dataset.faces = String(NF);
  body.dataset.loadMs = performance.now().toFixed(0);   // navigation start to drawn (the note's load time)
  body.dataset.status = drawn ? "drawn" : "no-webgl";
}

try {
  main();
} catch (err) {
  body.dataset.status = "error";
  body.dataset.error = String(err && err.stack || err);
  throw err;
}
