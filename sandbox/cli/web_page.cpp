#include "cli/web_page.h"

#include <unistd.h>

#include <cstring>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "io/output.h"

namespace fs = std::filesystem;

namespace rad::cli {

namespace {

// RFC 4648 base64 of raw bytes (the page decodes it with atob into typed arrays).
std::string base64(const void* data, std::size_t size) {
    static const char* alphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    const auto* p = static_cast<const unsigned char*>(data);
    std::string out;
    out.reserve((size + 2) / 3 * 4);
    for (std::size_t i = 0; i < size; i += 3) {
        const std::uint32_t a = p[i], b = i + 1 < size ? p[i + 1] : 0, c = i + 2 < size ? p[i + 2] : 0;
        const std::uint32_t triple = (a << 16) | (b << 8) | c;
        out += alphabet[(triple >> 18) & 63];
        out += alphabet[(triple >> 12) & 63];
        out += i + 1 < size ? alphabet[(triple >> 6) & 63] : '=';
        out += i + 2 < size ? alphabet[triple & 63] : '=';
    }
    return out;
}

template <class T>
std::string base64(const std::vector<T>& values) {
    return base64(values.data(), values.size() * sizeof(T));
}


// Text inside <script>: a "</" would end the element; JSON and JS allow "<\/" for it.
std::string scriptSafe(std::string text) {
    for (std::size_t at = text.find("</"); at != std::string::npos; at = text.find("</", at + 3)) text.replace(at, 2, "<\\/");
    return text;
}

const char* kStrings = R"JSON({
 "en": {"title": "Radiosity", "iteration": "Iteration", "play": "Play", "pause": "Pause",
        "method": "Method", "mesher": "mesher", "form_factors": "form factors", "solver": "solver",
        "display": "display", "elements": "elements", "times": "Times", "time_mesh": "mesh",
        "time_form_factors": "form factors", "time_solve": "solve", "time_total": "total (whole run)",
        "chart": "Convergence: residual (log scale) against iteration", "hover": "Element",
        "hover_none": "Move the mouse over the scene to read an element's radiosity.",
        "help": "Drag to orbit, wheel to zoom.", "of": "of", "surface": "surface",
        "tone": "Colours: what radiosity render shows (exposure %E, Reinhard tone map, gamma 2.2)."},
 "cs": {"title": "Radiozita", "iteration": "Iterace", "play": "Přehrát", "pause": "Pozastavit",
        "method": "Metoda", "mesher": "dělení na elementy", "form_factors": "konfigurační faktory", "solver": "řešič",
        "display": "zobrazení", "elements": "elementů", "times": "Časy", "time_mesh": "síť",
        "time_form_factors": "konfigurační faktory", "time_solve": "řešení", "time_total": "celkem (celý běh)",
        "chart": "Konvergence: reziduum (logaritmicky) podle iterace", "hover": "Element",
        "hover_none": "Najeďte myší na scénu a uvidíte radiozitu elementu.",
        "help": "Tažením myši scénou otáčíte, kolečkem přibližujete.", "of": "z", "surface": "plocha",
        "tone": "Barvy: co ukazuje radiosity render (expozice %E, Reinhardovo mapování tónů, gama 2,2)."}
})JSON";

const char* kPage = R"PAGE(<!DOCTYPE html>
<html lang="@LANG@">
<head>
<meta charset="utf-8">
<title>@TITLE@</title>
<style>
  html, body { margin: 0; height: 100%; font: 14px/1.35 "DejaVu Sans", Arial, sans-serif; background: #1d1f24; color: #e6e6e6; }
  #layout { display: flex; height: 100%; }
  #view { flex: 1; position: relative; min-width: 0; }
  #panes { display: flex; width: 100%; height: 100%; gap: 4px; }
  .pane { flex: 1; position: relative; min-width: 0; }
  .pane canvas { display: block; width: 100%; height: 100%; }
  .caption { position: absolute; left: 8px; top: 6px; max-width: 85%; overflow: hidden; white-space: nowrap; text-overflow: ellipsis;
             background: rgba(0, 0, 0, 0.6); padding: 2px 8px; border-left: 4px solid; font-size: 13px; }
  #help { position: absolute; left: 8px; bottom: 6px; color: #ccc; font-size: 12px; background: rgba(0, 0, 0, 0.6); padding: 2px 6px; border-radius: 3px; }
  #side { width: 360px; padding: 10px 12px; box-sizing: border-box; overflow-y: auto; overflow-x: hidden; background: #272a31; }
  h1 { font-size: 17px; margin: 0 0 8px; }
  h2 { font-size: 14px; margin: 12px 0 4px; color: #cfd6e6; }
  #controls { display: flex; align-items: center; gap: 8px; }
  #slider { flex: 1; }
  button { background: #3b4252; color: #eee; border: 1px solid #59627a; border-radius: 3px; padding: 3px 10px; cursor: pointer; }
  table { border-collapse: collapse; font-size: 13px; }
  td { padding: 1px 6px 1px 0; vertical-align: top; }
  td:first-child { color: #aab; }
  #hover { min-height: 3.2em; font-size: 13px; }
  #chart { width: 100%; height: auto; background: #fff; border-radius: 2px; }
  .small { font-size: 12px; color: #aab; }
  code { font-size: 12px; word-break: break-all; }
</style>
</head>
<body data-ready="0">
<div id="layout">
  <div id="view"><div id="panes"></div><div id="help"></div></div>
  <div id="side">
    <h1 id="title"></h1>
    <div id="controls"><button id="play"></button><input id="slider" type="range" min="0" value="0" step="1"></div>
    <div id="iteration"></div>
    <h2 id="chart-title"></h2>
    <canvas id="chart" width="632" height="380"></canvas>
    <h2 id="hover-title"></h2>
    <div id="hover"></div>
    <h2 id="method-title"></h2>
    <table id="method"></table>
    <h2 id="times-title"></h2>
    <table id="times"></table>
    <p class="small" id="tone"></p>
  </div>
</div>
<script>@THREE@</script>
<script id="radiosity-data" type="application/json">@DATA@</script>
<script>
(function () {
  'use strict';
  const start = performance.now();
  const data = JSON.parse(document.getElementById('radiosity-data').textContent);
  const text = data.strings;
  const $ = (id) => document.getElementById(id);
  function bytes(b64) {
    const s = atob(b64), out = new Uint8Array(s.length);
    for (let i = 0; i < s.length; ++i) out[i] = s.charCodeAt(i);
    return out.buffer;
  }
  const fmt = (v) => (Math.abs(v) >= 1e4 || (Math.abs(v) < 1e-2 && v !== 0)) ? v.toExponential(3) : v.toPrecision(4);
  function escape(s) { return s.replace(/[&<>"]/g, (c) => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;' })[c]); }
  const colours = ['#1f5fbf', '#d07a10'];

  // The timeline: every side's frame iterations; a side shows its last frame at or before the
  // slider's iteration (its first before that).
  const timeline = [...new Set(data.sides.flatMap((d) => d.frames.map((f) => f.iteration)))].sort((a, b) => a - b);

  // The orbit, shared by the sides (linked cameras): around the first side's camera's
  // look-at point, drag to turn, wheel to zoom.
  const cam = data.sides[0].camera;
  const target = new THREE.Vector3().fromArray(cam.look_at);
  const up = new THREE.Vector3().fromArray(cam.up).normalize();
  const toYUp = new THREE.Quaternion().setFromUnitVectors(up, new THREE.Vector3(0, 1, 0));
  const spherical = new THREE.Spherical().setFromVector3(new THREE.Vector3().fromArray(cam.position).sub(target).applyQuaternion(toYUp));

  // One side: its pane (renderer, camera, one mesh per surface) and its data.
  function makeSide(d, index) {
    const pane = document.createElement('div');
    pane.className = 'pane';
    $('panes').appendChild(pane);
    const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    renderer.setPixelRatio(window.devicePixelRatio || 1);
    pane.appendChild(renderer.domElement);
    if (data.sides.length > 1) {
      const caption = document.createElement('div');
      caption.className = 'caption';
      caption.style.borderColor = colours[index];
      caption.textContent = d.label;
      pane.appendChild(caption);
    }
    const scene = new THREE.Scene();
    scene.background = new THREE.Color(0x101114);
    const camera = new THREE.PerspectiveCamera(d.camera.fov, 1, d.camera.near, d.camera.far);
    const material = new THREE.MeshBasicMaterial({ vertexColors: true, side: THREE.FrontSide });
    const meshes = d.surfaces.map((s) => {
      const geometry = new THREE.BufferGeometry();
      geometry.setAttribute('position', new THREE.BufferAttribute(new Float32Array(bytes(s.positions)), 3));
      geometry.setIndex(new THREE.BufferAttribute(new Uint32Array(bytes(s.indices)), 1));
      const frameColours = s.colours.map((c) => new Uint16Array(bytes(c)));
      const colour = new THREE.BufferAttribute(new Float32Array(frameColours[0].length / 4 * 3), 3);
      geometry.setAttribute('color', colour);
      const mesh = new THREE.Mesh(geometry, material);
      mesh.userData = { colours: frameColours, colour: colour, elements: new Uint32Array(bytes(s.triangle_element)) };
      scene.add(mesh);
      return mesh;
    });
    return { d, index, pane, renderer, scene, camera, meshes, shown: -1,
             radiosity: d.frames.map((f) => new Float32Array(bytes(f.radiosity))),
             elementSurface: new Uint32Array(bytes(d.element_surface)),
             conv: d.convergence.filter((c) => c[1] > 0) };
  }
  const sides = data.sides.map(makeSide);

  function placeCameras() {
    const o = new THREE.Vector3().setFromSpherical(spherical).applyQuaternion(toYUp.clone().invert());
    for (const s of sides) {
      s.camera.position.copy(target).add(o);
      s.camera.up.copy(up);
      s.camera.lookAt(target);
      s.camera.updateMatrixWorld();
    }
  }
  let dragging = null;
  for (const s of sides) {
    const canvas = s.renderer.domElement;
    canvas.addEventListener('pointerdown', (e) => { dragging = { x: e.clientX, y: e.clientY }; canvas.setPointerCapture(e.pointerId); });
    canvas.addEventListener('pointerup', (e) => { dragging = null; canvas.releasePointerCapture(e.pointerId); });
    canvas.addEventListener('pointermove', (e) => {
      if (dragging) {
        spherical.theta -= 0.008 * (e.clientX - dragging.x);
        spherical.phi = Math.min(Math.PI - 0.05, Math.max(0.05, spherical.phi - 0.008 * (e.clientY - dragging.y)));
        dragging = { x: e.clientX, y: e.clientY };
        requestDraw();
      }
      hover(s, e);
    });
    canvas.addEventListener('wheel', (e) => {
      e.preventDefault();
      spherical.radius *= Math.pow(1.1, Math.sign(e.deltaY));
      requestDraw();
    }, { passive: false });
  }

  // The element under the mouse, with its B in the shown frame.
  const raycaster = new THREE.Raycaster();
  function hover(s, e) {
    const r = s.renderer.domElement.getBoundingClientRect();
    const p = new THREE.Vector2(((e.clientX - r.left) / r.width) * 2 - 1, -((e.clientY - r.top) / r.height) * 2 + 1);
    raycaster.setFromCamera(p, s.camera);
    const hit = raycaster.intersectObjects(s.meshes, false)[0];
    if (!hit) { $('hover').textContent = text.hover_none; return; }
    const element = hit.object.userData.elements[hit.faceIndex];
    const b = s.radiosity[s.shown].subarray(3 * element, 3 * element + 3);
    $('hover').innerHTML = (sides.length > 1 ? escape(s.d.label) + ': ' : '') + text.hover + ' ' + element + ' (' + text.surface +
      ' <b>' + escape(s.d.surface_names[s.elementSurface[element]]) + '</b>)<br>B = (' + fmt(b[0]) + ', ' + fmt(b[1]) + ', ' +
      fmt(b[2]) + ') W/m&sup2;';
  }

  // The convergence chart (each side's curve), with a marker at the shown iteration.
  const chart = $('chart'), g = chart.getContext('2d');
  function drawChart(iteration) {
    const W = chart.width, H = chart.height, L = 70, R = 14, T = 14, B = 44;
    g.fillStyle = '#fff'; g.fillRect(0, 0, W, H);
    const all = sides.flatMap((s) => s.conv);
    if (!all.length) return;
    const maxIt = Math.max(1, ...all.map((c) => c[0]));
    // Many iterations (a shooting solver's shots): a log axis of iteration + 1, so that the
    // early snapshots (1, 2, 4, ...) are apart.
    const logX = maxIt > 100, sx = (it) => (logX ? Math.log10(it + 1) / Math.log10(maxIt + 1) : it / maxIt);
    let lo = Infinity, hi = -Infinity;
    for (const c of all) { lo = Math.min(lo, Math.log10(c[1])); hi = Math.max(hi, Math.log10(c[1])); }
    lo = Math.floor(lo); hi = Math.ceil(hi); if (hi === lo) hi = lo + 1;
    const x = (it) => L + (W - L - R) * sx(it), y = (v) => T + (H - T - B) * (hi - Math.log10(v)) / (hi - lo);
    g.strokeStyle = '#ccc'; g.lineWidth = 1; g.fillStyle = '#333'; g.font = '20px DejaVu Sans, Arial, sans-serif';
    for (let e = lo; e <= hi; ++e) {
      g.beginPath(); g.moveTo(L, y(Math.pow(10, e))); g.lineTo(W - R, y(Math.pow(10, e))); g.stroke();
      g.fillText('1e' + e, 8, y(Math.pow(10, e)) + 7);
    }
    g.fillText('0', L - 6, H - 14); g.fillText(String(maxIt), W - R - 12 * String(maxIt).length, H - 14);
    if (logX) for (const t of [10, 100, 1000, 10000, 100000]) if (t < maxIt / 2) g.fillText(String(t), x(t) - 6 * String(t).length, H - 14);
    g.strokeStyle = '#d03030'; g.lineWidth = 2; g.beginPath(); g.moveTo(x(iteration), T); g.lineTo(x(iteration), H - B); g.stroke();
    for (const s of sides) {
      g.strokeStyle = colours[s.index]; g.lineWidth = 3; g.beginPath();
      s.conv.forEach((c, i) => (i ? g.lineTo(x(c[0]), y(c[1])) : g.moveTo(x(c[0]), y(c[1]))));
      g.stroke();
      const at = s.conv.find((c) => c[0] >= s.d.frames[s.shown].iteration);
      if (at) { g.fillStyle = '#d03030'; g.beginPath(); g.arc(x(at[0]), y(at[1]), 7, 0, 2 * Math.PI); g.fill(); }
    }
  }

  // The slider (linked: one for every side), play/pause.
  let position = 0, playing = null;
  const slider = $('slider');
  slider.max = String(timeline.length - 1);
  function show(k) {
    position = k;
    const iteration = timeline[k];
    const parts = [];
    for (const s of sides) {
      let f = 0;
      s.d.frames.forEach((frame, i) => { if (frame.iteration <= iteration) f = i; });
      if (f !== s.shown) {
        s.shown = f;
        for (const mesh of s.meshes) {
          const src = mesh.userData.colours[f], dst = mesh.userData.colour.array;
          for (let v = 0, n = src.length / 4; v < n; ++v) {
            dst[3 * v] = src[4 * v] / 65535; dst[3 * v + 1] = src[4 * v + 1] / 65535; dst[3 * v + 2] = src[4 * v + 2] / 65535;
          }
          mesh.userData.colour.needsUpdate = true;
        }
      }
      parts.push((sides.length > 1 ? s.d.label.split(':')[0] + ': ' : '') + text.iteration + ' ' + s.d.frames[f].iteration + ' (' + (f + 1) + ' ' +
                 text.of + ' ' + s.d.frames.length + ')');
    }
    $('iteration').innerHTML = parts.map(escape).join('<br>');
    document.body.dataset.iteration = String(iteration);
    drawChart(iteration);
    requestDraw();
  }
  slider.addEventListener('input', () => show(Number(slider.value)));
  function setPlaying(on) {
    if (playing) { clearInterval(playing); playing = null; }
    if (on) {
      if (position === timeline.length - 1) { slider.value = '0'; slider.dispatchEvent(new Event('input')); }
      playing = setInterval(() => {
        if (position >= timeline.length - 1) { setPlaying(false); return; }
        slider.value = String(position + 1); slider.dispatchEvent(new Event('input'));
      }, 600);
    }
    $('play').textContent = playing ? text.pause : text.play;
  }
  $('play').addEventListener('click', () => setPlaying(!playing));

  // Text.
  document.title = text.title + ': ' + data.sides[0].scene;
  $('title').textContent = text.title + ': ' + data.sides[0].scene;
  $('help').textContent = text.help;
  $('chart-title').textContent = text.chart;
  $('hover-title').textContent = text.hover;
  $('hover').textContent = text.hover_none;
  $('method-title').textContent = text.method;
  $('times-title').textContent = text.times;
  $('tone').textContent = text.tone.replace('%E', sides.map((s) => fmt(s.d.exposure)).join(' / '));
  const row = (table, k, v) => { const tr = table.insertRow(); tr.insertCell().innerHTML = k; tr.insertCell().innerHTML = v; };
  for (const s of sides) {
    const d = s.d;
    const mark = sides.length > 1 ? '<b style="color:' + colours[s.index] + '">' + escape(d.label.split(':')[0]) + '</b>' : '';
    if (mark) { row($('method'), mark, ''); row($('times'), mark, ''); }
    row($('method'), text.mesher, '<code>' + escape(d.kernels.mesher) + '</code>');
    row($('method'), text.form_factors, '<code>' + escape(d.kernels.form_factors) + '</code>');
    row($('method'), text.solver, '<code>' + escape(d.kernels.solver) + '</code>');
    row($('method'), text.display, '<code>' + escape(d.display) + '</code>');
    row($('method'), text.elements, String(d.elements));
    for (const [k, label] of [['mesh', text.time_mesh], ['form_factors', text.time_form_factors], ['solve', text.time_solve], ['total_wall', text.time_total]])
      if (d.times[k] !== undefined) row($('times'), escape(label), fmt(d.times[k]) + ' s');
  }

  // Drawing: on demand; the first drawn frame's time goes on <body>.
  let pending = false;
  function requestDraw() { if (!pending) { pending = true; requestAnimationFrame(draw); } }
  function resize() {
    for (const s of sides) {
      const w = s.pane.clientWidth, h = s.pane.clientHeight;
      s.renderer.setSize(w, h, false);
      s.camera.aspect = w / Math.max(1, h);
      s.camera.updateProjectionMatrix();
    }
  }
  function draw() {
    pending = false;
    placeCameras();
    for (const s of sides) s.renderer.render(s.scene, s.camera);
    if (document.body.dataset.ready !== '1') {
      document.body.dataset.firstFrameMs = String(Math.round(performance.now() - start));
      document.body.dataset.ready = '1';
    }
  }
  window.addEventListener('resize', () => { resize(); requestDraw(); });
  // #iteration=K or #iteration=last moves the slider there, as a user would; #pick=X,Y
  // (fractions of the first pane's width and height) puts the mouse there.
  function fromHash() {
    const m = /iteration=(\w+)/.exec(location.hash);
    if (m) {
      const k = m[1] === 'last' ? timeline.length - 1 : timeline.indexOf(Number(m[1]));
      if (k >= 0) { slider.value = String(k); slider.dispatchEvent(new Event('input')); }
    }
    const p = /pick=([\d.]+),([\d.]+)/.exec(location.hash);
    if (p) {
      const r = sides[0].renderer.domElement.getBoundingClientRect();
      placeCameras();
      hover(sides[0], { clientX: r.left + Number(p[1]) * r.width, clientY: r.top + Number(p[2]) * r.height });
    }
  }
  window.addEventListener('hashchange', fromHash);
  // #benchmark=N: N frames orbiting a full turn, each drawn and finished (a pixel read back),
  // timed with the wall clock; the frame rate goes on <body> as data-fps.
  function benchmark(frames) {
    const gl = sides[0].renderer.getContext(), pixel = new Uint8Array(4);
    const theta = spherical.theta, t0 = Date.now();
    for (let k = 0; k < frames; ++k) {
      spherical.theta = theta + 2 * Math.PI * k / frames;
      placeCameras();
      for (const s of sides) s.renderer.render(s.scene, s.camera);
      gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, pixel);
    }
    spherical.theta = theta;
    document.body.dataset.fps = String(Math.round(10 * frames / Math.max(1e-3, (Date.now() - t0) / 1000)) / 10);
  }
  setPlaying(false);
  slider.value = String(timeline.length - 1);
  show(timeline.length - 1);
  fromHash();
  const bench = /benchmark=(\d+)/.exec(location.hash);
  if (bench) benchmark(Number(bench[1]));
})();
</script>
</body>
</html>
)PAGE";

void replaceAll(std::string& text, const std::string& what, const std::string& with) {
    for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + with.size())) text.replace(at, what.size(), with);
}

}  // namespace

fs::path threeJsFile() {
    const fs::path file = fs::path(RAD_WEB_DIR) / "node_modules" / "three" / "build" / "three.cjs";
    if (!fs::exists(file))
        throw UserError(file.string() + ": not found (three.js for the page: run `npm ci` in " + std::string(RAD_WEB_DIR) +
                        "; .ci/install-deps does)");
    return file;
}

namespace {

// One side's data for the page's script.
nlohmann::json sideData(const PageSide& side) {
    const SolveFolder& solved = *side.solved;
    const Baked& baked = *side.baked;
    const std::vector<BakeFrame>& frames = *side.frames;
    nlohmann::json data;
    data["label"] = side.label;
    data["scene"] = solved.scene->name;
    data["elements"] = solved.mesh.size();
    data["exposure"] = baked.exposure;
    const nlohmann::json& run = solved.run;
    for (const char* stage : {"mesher", "form_factors", "solver"})
        data["kernels"][stage] = run.contains("kernels") && run["kernels"].contains(stage) ? run["kernels"][stage].value("spec", "") : "";
    data["display"] = baked.display;
    data["times"] = run.value("times_s", nlohmann::json::object());
    data["camera"] = {{"position", {baked.camera.position.x, baked.camera.position.y, baked.camera.position.z}},
                      {"look_at", {baked.camera.look_at.x, baked.camera.look_at.y, baked.camera.look_at.z}},
                      {"up", {baked.camera.up.x, baked.camera.up.y, baked.camera.up.z}},
                      {"fov", baked.camera.vertical_fov_degrees},
                      {"near", baked.near},
                      {"far", baked.far}};
    data["surfaces"] = nlohmann::json::array();
    for (const BakedSurface& s : baked.surfaces) {
        nlohmann::json surface = {{"name", s.name},
                                  {"positions", base64(s.positions)},
                                  {"indices", base64(s.indices)},
                                  {"triangle_element", base64(s.triangle_element)}};
        for (const auto& c : s.colours) surface["colours"].push_back(base64(c));
        data["surfaces"].push_back(surface);
    }
    std::vector<std::uint32_t> element_surface;
    for (const Element& e : solved.mesh.elements) element_surface.push_back(std::uint32_t(e.surface));
    data["element_surface"] = base64(element_surface);
    for (const Surface& s : solved.mesh.surfaces) data["surface_names"].push_back(s.name);
    for (const BakeFrame& f : frames) {
        std::vector<float> b;
        b.reserve(3 * f.radiosity.size());
        for (const Rgb& v : f.radiosity) b.insert(b.end(), {float(v.r), float(v.g), float(v.b)});
        data["frames"].push_back({{"name", f.name}, {"iteration", f.iteration}, {"radiosity", base64(b)}});
    }
    data["convergence"] = nlohmann::json::array();
    for (const auto& row : readCsvRows(solved.folder / "convergence.csv")) {
        const auto it = row.find("iteration"), r = row.find("residual");
        if (it == row.end() || r == row.end() || r->second.empty()) continue;
        data["convergence"].push_back({std::stol(it->second), std::stod(r->second)});
    }
    return data;
}

}  // namespace

void writeWebPage(const fs::path& file, const SolveFolder& solved, const Baked& baked, const std::vector<BakeFrame>& frames,
                  const std::string& lang) {
    writeWebPage(file, {PageSide{&solved, &baked, &frames, "A"}}, lang);
}

void writeWebPage(const fs::path& file, const std::vector<PageSide>& sides, const std::string& lang) {
    const nlohmann::json strings = nlohmann::json::parse(kStrings);
    if (!strings.contains(lang)) throw UserError("--lang: '" + lang + "' is not a language of the page (en, cs)");
    if (sides.empty()) throw UserError(file.string() + ": a page of nothing");
    const std::string three = readWholeFile(threeJsFile());
    nlohmann::json data;
    data["strings"] = strings[lang];
    for (const PageSide& side : sides) data["sides"].push_back(sideData(side));
    const SolveFolder& solved = *sides.front().solved;

    std::string page = kPage;
    replaceAll(page, "@LANG@", lang);
    replaceAll(page, "@TITLE@", strings[lang]["title"].get<std::string>() + ": " + solved.scene->name);
    // The data and three.js last (the placeholders' text cannot occur in them by then).
    const std::size_t at_data = page.find("@DATA@");
    page.replace(at_data, 6, scriptSafe(data.dump()));
    const std::size_t at_three = page.find("@THREE@");
    page.replace(at_three, 7,
                 "(function () { var module = { exports: {} }; var exports = module.exports;\n" + scriptSafe(three) +
                     "\nwindow.THREE = module.exports; })();");

    const fs::path temporary = file.string() + ".partial-" + std::to_string(::getpid());
    {
        std::ofstream out = openForWriting(temporary);
        out << page;
        out.close();
        if (!out) {
            fs::remove(temporary);
            throw UserError(file.string() + ": cannot be written");
        }
    }
    std::error_code error;
    fs::rename(temporary, file, error);
    if (error) {
        fs::remove(temporary);
        throw UserError(file.string() + ": cannot be written (" + error.message() + ")");
    }
}

}  // namespace rad::cli
