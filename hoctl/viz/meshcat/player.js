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

  async function load() {
    let bytes = fromBase64(document.getElementById("hoctl-scene").textContent);
    if (info.compressed) bytes = await gunzip(bytes);
    const cmds = decode(bytes);
    const count = Array.isArray(cmds) ? cmds.length : 0;
    if (count !== info.commands) {
      throw new Error("the scene holds " + count + " commands, expected " + info.commands);
    }
    for (const cmd of cmds) viewer.handle_command(cmd);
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
    setup(root);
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
    setSpeed(info.speed);
    const params = new URLSearchParams(location.hash.slice(1));
    if (params.has("speed")) setSpeed(params.get("speed"));
    if (!info.animated || !info.autoplay || params.has("t") || params.get("paused") === "1") {
      pause();
      seek(params.has("t") ? params.get("t") : 0);
    }
    (function tick() { refresh(); requestAnimationFrame(tick); })();
    status.style.display = "none";
    Object.assign(window.hoctlPlayer, {
      ready: true, duration: dur, frames: info.frames, time: now, playing,
      play, pause, seek, setSpeed,
      render: () => viewer.render(),
    });
  }
  load().catch(fail);
})();
