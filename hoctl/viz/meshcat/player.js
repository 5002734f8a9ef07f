(function () {
  "use strict";
  const info = JSON.parse(document.getElementById("hoctl-info").textContent);
  const status = document.getElementById("hoctl-status");
  window.hoctlPlayer = { ready: false, error: null };
  function fail(err) {
    const msg = (err && err.message) ? err.message : String(err);
    status.textContent = "Cannot show the recording: " + msg;
    status.className = "error";
    status.style.display = "block";
    window.hoctlPlayer.error = msg;
  }
  function fromBase64(text) {
    const s = atob(text.replace(/\s+/g, ""));
    const out = new Uint8Array(s.length);
    for (let i = 0; i < s.length; i++) out[i] = s.charCodeAt(i);
    return out;
  }
  async function gunzip(bytes) {
    if (typeof DecompressionStream === "undefined") {
      throw new Error("this browser cannot decompress gzip (no DecompressionStream); open the " +
        "file in a current Chrome, Edge, Firefox or Safari, or export it with --no-compress");
    }
    const stream = new Blob([bytes]).stream().pipeThrough(new DecompressionStream("gzip"));
    return new Uint8Array(await new Response(stream).arrayBuffer());
  }
  function fmt(t) { return (Math.round(t * 100) / 100).toFixed(2); }

  let viewer;
  try {
    viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
  } catch (err) { fail(err); return; }
  window.viewer = viewer;

  // The scene is one msgpack array of MeshCat commands. MeshCat's own decoder (msgpack-lite with
  // its typed-array extensions) is reached through handle_command_bytearray, which decodes the
  // bytes and hands the value to handle_command: for the array, a function that keeps it.
  function decode(bytes) {
    let value;
    viewer.handle_command = (decoded) => { value = decoded; };
    try { viewer.handle_command_bytearray(bytes); } finally { delete viewer.handle_command; }
    return value;
  }

  const mark = (name) => performance.mark("hoctl:" + name);
  async function load() {
    mark("start");
    let bytes = fromBase64(document.getElementById("hoctl-scene").textContent);
    if (info.compressed) bytes = await gunzip(bytes);
    const cmds = decode(bytes);
    mark("decoded");
    const count = Array.isArray(cmds) ? cmds.length : 0;
    if (count !== info.commands) {
      throw new Error("the scene holds " + count + " commands, expected " + info.commands);
    }
    for (const cmd of cmds) viewer.handle_command(cmd);
    mark("commands");
    const root = viewer.scene_tree.find(info.root.split("/").filter(s => s.length > 0)).object;
    const byName = {};
    root.traverse(o => { if (o.name) byName[o.name] = o; });
    root.traverse(o => {
      const src = o.userData && o.userData.hoctl_geometry;
      if (!src) return;
      const owner = byName[src];
      if (!owner) throw new Error("mesh " + src + " is missing from the scene");
      o.geometry = owner.geometry;
      if (o.userData.hoctl_material) o.material = owner.material;
    });
    root.traverse(o => {
      if (o.isMesh && o.geometry && o.geometry.attributes &&
          o.geometry.attributes.normal === undefined && o.geometry.attributes.position) {
        o.geometry.computeVertexNormals();
      }
    });
    mark("geometry");
    setup(root);
    mark("ready");
  }

  function setup(root) {
    const an = viewer.animator;
    const dur = info.duration;
    const slider = document.getElementById("hoctl-slider");
    const label = document.getElementById("hoctl-time");
    const button = document.getElementById("hoctl-play");
    const speed = document.getElementById("hoctl-speed");
    document.getElementById("hoctl-title").textContent = info.title;
    document.title = info.title;
    slider.max = String(dur);
    slider.step = String(Math.max(1e-3, 1 / (4 * info.fps)));
    const now = () => an.actions.reduce((acc, a) => Math.max(acc, a.time), 0);
    const playing = () => Boolean(an.playing);
    function refresh() {
      const t = now();
      slider.value = String(t);
      label.textContent = fmt(t) + " / " + fmt(dur) + " s";
      button.textContent = playing() ? "Pause" : "Play";
    }
    function seek(t) {
      t = Math.min(Math.max(Number(t) || 0, 0), dur);
      if (an.actions.length) { an.seek(t); an.display_progress(t); }
      viewer.set_dirty();
      refresh();
    }
    function pause() { if (an.actions.length) an.pause(); refresh(); }
    function play() {
      if (!an.actions.length) return;
      if (!info.loop && now() >= dur - 1e-6) seek(0);
      an.play();
      refresh();
    }
    function setSpeed(s) {
      s = Number(s);
      if (!(s > 0)) return;
      an.mixer.timeScale = s;
      let best = null;
      for (const o of speed.options) if (Math.abs(Number(o.value) - s) < 1e-9) best = o;
      if (best === null) {
        best = new Option(s + "x", String(s));
        speed.add(best);
      }
      speed.value = best.value;
    }
    // Play once and stop on the last pose unless looping (the clip itself repeats forever).
    const baseUpdate = an.update.bind(an);
    an.update = function () {
      const before = now();
      baseUpdate();
      if (!info.loop && an.playing && now() < before - 1e-9) { an.pause(); seek(dur); }
    };
    button.addEventListener("click", () => (playing() ? pause() : play()));
    slider.addEventListener("input", () => seek(slider.value));
    speed.addEventListener("change", () => setSpeed(speed.value));
    document.addEventListener("keydown", (ev) => {
      if (ev.code === "Space" && ev.target === document.body) {
        ev.preventDefault();
        playing() ? pause() : play();
      }
    });
    const items = document.getElementById("hoctl-items");
    for (const arm of info.arms) {
      const row = document.createElement("label");
      const box = document.createElement("input");
      box.type = "checkbox";
      box.checked = true;
      const sw = document.createElement("span");
      sw.className = "hoctl-swatch";
      sw.style.background = arm.swatch;
      sw.style.opacity = String(Math.max(arm.opacity, 0.35));
      const robot = (info.multi_robot && arm.robot) ? " (" + arm.robot + ")" : "";
      row.append(box, sw, document.createTextNode(arm.label + robot));
      box.addEventListener("change", () => {
        for (const key of arm.keys) {
          const node = root.getObjectByName(key);
          if (node) node.visible = box.checked;
        }
        viewer.set_dirty();
      });
      items.appendChild(row);
    }
    for (const text of info.notes || []) {  // links drawn with stand-ins
      const note = document.createElement("small");
      note.className = "hoctl-note";
      note.textContent = text;
      items.appendChild(note);
    }
    if (info.magnify) {
      const m = document.getElementById("hoctl-magnify");
      m.textContent = "errors drawn \u00d7" + info.magnify + ": q_d + " + info.magnify +
        " (q \u2212 q_d)";
      m.hidden = false;
    }
    // camera presets
    let camera = "fit";
    function setCamera(name) {
      const pos = (info.cameras || {})[name];
      if (!pos) return;
      viewer.handle_command({ type: "set_property", path: "/Cameras/default/rotated/<object>",
        property: "position", value: pos });
      camera = name;
      viewer.set_dirty();
    }
    for (const b of document.querySelectorAll(".hoctl-cam")) {
      b.addEventListener("click", () => setCamera(b.dataset.camera));
    }
    // a label over each arm, following the camera
    const pane = document.getElementById("meshcat-pane");
    const V3 = viewer.camera.position.constructor;
    const tags = (info.labels3d || []).map((l) => {
      const el = document.createElement("div");
      el.className = "hoctl-tag";
      el.textContent = l.label;
      const arm = info.arms.find((a) => a.keys[0] === l.key);
      if (arm) el.style.borderColor = arm.swatch.startsWith("#") ? arm.swatch : "#888";
      document.getElementById("hoctl-labels").appendChild(el);
      return { el, key: l.key, p: new V3(l.anchor[0], l.anchor[1], l.anchor[2]) };
    });
    function placeTags() {
      const w = pane.clientWidth, h = pane.clientHeight;
      viewer.camera.updateMatrixWorld();
      for (const t of tags) {
        const v = t.p.clone().project(viewer.camera);
        const node = root.getObjectByName(t.key);
        const shown = v.z < 1 && Math.abs(v.x) < 1.2 && Math.abs(v.y) < 1.2 &&
          !(node && node.visible === false);
        t.el.style.display = shown ? "block" : "none";
        t.el.style.left = ((v.x + 1) / 2 * w).toFixed(1) + "px";
        t.el.style.top = ((1 - v.y) / 2 * h).toFixed(1) + "px";
      }
    }
    const strip = makeStrip(info.strip, dur, seek);
    setSpeed(info.speed);
    const params = new URLSearchParams(location.hash.slice(1));
    if (params.has("speed")) setSpeed(params.get("speed"));
    if (params.has("camera")) setCamera(params.get("camera"));
    else if (info.camera && info.camera !== "fit") setCamera(info.camera);
    // hold the first pose until the scene has been drawn, then start (autoplay)
    pause();
    seek(params.has("t") ? params.get("t") : 0);
    const start = info.animated && info.autoplay && !params.has("t") &&
      params.get("paused") !== "1";
    (function tick() {
      refresh();
      placeTags();
      if (strip) strip.cursor(now());
      requestAnimationFrame(tick);
    })();
    status.style.display = "none";
    Object.assign(window.hoctlPlayer, {
      ready: true, duration: dur, frames: info.frames, time: now, playing,
      play, pause, seek, setSpeed, setCamera, camera: () => camera,
      strip: strip ? strip.api : null,
      tags: () => tags.map((t) => ({ key: t.key, shown: t.el.style.display !== "none",
        x: parseFloat(t.el.style.left), y: parseFloat(t.el.style.top) })),
      render: () => viewer.render(),
    });
    requestAnimationFrame(() => requestAnimationFrame(() => {
      window.hoctlPlayer.drawn = true;
      if (start) play();
    }));
  }

  // The strip: each result's tool error on a log scale, a cursor at the current time.
  function makeStrip(data, dur, seek) {
    if (!data || !data.series || !data.series.length) return null;
    const box = document.getElementById("hoctl-strip-box");
    box.hidden = false;
    document.getElementById("hoctl-bar").style.zIndex = 2;
    const base = document.getElementById("hoctl-strip-base");
    const over = document.getElementById("hoctl-strip-over");
    const L = 62, R = 12, T = 16, B = 14;
    let lo = Infinity, hi = -Infinity;
    for (const s of data.series) {
      for (const v of s.values) {
        if (v > 0 && isFinite(v)) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
      }
    }
    if (!(hi > 0)) { lo = 1e-6; hi = 1; }
    let d0 = Math.floor(Math.log10(lo)), d1 = Math.ceil(Math.log10(hi));
    if (d1 - d0 < 1) d1 = d0 + 1;
    let x = () => 0, y = () => 0, cursorX = null;
    function draw() {
      const dpr = window.devicePixelRatio || 1;
      const w = box.clientWidth, h = box.clientHeight;
      for (const c of [base, over]) { c.width = Math.round(w * dpr); c.height = Math.round(h * dpr); }
      const g = base.getContext("2d");
      g.setTransform(dpr, 0, 0, dpr, 0, 0);
      x = (t) => L + (w - L - R) * (dur > 0 ? t / dur : 0);
      y = (v) => {
        const lv = Math.log10(Math.max(v, Math.pow(10, d0)));
        return T + (h - T - B) * (1 - (lv - d0) / (d1 - d0));
      };
      g.font = "11px system-ui, sans-serif";
      g.fillStyle = "#333";
      g.fillText(data.label + " (log scale)", L, 11);
      const step = Math.max(1, Math.ceil((d1 - d0) / 4));
      for (let d = d0; d <= d1; d += step) {
        g.strokeStyle = "#ddd";
        g.beginPath(); g.moveTo(L, y(Math.pow(10, d))); g.lineTo(w - R, y(Math.pow(10, d)));
        g.stroke();
        g.fillStyle = "#555";
        g.fillText("1e" + d, 6, y(Math.pow(10, d)) + 4);
      }
      for (const s of data.series) {
        g.strokeStyle = s.color;
        g.lineWidth = 1.5;
        g.beginPath();
        s.values.forEach((v, i) => {
          const px = x(data.times[i]), py = y(v);
          if (i) g.lineTo(px, py); else g.moveTo(px, py);
        });
        g.stroke();
      }
      cursorX = null;
    }
    function cursor(t) {
      const px = x(t);
      if (cursorX !== null && Math.abs(px - cursorX) < 0.25) return;
      const dpr = window.devicePixelRatio || 1;
      const g = over.getContext("2d");
      g.setTransform(dpr, 0, 0, dpr, 0, 0);
      g.clearRect(0, 0, over.width, over.height);
      g.strokeStyle = "#000";
      g.lineWidth = 1.5;
      g.beginPath(); g.moveTo(px, T - 4); g.lineTo(px, box.clientHeight - B + 2); g.stroke();
      cursorX = px;
    }
    over.addEventListener("click", (ev) => {
      const r = over.getBoundingClientRect();
      const w = r.width - L - R;
      seek(Math.min(Math.max((ev.clientX - r.left - L) / w, 0), 1) * dur);
    });
    window.addEventListener("resize", draw);
    draw();
    return {
      cursor,
      api: { cursorX: () => cursorX, series: data.series.length, left: L, right: R,
        timeAt: (px) => (px - L) / (box.clientWidth - L - R) * dur },
    };
  }
  load().catch(fail);
})();
