//! Fig. 10 moving: a self-contained HTML animation of the whole run (inline SVG drawn by inline
//! JavaScript from embedded JSON; no network, no other file), with a play button, a speed
//! choice and a time slider. The page honours a URL fragment `#t=SECONDS`, `#t=last` or
//! `#frame=K`, so a browser (or a test) can open it at a chosen instant.

use std::path::Path;

use ambidex::record::TimeSeries;
use serde_json::{json, Value};

use crate::configuration::{FORCE_SCALE_MM_PER_N, NORMAL_LENGTH_MM};
use crate::geometry::{scene_frames, SceneFrames, SceneGeometry};
use crate::html::escape;
use crate::style::{css, finger_color};
use crate::ReportError;

/// The animation's frame rate (frames per second of simulated time).
pub const ANIMATION_FPS: f64 = 100.0;

/// Rounds to 0.01 (mm).
fn r2(v: f64) -> f64 {
    (v * 100.0).round() / 100.0
}

/// To SVG user units: millimetres, y down.
fn svg_xy(p: [f64; 2]) -> [f64; 2] {
    [r2(p[0] * 1e3), r2(-p[1] * 1e3)]
}

/// The drawings as the JSON the page's script reads (SVG units: mm, y down).
pub fn animation_json(frames: &SceneFrames) -> Value {
    let b = frames.bounds();
    let margin = 15.0;
    let view = [
        r2(b[0] * 1e3 - margin),
        r2(-b[3] * 1e3 - margin),
        r2((b[2] - b[0]) * 1e3 + 2.0 * margin),
        r2((b[3] - b[1]) * 1e3 + 2.0 * margin),
    ];
    let snaps: Vec<Value> = frames
        .snapshots
        .iter()
        .map(|s| {
            let p: Vec<f64> = s.points.iter().flat_map(|p| svg_xy(*p)).collect();
            let o: Vec<f64> = s.object.iter().flat_map(|p| svg_xy(*p)).collect();
            let c: Vec<Value> = s
                .contacts
                .iter()
                .map(|c| {
                    let tip = svg_xy(c.tip);
                    let k = svg_xy(c.contact);
                    json!([
                        tip[0],
                        tip[1],
                        k[0],
                        k[1],
                        (c.normal[0] * 1e4).round() / 1e4,
                        (-c.normal[1] * 1e4).round() / 1e4,
                        u8::from(c.touching),
                        c.force.map(|f| (f * 1e4).round() / 1e4)
                    ])
                })
                .collect();
            json!({"p": p, "o": o, "c": c})
        })
        .collect();
    let colors: Vec<String> = (1..=frames.topology.fingers.len())
        .map(|i| css(finger_color(i)))
        .collect();
    json!({
        "t": frames.snapshots.iter().map(|s| (s.t * 1e6).round() / 1e6).collect::<Vec<_>>(),
        "links": frames.topology.links,
        "joints": frames.topology.joints,
        "bases": frames.topology.bases,
        "fingers": frames.topology.fingers,
        "colors": colors,
        "view": view,
        "forceScale": FORCE_SCALE_MM_PER_N,
        "normalLength": NORMAL_LENGTH_MM,
        "qSource": frames.q_source,
        "frames": snaps,
    })
}

const SCRIPT: &str = r##"
(function () {
  "use strict";
  var root = document.getElementById(ROOT_ID);
  var D = JSON.parse(root.querySelector("script.anim-data").textContent);
  var NS = "http://www.w3.org/2000/svg";
  var svg = root.querySelector("svg.anim-scene");
  var slider = root.querySelector("input.anim-slider");
  var button = root.querySelector("button.anim-play");
  var speed = root.querySelector("select.anim-speed");
  var label = root.querySelector("span.anim-time");
  var forces = root.querySelector("span.anim-forces");
  var N = D.t.length;
  svg.setAttribute("viewBox", D.view.join(" "));
  function el(tag, attrs, parent) {
    var e = document.createElementNS(NS, tag);
    for (var k in attrs) { e.setAttribute(k, attrs[k]); }
    (parent || svg).appendChild(e);
    return e;
  }
  var defs = el("defs", {});
  function marker(id, color, size) {
    var m = el("marker", {id: id, viewBox: "0 0 10 10", refX: "9", refY: "5",
      markerWidth: size, markerHeight: size, orient: "auto-start-reverse"}, defs);
    el("path", {d: "M0,0 L10,5 L0,10 z", fill: color}, m);
  }
  var uid = ROOT_ID.replace(/[^A-Za-z0-9_-]/g, "_");
  marker(uid + "-n", "#6e6e6e", 5);
  D.colors.forEach(function (c, i) { marker(uid + "-f" + i, c, 2.5); });
  var object = el("polygon", {fill: "#e2c496", stroke: "#966e3c", "stroke-width": 1});
  var trails = D.fingers.map(function (_, i) {
    return el("polyline", {fill: "none", stroke: D.colors[i], "stroke-opacity": 0.35,
      "stroke-width": 2.5, "stroke-linejoin": "round"});
  });
  var links = D.links.map(function () {
    return el("line", {stroke: "#5a5a5a", "stroke-width": 4, "stroke-linecap": "round"});
  });
  var bases = D.bases.map(function () { return el("rect", {width: 10, height: 10, fill: "#3c3c3c"}); });
  var pads = D.fingers.map(function (_, i) {
    return el("line", {stroke: D.colors[i], "stroke-width": 3.5, "stroke-linecap": "round"});
  });
  var normals = D.fingers.map(function () {
    return el("line", {stroke: "#6e6e6e", "stroke-width": 0.8, "marker-end": "url(#" + uid + "-n)"});
  });
  var arrows = D.fingers.map(function (_, i) {
    return el("line", {stroke: D.colors[i], "stroke-width": 1.6, "marker-end": "url(#" + uid + "-f" + i + ")"});
  });
  var joints = D.joints.map(function () {
    return el("circle", {r: 3, fill: "#ffffff", stroke: "#000000", "stroke-width": 0.8});
  });
  var tips = D.fingers.map(function (_, i) { return el("circle", {r: 2.2, fill: D.colors[i]}); });
  var names = D.fingers.map(function (_, i) {
    var t = el("text", {"font-size": 8, fill: D.colors[i], "font-family": "sans-serif"});
    t.textContent = String(i + 1);
    return t;
  });
  function set(e, a) { for (var k in a) { e.setAttribute(k, a[k]); } }
  function show(e, on) { e.setAttribute("visibility", on ? "visible" : "hidden"); }
  var current = 0;
  function draw(k) {
    k = Math.max(0, Math.min(N - 1, k | 0));
    current = k;
    var F = D.frames[k], P = F.p;
    var pts = [];
    for (var i = 0; i < F.o.length; i += 2) { pts.push(F.o[i] + "," + F.o[i + 1]); }
    object.setAttribute("points", pts.join(" "));
    D.links.forEach(function (l, i) {
      set(links[i], {x1: P[2 * l[0]], y1: P[2 * l[0] + 1], x2: P[2 * l[1]], y2: P[2 * l[1] + 1]});
    });
    D.bases.forEach(function (j, i) { set(bases[i], {x: P[2 * j] - 5, y: P[2 * j + 1] - 5}); });
    D.joints.forEach(function (j, i) { set(joints[i], {cx: P[2 * j], cy: P[2 * j + 1]}); });
    var text = [];
    F.c.forEach(function (c, i) {
      var touching = c[6] === 1;
      set(pads[i], {x1: c[0], y1: c[1], x2: c[2], y2: c[3], "stroke-opacity": touching ? 1 : 0.3});
      set(normals[i], {x1: c[2], y1: c[3], x2: c[2] + D.normalLength * c[4], y2: c[3] + D.normalLength * c[5]});
      show(normals[i], touching);
      var f = c[7];
      if (f !== null && touching) {
        var len = Math.abs(f) * D.forceScale;
        set(arrows[i], {x1: c[2], y1: c[3], x2: c[2] - len * c[4], y2: c[3] - len * c[5]});
        show(arrows[i], len > 0.2);
        text.push("f" + (i + 1) + " = " + f.toFixed(3) + " N");
      } else {
        show(arrows[i], false);
      }
      set(tips[i], {cx: c[0], cy: c[1]});
      set(names[i], {x: c[0] + 3, y: c[1] - 4});
      var path = [];
      for (var m = 0; m <= k; m++) {
        var cm = D.frames[m].c[i];
        if (cm[6] === 1) { path.push(cm[2] + "," + cm[3]); }
      }
      trails[i].setAttribute("points", path.join(" "));
    });
    slider.value = k;
    label.textContent = "t = " + D.t[k].toFixed(3) + " s (frame " + (k + 1) + "/" + N + ")";
    forces.textContent = text.join("  \u00B7  ");
    root.setAttribute("data-frame", String(k));
  }
  function frameAt(t) {
    var lo = 0, hi = N - 1;
    while (lo < hi) { var mid = (lo + hi) >> 1; if (D.t[mid] < t) { lo = mid + 1; } else { hi = mid; } }
    if (lo > 0 && Math.abs(D.t[lo - 1] - t) < Math.abs(D.t[lo] - t)) { lo -= 1; }
    return lo;
  }
  var playing = false, t0 = 0, wall0 = 0;
  function tick(now) {
    if (!playing) { return; }
    var t = t0 + (now - wall0) / 1000 * parseFloat(speed.value);
    var k = frameAt(t);
    draw(k);
    if (k >= N - 1) { stop(); return; }
    window.requestAnimationFrame(tick);
  }
  function start() {
    if (current >= N - 1) { draw(0); }
    playing = true; t0 = D.t[current]; wall0 = performance.now();
    button.textContent = "\u275A\u275A Pause";
    window.requestAnimationFrame(tick);
  }
  function stop() { playing = false; button.textContent = "\u25B6 Play"; }
  button.addEventListener("click", function () { if (playing) { stop(); } else { start(); } });
  speed.addEventListener("change", function () { if (playing) { t0 = D.t[current]; wall0 = performance.now(); } });
  slider.max = String(N - 1);
  slider.addEventListener("input", function () { stop(); draw(parseInt(slider.value, 10)); });
  function fromHash() {
    var h = window.location.hash;
    var m = /frame=(\d+)/.exec(h);
    if (m) { draw(parseInt(m[1], 10)); return; }
    m = /t=([^&]+)/.exec(h);
    if (m) {
      if (m[1] === "last" || m[1] === "end") { draw(N - 1); return; }
      var t = parseFloat(m[1]);
      if (isFinite(t)) { draw(frameAt(t)); return; }
    }
    draw(current);
  }
  window.addEventListener("hashchange", function () { stop(); fromHash(); });
  fromHash();
  console.log("ambidex animation ready: " + N + " frames, " + D.qSource + " joints");
})();
"##;

const CSS: &str = r#"
.ambidex-anim { font-family: sans-serif; max-width: 1100px; }
.ambidex-anim .anim-controls { display: flex; gap: 12px; align-items: center; flex-wrap: wrap; margin: 6px 0; }
.ambidex-anim .anim-slider { flex: 1 1 320px; }
.ambidex-anim svg.anim-scene { width: 100%; height: auto; background: #fcfcfc; border: 1px solid #ddd; }
.ambidex-anim .anim-legend span { margin-right: 14px; }
.ambidex-anim .anim-forces { font-family: monospace; color: #333; }
"#;

/// The animation as an HTML fragment (a `<div id="{id}">` with its controls, its SVG, its
/// data and its script), to inline in a page; `id` must be unique in the page.
pub fn animation_fragment(frames: &SceneFrames, id: &str) -> String {
    let data = animation_json(frames).to_string().replace('<', "\\u003c");
    let id_json = serde_json::to_string(id).unwrap_or_else(|_| "\"anim\"".into());
    let legend: String = frames
        .topology
        .fingers
        .iter()
        .enumerate()
        .map(|(i, name)| {
            format!(
                "<span style=\"color:{}\">&#9632; {} ({})</span>",
                css(finger_color(i + 1)),
                i + 1,
                escape(name)
            )
        })
        .collect();
    let source = if frames.q_source == "q_sim" {
        "simulated joints (q_sim_*)"
    } else {
        "planned joints (q_*)"
    };
    let has_forces = frames
        .snapshots
        .iter()
        .any(|s| s.contacts.iter().any(|c| c.force.is_some()));
    format!(
        r#"<div class="ambidex-anim" id="{id}">
<style>{CSS}</style>
<div class="anim-controls">
<button type="button" class="anim-play">&#9654; Play</button>
<label>speed <select class="anim-speed"><option value="0.1">0.1×</option><option value="0.25">0.25×</option><option value="0.5">0.5×</option><option value="1" selected>1×</option></select></label>
<input type="range" class="anim-slider" min="0" max="0" value="0" step="1" aria-label="time">
<span class="anim-time"></span>
</div>
<svg class="anim-scene" xmlns="http://www.w3.org/2000/svg" preserveAspectRatio="xMidYMid meet"></svg>
<div class="anim-legend">{legend}<span style="color:#c8a068">&#9632; object</span><span>grey arrows: contact normals</span>{forces}<span>{source}, x-y plane, mm</span></div>
<div><span class="anim-forces"></span></div>
<script type="application/json" class="anim-data">{data}</script>
<script>{script}</script>
</div>"#,
        id = escape(id),
        forces = if has_forces {
            format!("<span>coloured arrows: measured normal forces ({FORCE_SCALE_MM_PER_N} mm/N)</span>")
        } else {
            String::new()
        },
        script = SCRIPT.replace("ROOT_ID", &id_json),
    )
}

/// A standalone HTML page holding only the animation.
pub fn animation_page(frames: &SceneFrames, title: &str) -> String {
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{t}</title>\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\"></head>\
         <body style=\"font-family:sans-serif;margin:16px\"><h1 style=\"font-size:20px\">{t}</h1>\n{body}\n</body></html>\n",
        t = escape(title),
        body = animation_fragment(frames, "fig10-animation"),
    )
}

/// Computes the drawings of the run at [`ANIMATION_FPS`] and writes the standalone animation
/// page to `out_path`; returns the drawings (for Fig. 10's still images and the report).
pub fn write_animation(
    geometry: &SceneGeometry,
    series: &TimeSeries,
    out_path: &Path,
) -> Result<SceneFrames, ReportError> {
    let frames = scene_frames(geometry, series, ANIMATION_FPS)?;
    if let Some(dir) = out_path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| ReportError::io(dir, e))?;
    }
    let page = animation_page(&frames, "Fig. 10: the whole run (animation)");
    std::fs::write(out_path, page).map_err(|e| ReportError::io(out_path, e))?;
    Ok(frames)
}
