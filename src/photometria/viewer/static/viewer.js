// photometria view: a thin client. Every pixel on the canvas comes from photometria's own renderer
// over the WebSocket; this page only draws controls, forwards input and puts frames on screen.
"use strict";

(function () {
  const token = new URLSearchParams(location.search).get("token") || "";
  const $ = (id) => document.getElementById(id);
  const canvas = $("view");
  const ctx = canvas.getContext("2d");
  const LOG_RANGE = 1000;   // a log slider spans three decades below its top, and reaches 0 at its left end
  const STEPS = 1000;       // slider positions

  const state = {
    ws: null, seq: 0, inputTimes: new Map(), compare: null, view: { mode: "image" }, divider: 0.5,
    sides: {}, dirty: false, controls: new Map(), dragging: null, width: 640, height: 480, pick: null,
    legend: null, statsShown: -1e9,
  };
  // What tests and the bench read: frames drawn, and per frame the delay from the input it shows.
  const stats = { frames: 0, drawn: 0, latencies: [], lastSeq: 0, lastFrame: null, times: [], headers: [] };
  window.photometriaViewer = { stats, state, send };

  // ---- the connection ---------------------------------------------------------------------
  function connect() {
    const ws = new WebSocket(`ws://${location.host}/ws?token=${encodeURIComponent(token)}`);
    ws.binaryType = "arraybuffer";
    ws.onmessage = (ev) => (typeof ev.data === "string" ? onText(JSON.parse(ev.data)) : onFrame(ev.data));
    ws.onclose = () => { setStatus("disconnected: the viewer has stopped"); };
    state.ws = ws;
  }

  function send(msg, timed = true) {
    if (!state.ws || state.ws.readyState !== WebSocket.OPEN) return;
    msg.seq = ++state.seq;
    if (timed) state.inputTimes.set(msg.seq, performance.now());
    state.ws.send(JSON.stringify(msg));
  }

  function setStatus(text) { $("status").textContent = text; }

  function onText(msg) {
    switch (msg.type) {
      case "scene": buildScene(msg); break;
      case "values": showValues(msg.values); break;
      case "error": showMessage(msg.message, msg.path); break;
      case "note": $("note").textContent = msg.message; break;
      case "status": setStatus(msg.text); break;
      case "pick": showPick(msg); break;
      case "view": state.view = msg.view; syncView(); scheduleDraw(); break;
    }
  }

  // ---- frames -----------------------------------------------------------------------------
  // A frame is kept as it came (raw RGBA as an ImageData over the message's own bytes, JPEG/PNG
  // as a decoded ImageBitmap) and put on the canvas only in the next animation frame: frames that
  // arrive faster than the screen refreshes cost no drawing, and a frame is copied once, into the
  // canvas, not through a canvas of its own first.
  const decoder = new TextDecoder();
  function onFrame(buf) {
    const dv = new DataView(buf);
    const n = dv.getUint32(0);
    const header = JSON.parse(decoder.decode(new Uint8Array(buf, 4, n)));
    const body = new Uint8Array(buf, 4 + n);
    stats.frames++;
    const side = header.side;
    const keep = (image) => {
      const old = state.sides[side];
      if (old && old.header.frame > header.frame) { if (image.close) image.close(); return; }  // decoded late
      if (old && old.image.close && old.image !== image) old.image.close();
      state.sides[side] = { image, header };
      scheduleDraw();
    };
    if (header.format === "rgba") {
      keep(new ImageData(new Uint8ClampedArray(body.buffer, body.byteOffset, header.w * header.h * 4), header.w, header.h));
    } else {
      createImageBitmap(new Blob([body], { type: header.format === "jpeg" ? "image/jpeg" : "image/png" })).then(keep);
    }
  }

  // The columns [x, w) of a side's image onto the canvas.
  function paint(s, x, w, h) {
    if (s.image instanceof ImageData) {
      if (x === 0) ctx.putImageData(s.image, 0, 0); else ctx.putImageData(s.image, 0, 0, x, 0, w - x, h);
    } else if (x === 0) {
      ctx.drawImage(s.image, 0, 0);
    } else {
      ctx.drawImage(s.image, x, 0, w - x, h, x, 0, w - x, h);
    }
  }

  function scheduleDraw() {
    if (state.dirty) return;
    state.dirty = true;
    requestAnimationFrame(draw);
  }

  function draw() {
    state.dirty = false;
    const diff = state.view.mode === "difference" && state.compare;
    const a = state.sides[diff ? "d" : "a"];
    if (!a) return;
    const w = a.header.w, h = a.header.h;
    if (canvas.width !== w || canvas.height !== h) {
      canvas.width = w; canvas.height = h; layoutOverlay(w, h);
      // A small image is shown at least 640 pixels wide (each pixel a block), a large one fits the page.
      canvas.style.width = `${Math.max(w, 640)}px`;
    }
    paint(a, 0, w, h);
    let shown = [a.header];
    const b = state.sides.b;
    if (state.compare && !diff && b && b.header.w === w && b.header.h === h) {
      const x = Math.round(state.divider * w);
      if (x < w) paint(b, x, w, h);
      shown.push(b.header);
    }
    // The delay of this frame: from the newest input it shows to now, the animation frame that
    // puts it on screen. Every input is answered by a frame of each side shown (docs/viewer.md),
    // so the canvas shows input N once every side it draws does: the oldest side counts.
    const now = performance.now();
    const seq = Math.min(...shown.map((s) => s.seq));
    if (seq > stats.lastSeq) {
      for (const [s, t] of state.inputTimes) {
        if (s <= seq) { if (s === seq) stats.latencies.push(now - t); state.inputTimes.delete(s); }
      }
      stats.lastSeq = seq;
    }
    stats.drawn++;
    stats.times.push(now);
    if (stats.times.length > 240) stats.times.shift();
    stats.lastFrame = a.header;
    stats.headers.push(...shown);
    if (stats.headers.length > 480) stats.headers.splice(0, stats.headers.length - 480);
    canvas.dataset.frame = String(Math.max(...shown.map((s) => s.frame)));
    canvas.dataset.seq = String(seq);
    if (shown.length === 2 || diff) canvas.dataset.compare = "1"; else delete canvas.dataset.compare;
    if (state.status !== "ready") { setStatus(""); state.status = "ready"; }
    if (now - state.statsShown > 250 || shown.some((s) => s.renderer === "path")) { state.statsShown = now; showStats(shown); }
    showLegend(shown.map((s) => s.legend).find((l) => l) || null);
  }

  // New values for the controls (a drag moves the camera every frame): shown at most every
  // 100 ms, the newest of each path, so that the controls' repainting stays out of the way of
  // the frames; the image is what shows the change at once.
  const pendingValues = new Map();
  let valuesTimer = null;
  function showValues(values) {
    for (const [p, v] of Object.entries(values)) pendingValues.set(p, v);
    if (valuesTimer !== null) return;
    valuesTimer = setTimeout(() => {
      valuesTimer = null;
      for (const [p, v] of pendingValues) updateControl(p, v);
      pendingValues.clear();
      refreshPick();
    }, 100);
  }

  function showStats(shown) {
    const t = stats.times, recent = t.filter((x) => x > t[t.length - 1] - 1000);
    const lat = stats.latencies.slice(-10);
    const ms = shown.map((s) => s.render_ms.toFixed(0) + " ms").join(" | ");
    $("fps").textContent = `render ${ms}` + (recent.length > 1 ? `, ${recent.length} frames in the last second` : "")
      + (lat.length ? `, input→screen ${Math.round(lat.reduce((x, y) => x + y, 0) / lat.length)} ms` : "");
    const path = shown.filter((s) => s.renderer === "path");
    $("spp").textContent = path.length ? path.map((s) => `path tracer ${s.spp}/${s.spp_target} spp`).join(", ") : "";
    $("spp").dataset.spp = path.length ? String(path[0].spp) : "";
  }

  // ---- the legend (false colour, difference) ------------------------------------------------
  function fmt(x, digits = 4) {
    if (x === null || x === undefined) return "–";
    if (typeof x === "number") {
      if (x === 0) return "0";
      const a = Math.abs(x);
      return (a >= 1e5 || a < 1e-3) ? x.toExponential(digits - 1) : String(Number(x.toPrecision(digits)));
    }
    if (Array.isArray(x)) return "[" + x.map((v) => fmt(v, digits)).join(", ") + "]";
    return String(x);
  }

  let legendShown = null;
  function showLegend(legend) {
    const box = $("legend");
    // The same scale as the frame before (every frame of a drag): nothing to redraw.
    const key = legend ? JSON.stringify(legend) : null;
    if (key === legendShown) return;
    legendShown = key;
    if (!legend) { box.hidden = true; return; }
    box.hidden = false;
    const stops = legend.stops.map(([s, c]) => `rgb(${c[0]},${c[1]},${c[2]}) ${(100 * s).toFixed(1)}%`).join(", ");
    $("legend-bar").style.background = `linear-gradient(to right, ${stops})`;
    const ticks = $("legend-ticks");
    ticks.textContent = "";
    const values = [];
    if (legend.scale === "log") {
      for (let v = legend.lo; v <= legend.hi * 1.0001; v *= 10) values.push(v);
    } else {
      for (let i = 0; i <= 4; i++) values.push(legend.lo + (legend.hi - legend.lo) * i / 4);
    }
    for (const v of values) {
      const f = legend.scale === "log" ? Math.log10(v / legend.lo) / Math.log10(legend.hi / legend.lo)
        : (v - legend.lo) / (legend.hi - legend.lo);
      const s = document.createElement("span");
      s.style.left = `${100 * f}%`;
      s.textContent = fmt(v, 3);
      ticks.appendChild(s);
    }
    $("legend-caption").textContent = legend.kind === "falsecolor"
      ? `illuminance E (lux) on the surface, ${legend.scale}; brightest ${fmt(legend.max, 3)} lx`
      : `luminance difference left − right (nits): red where the left is brighter, blue where the right is; largest |ΔL| ${fmt(legend.max, 3)}`;
    box.dataset.kind = legend.kind;
    box.dataset.hi = String(legend.hi);
  }

  // ---- controls -----------------------------------------------------------------------------
  function toSlider(c, v) {
    if (typeof v !== "number") return 0;
    const t = c.scale === "log" ? Math.log(1 + Math.max(0, v) * (LOG_RANGE - 1) / c.hi) / Math.log(LOG_RANGE)
      : (v - c.lo) / (c.hi - c.lo);
    return Math.round(STEPS * Math.min(1, Math.max(0, t)));
  }
  function fromSlider(c, pos) {
    const t = pos / STEPS;
    let v = c.scale === "log" ? c.hi * (Math.pow(LOG_RANGE, t) - 1) / (LOG_RANGE - 1) : c.lo + (c.hi - c.lo) * t;
    if (c.integer) return Math.round(v);
    return Number(v.toPrecision(4));
  }
  function typedText(v) {
    if (v === null || v === undefined) return "";
    if (typeof v === "string") return JSON.stringify(v);
    if (Array.isArray(v)) return "[" + v.map(typedText).join(", ") + "]";
    return String(v);
  }
  function srgb(x) { x = Math.min(1, Math.max(0, x)); return Math.round(255 * (x < 0.0031308 ? 12.92 * x : 1.055 * Math.pow(x, 1 / 2.4) - 0.055)); }

  function groupLabel(group, controls) {
    const t = controls.find((c) => c.key === "type" || c.key === "shape");
    return t ? `${group} (${t.value})` : group;
  }

  function buildScene(msg) {
    state.compare = msg.compare;
    state.view = msg.view;
    const box = $("controls");
    const open = new Set([...box.querySelectorAll("details[open]")].map((d) => d.dataset.group));
    box.textContent = "";
    state.controls.clear();
    const groups = new Map();
    for (const c of msg.controls) {
      if (!groups.has(c.group)) groups.set(c.group, []);
      groups.get(c.group).push(c);
    }
    for (const [group, list] of groups) {
      const d = document.createElement("details");
      d.dataset.group = group;
      if (open.has(group) || (open.size === 0 && !group.startsWith("objects"))) d.open = true;
      const s = document.createElement("summary");
      s.textContent = groupLabel(group, list);
      d.appendChild(s);
      for (const c of list) d.appendChild(makeControl(c));
      box.appendChild(d);
    }
    // presets
    const sel = $("preset");
    sel.textContent = "";
    const none = new Option("(the scene given)", "");
    sel.appendChild(none);
    const byGroup = new Map();
    for (const p of msg.presets) {
      if (!byGroup.has(p.group)) { const g = document.createElement("optgroup"); g.label = p.group; byGroup.set(p.group, g); sel.appendChild(g); }
      const o = new Option(p.title, p.name);
      o.title = p.text;
      byGroup.get(p.group).appendChild(o);
    }
    sel.value = msg.preset || "";
    $("preset-text").textContent = msg.preset_text || "";
    // compare
    const cp = $("compare-path");
    cp.textContent = "";
    cp.appendChild(new Option("(choose)", ""));
    for (const c of msg.controls) cp.appendChild(new Option(c.path, c.path));
    if (state.compare) {
      cp.value = state.compare.path;
      $("compare-a").value = typedText(state.compare.a);
      $("compare-b").value = typedText(state.compare.b);
    }
    $("format").value = msg.format;
    state.sides = {};
    if (msg.preset !== state.preset || !state.compareKey || state.compareKey !== JSON.stringify(msg.compare)) clearPick();
    state.preset = msg.preset;
    state.compareKey = JSON.stringify(msg.compare);
    syncView();
  }

  function makeControl(c) {
    const el = document.createElement("div");
    el.className = "control";
    el.dataset.param = c.path;
    el.dataset.kind = c.kind;
    const label = document.createElement("label");
    label.textContent = c.key;
    label.title = c.path;
    el.appendChild(label);
    const mid = document.createElement("div");
    mid.className = "sliders";
    el.appendChild(mid);
    const typed = document.createElement("input");
    typed.type = "text";
    typed.className = "typed";
    typed.title = `${c.path}: type a value (TOML syntax), Enter applies it`;
    typed.setAttribute("aria-label", c.path);
    const entry = { c, el, typed, sliders: [], value: c.value };
    const commitTyped = () => {
      if (typed.value === typedText(entry.value)) return;
      send({ type: "set", texts: { [c.path]: typed.value } });
    };
    typed.addEventListener("change", commitTyped);
    typed.addEventListener("keydown", (e) => { if (e.key === "Enter") { commitTyped(); typed.blur(); } });

    if (c.kind === "number" || c.kind === "vector" || c.kind === "color") {
      const n = c.kind === "number" ? 1 : 3;
      for (let i = 0; i < n; i++) {
        const r = document.createElement("input");
        r.type = "range"; r.min = "0"; r.max = String(STEPS); r.step = "1";
        r.dataset.index = String(i);
        r.setAttribute("aria-label", n === 1 ? c.path : `${c.path}[${i}]`);
        r.addEventListener("pointerdown", () => { state.dragging = c.path; });
        r.addEventListener("pointerup", () => { state.dragging = null; });
        r.addEventListener("input", () => {
          let v;
          if (n === 1) v = fromSlider(c, Number(r.value));
          else { v = (Array.isArray(entry.value) ? entry.value : [0, 0, 0]).slice(); v[i] = fromSlider(c, Number(r.value)); }
          entry.value = v;
          typed.value = typedText(v);
          if (entry.swatch) paintSwatch(entry);
          send({ type: "set", values: { [c.path]: v } });
        });
        mid.appendChild(r);
        entry.sliders.push(r);
      }
      if (c.kind === "color") {
        const sw = document.createElement("span");
        sw.className = "swatch";
        label.appendChild(document.createTextNode(" "));
        label.appendChild(sw);
        entry.swatch = sw;
      }
    } else if (c.kind === "choice") {
      const s = document.createElement("select");
      s.setAttribute("aria-label", c.path);
      for (const ch of c.choices) s.appendChild(new Option(ch === null ? "(as the scene says)" : ch, ch === null ? "\u0000" : ch));
      s.addEventListener("change", () => {
        send({ type: "set", values: { [c.path]: s.value === "\u0000" ? null : s.value } });
      });
      mid.appendChild(s);
      entry.select = s;
    } else if (c.kind === "bool") {
      const b = document.createElement("input");
      b.type = "checkbox";
      b.setAttribute("aria-label", c.path);
      b.addEventListener("change", () => send({ type: "set", values: { [c.path]: b.checked } }));
      mid.appendChild(b);
      entry.checkbox = b;
    }
    if ((entry.select || entry.checkbox) && !c.typed) typed.hidden = true;  // the menu or box says it all
    el.appendChild(typed);
    state.controls.set(c.path, entry);
    setControl(entry, c.value, true);
    return el;
  }

  function paintSwatch(entry) {
    const v = entry.value;
    if (Array.isArray(v)) entry.swatch.style.background = `rgb(${srgb(v[0])},${srgb(v[1])},${srgb(v[2])})`;
  }

  function setControl(entry, v, force) {
    // A refused value comes back as the value in force, unchanged: the box stays marked until
    // a value is taken.
    if (force || JSON.stringify(v) !== JSON.stringify(entry.value)) entry.typed.classList.remove("bad");
    entry.value = v;
    if (force || document.activeElement !== entry.typed) entry.typed.value = typedText(v);
    if (state.dragging !== entry.c.path || force) {
      entry.sliders.forEach((r, i) => { r.value = String(toSlider(entry.c, Array.isArray(v) ? v[i] : v)); });
    }
    if (entry.select) entry.select.value = v === null ? "\u0000" : String(v);
    if (entry.checkbox) entry.checkbox.checked = !!v;
    if (entry.swatch) paintSwatch(entry);
  }

  function updateControl(path, v) {
    const entry = state.controls.get(path);
    if (entry) setControl(entry, v, false);
  }

  let messageTimer = null;
  function showMessage(text, path) {
    const m = $("message");
    m.textContent = text;
    m.dataset.path = path || "";
    clearTimeout(messageTimer);
    messageTimer = setTimeout(() => { m.textContent = ""; }, 15000);
    const entry = path && state.controls.get(path);
    if (entry) entry.typed.classList.add("bad");
  }

  // ---- view, compare, presets -----------------------------------------------------------------
  function syncView() {
    $("view-mode").value = state.view.mode;
    $("fc-scale").value = state.view.scale || "linear";
    const split = !!state.compare;
    $("divider").hidden = !split || state.view.mode === "difference";
    for (const s of ["a", "b"]) {
      const l = $("label-" + s);
      l.hidden = !split;
      if (split) { l.textContent = typedText(state.compare[s]); l.title = `${state.compare.path} = ${l.textContent}`; }
    }
    if (split && state.view.mode === "difference") {
      $("label-a").textContent = `${typedText(state.compare.a)} − ${typedText(state.compare.b)}`;
      $("label-b").hidden = true;
    }
    placeDivider();
  }

  function placeDivider() { $("divider").style.left = `${100 * state.divider}%`; }

  function sendView() {
    const top = $("fc-top").value.trim();
    const msg = { type: "view", mode: $("view-mode").value, scale: $("fc-scale").value };
    if (top) msg.top = Number(top);
    send(msg);
  }

  const QUICK = [
    ["Phong | Blinn-Phong", "render.model", "phong", "blinn-phong"],
    ["Gouraud | Phong", "render.shading", "gouraud", "phong"],
    ["flat | Phong", "render.shading", "flat", "phong"],
    ["face | vertex normals", "render.normals", "face", "vertex"],
    ["classic | normalized", "render.reflection", "classic", "normalized"],
    ["raster | path", "render.renderer", "raster", "path"],
    ["no shadows | shadows", "render.shadows", false, true],
  ];

  function setupPanel() {
    for (const [title, path, a, b] of QUICK) {
      const btn = document.createElement("button");
      btn.type = "button";
      btn.textContent = title;
      btn.dataset.compare = path;
      btn.addEventListener("click", () => send({ type: "compare", path, a, b }));
      $("compare-quick").appendChild(btn);
    }
    $("compare-apply").addEventListener("click", () => {
      const path = $("compare-path").value;
      if (!path) { showMessage("choose a parameter to compare", null); return; }
      send({ type: "compare", path, texts: [$("compare-a").value, $("compare-b").value] });
    });
    $("compare-path").addEventListener("change", () => {
      const e = state.controls.get($("compare-path").value);
      if (e) { $("compare-a").value = typedText(e.value); $("compare-b").value = typedText(e.value); }
    });
    $("compare-off").addEventListener("click", () => send({ type: "compare", path: null }));
    $("view-mode").addEventListener("change", sendView);
    $("fc-scale").addEventListener("change", sendView);
    $("fc-top").addEventListener("change", sendView);
    $("format").addEventListener("change", () => send({ type: "format", format: $("format").value }));
    $("preset").addEventListener("change", () => {
      const name = $("preset").value;
      send(name ? { type: "preset", name } : { type: "reset" });
    });
    $("reset").addEventListener("click", () => send({ type: "reset" }));
  }

  // ---- the mouse on the image: orbit, zoom, divider, explain --------------------------------------
  function pixelAt(ev) {
    const r = canvas.getBoundingClientRect();
    const x = Math.floor((ev.clientX - r.left) / r.width * canvas.width);
    const y = Math.floor((ev.clientY - r.top) / r.height * canvas.height);
    return [Math.min(canvas.width - 1, Math.max(0, x)), Math.min(canvas.height - 1, Math.max(0, y))];
  }

  function setupMouse() {
    const vp = $("viewport");
    const div = $("divider");
    let drag = null;
    div.addEventListener("pointerdown", (ev) => {
      ev.stopPropagation();
      div.setPointerCapture(ev.pointerId);
      const move = (e) => {
        const r = canvas.getBoundingClientRect();
        state.divider = Math.min(1, Math.max(0, (e.clientX - r.left) / r.width));
        placeDivider();
        scheduleDraw();
      };
      const up = () => { div.removeEventListener("pointermove", move); div.removeEventListener("pointerup", up); };
      div.addEventListener("pointermove", move);
      div.addEventListener("pointerup", up);
    });
    vp.addEventListener("pointerdown", (ev) => {
      if (ev.button !== 0) return;
      drag = { x: ev.clientX, y: ev.clientY, moved: false, start: [ev.clientX, ev.clientY] };
      vp.setPointerCapture(ev.pointerId);
    });
    vp.addEventListener("pointermove", (ev) => {
      if (!drag) return;
      const dx = ev.clientX - drag.x, dy = ev.clientY - drag.y;
      if (!drag.moved && Math.hypot(ev.clientX - drag.start[0], ev.clientY - drag.start[1]) < 4) return;
      if (!drag.moved) { drag.moved = true; vp.classList.add("dragging"); }
      drag.x = ev.clientX; drag.y = ev.clientY;
      if (dx || dy) send({ type: "orbit", dx, dy });
    });
    vp.addEventListener("pointerup", (ev) => {
      if (!drag) return;
      const clicked = !drag.moved;
      drag = null;
      vp.classList.remove("dragging");
      if (clicked) {
        const [x, y] = pixelAt(ev);
        const side = state.compare && state.view.mode !== "difference" && x >= Math.round(state.divider * canvas.width) ? "b" : "a";
        send({ type: "pick", x, y, side }, false);
      }
    });
    vp.addEventListener("wheel", (ev) => {
      ev.preventDefault();
      const f = Math.exp(Math.max(-5, Math.min(5, ev.deltaY * 0.001)));
      send({ type: "zoom", factor: f });
    }, { passive: false });
  }

  // ---- explain this pixel ----------------------------------------------------------------------
  const COLORS = { n: "#ffffff", v: "#f2d14b", l: "#ff9b3d", r: "#e05cff", h: "#4be0f2" };
  const SVG = "http://www.w3.org/2000/svg";

  function layoutOverlay(w, h) {
    const o = $("overlay");
    o.setAttribute("viewBox", `0 0 ${w} ${h}`);
    o.setAttribute("preserveAspectRatio", "none");
  }

  function svg(tag, attrs, parent) {
    const e = document.createElementNS(SVG, tag);
    for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, String(v));
    if (parent) parent.appendChild(e);
    return e;
  }

  function drawOverlay(msg) {
    const o = $("overlay");
    o.textContent = "";
    layoutOverlay(canvas.width, canvas.height);
    const ov = msg.overlay;
    const defs = svg("defs", {}, o);
    for (const [name, col] of Object.entries(COLORS)) {
      const m = svg("marker", { id: "arrow-" + name, viewBox: "0 0 10 10", refX: 9, refY: 5, markerWidth: 7, markerHeight: 7, orient: "auto-start-reverse" }, defs);
      svg("path", { d: "M0,0 L10,5 L0,10 z", fill: col }, m);
    }
    svg("circle", { cx: msg.x + 0.5, cy: msg.y + 0.5, r: 4, fill: "none", stroke: "#fff", "stroke-width": 1.5 }, o);
    if (!ov || !ov.origin) return;
    const [x0, y0] = ov.origin;
    for (const a of ov.arrows) {
      if (Math.hypot(a.to[0] - x0, a.to[1] - y0) < 3) continue;  // along the line of sight (v always is)
      const col = COLORS[a.name] || "#fff";
      const g = svg("g", { "data-vector": a.light === null ? a.name : `${a.name}${a.light}` }, o);
      svg("line", { x1: x0, y1: y0, x2: a.to[0], y2: a.to[1], stroke: col, "stroke-width": 2, "marker-end": `url(#arrow-${a.name})` }, g);
      const t = svg("text", { x: a.to[0] + 4, y: a.to[1] - 4, fill: col }, g);
      t.textContent = a.light === null ? a.name : `${a.name}${subscript(a.light)}`;
    }
  }

  function subscript(i) { return String(i).replace(/[0-9]/g, (d) => "₀₁₂₃₄₅₆₇₈₉"[d]); }

  function cell(tr, value, key, tag = "td") {
    const td = document.createElement(tag);
    td.textContent = fmt(value);
    if (key !== undefined) { td.dataset.key = key; td.dataset.value = JSON.stringify(value); }
    tr.appendChild(td);
    return td;
  }

  // The explained pixel follows the scene: when values change (a light moved, the camera
  // turned), it is explained again once the input has paused.
  let pickTimer = null;
  function refreshPick() {
    if (!state.pick) return;
    clearTimeout(pickTimer);
    pickTimer = setTimeout(() => {
      const p = state.pick;
      if (p) send({ type: "pick", x: p.x, y: p.y, side: p.side }, false);
    }, 250);
  }

  function clearPick() {
    state.pick = null;
    clearTimeout(pickTimer);
    $("overlay").textContent = "";
    const box = $("explain");
    for (const k of ["x", "y", "side", "pick"]) delete box.dataset[k];
    box.textContent = "";
    const p = document.createElement("p");
    p.className = "hint";
    p.textContent = "Click the image to explain a pixel: n, v, and per light l, r, h, n·l, E and each term.";
    box.appendChild(p);
  }

  // The lecture's figure for this pixel: the surface as a line, n up, in the plane of n and the
  // first light's l (where l and r lie, mirror images about n); v and h are drawn as projected
  // onto that plane, so shorter where they leave it.
  function lectureFigure(p) {
    const W = 360, H = 180, cx = 180, cy = 150, R = 115;
    const fig = svg("svg", { id: "explain-figure", viewBox: `0 0 ${W} ${H}`, width: W, height: H, role: "img" });
    const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    const n = p.n, v = p.v;
    const lit = (p.lights || []).find((li) => li.n_dot_l > 0);
    let first = lit ? lit.l : v;
    // l on the left of n, as the lecture draws it: the tangent axis points away from l.
    let t = first.map((x, i) => -(x - dot(first, n) * n[i]));
    let tl = Math.hypot(...t);
    if (tl < 1e-6) { first = v; t = v.map((x, i) => x - dot(v, n) * n[i]); tl = Math.hypot(...t); }
    if (tl < 1e-6) { t = Math.abs(n[0]) < 0.9 ? [1, 0, 0] : [0, 0, 1]; t = t.map((x, i) => x - dot(t, n) * n[i]); tl = Math.hypot(...t); }
    t = t.map((x) => x / tl);
    const defs = svg("defs", {}, fig);
    for (const [name, col] of Object.entries(COLORS)) {
      const m = svg("marker", { id: "fig-arrow-" + name, viewBox: "0 0 10 10", refX: 9, refY: 5, markerWidth: 6, markerHeight: 6, orient: "auto-start-reverse" }, defs);
      svg("path", { d: "M0,0 L10,5 L0,10 z", fill: col }, m);
    }
    svg("line", { x1: 20, y1: cy, x2: W - 20, y2: cy, stroke: "#9aa0a6", "stroke-width": 2 }, fig);
    const arrow = (name, vec, label) => {
      const x = dot(vec, t), y = dot(vec, n);
      const col = COLORS[name];
      svg("line", { x1: cx, y1: cy, x2: cx + R * x, y2: cy - R * y, stroke: col, "stroke-width": 2, "marker-end": `url(#fig-arrow-${name})` }, fig);
      const tx = svg("text", { x: cx + (R + 8) * x - 4, y: cy - (R + 8) * y + 4, fill: col, "font-size": 12 }, fig);
      tx.textContent = label;
    };
    arrow("n", n, "n");
    arrow("v", v, "v");
    (p.lights || []).forEach((li, i) => {
      if (li.n_dot_l <= 0) return;  // below the horizon: no contribution, not drawn
      arrow("l", li.l, "l" + subscript(i));
      arrow("r", li.r, "r" + subscript(i));
      arrow("h", li.h, "h" + subscript(i));
    });
    const cap = svg("text", { x: 8, y: 14, fill: "#9aa0a6", "font-size": 11 }, fig);
    cap.textContent = lit ? "in the plane of n and l: v and h as projected onto it" : "in the plane of n and v";
    return fig;
  }

  function showPick(msg) {
    state.pick = msg;
    const box = $("explain");
    box.textContent = "";
    box.dataset.x = String(msg.x);
    box.dataset.y = String(msg.y);
    box.dataset.side = msg.side;
    box.dataset.pick = JSON.stringify(msg.result);
    const h = document.createElement("h3");
    const sideText = state.compare ? ` — ${msg.side === "a" ? "left" : "right"}: ${state.compare.path} = ${typedText(state.compare[msg.side])}` : "";
    h.textContent = `Pixel (${msg.x}, ${msg.y})${sideText}`;
    box.appendChild(h);
    const p = msg.result;
    if (p.background !== undefined) {
      const q = document.createElement("p");
      q.textContent = `No surface: the background, radiance ${fmt(p.background)} nits.`;
      q.dataset.key = "background";
      q.dataset.value = JSON.stringify(p.background);
      box.appendChild(q);
      drawOverlay(msg);
      return;
    }
    if (msg.renderer === "path") {
      const q = document.createElement("p");
      q.className = "hint";
      q.textContent = "This side is path-traced; the terms below are the local model's (direct light, centre sample), which the path tracer's first bounce estimates.";
      box.appendChild(q);
    }
    const t1 = document.createElement("table");
    const rows = [["position x (m)", "position"], ["normal n", "n"], ["to the eye v", "v"], ["shading", "shading"],
      ["ambient ka·ca (nits)", "ambient"], ["radiance L (nits)", "radiance"]];
    for (const [label, key] of rows) {
      if (p[key] === undefined) continue;
      const tr = document.createElement("tr");
      cell(tr, label, undefined, "th");
      cell(tr, p[key], key);
      t1.appendChild(tr);
    }
    if (p.material) {
      const tr = document.createElement("tr");
      cell(tr, "material", undefined, "th");
      const td = cell(tr, Object.entries(p.material).map(([k, v]) => `${k} ${fmt(v)}`).join(", "), "material");
      td.dataset.value = JSON.stringify(p.material);
      t1.appendChild(tr);
    }
    box.appendChild(t1);
    const lights = p.lights || [];
    if (lights.length) {
      const t2 = document.createElement("table");
      const head = document.createElement("tr");
      for (const k of ["light", "l", "r", "h", "n·l", "E (lx)", "visible", "diffuse (nits)", "specular (nits)"]) cell(head, k, undefined, "th");
      t2.appendChild(head);
      lights.forEach((li, i) => {
        const tr = document.createElement("tr");
        cell(tr, `${i}${li.type ? " " + li.type : ""}`, undefined, "th");
        for (const k of ["l", "r", "h", "n_dot_l", "E", "visible", "diffuse", "specular"]) cell(tr, li[k], `lights.${i}.${k}`);
        t2.appendChild(tr);
      });
      box.appendChild(t2);
      const sum = document.createElement("p");
      sum.className = "hint";
      sum.textContent = "L = ka·ca + Σ (diffuse + specular): the radiance of this pixel, to within 1e-5 of the image.";
      box.appendChild(sum);
    }
    box.appendChild(lectureFigure(p));
    drawOverlay(msg);
  }

  setupPanel();
  setupMouse();
  connect();
})();
