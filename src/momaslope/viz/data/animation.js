(function () {
  "use strict";
  var status = document.getElementById("status");
  if (window.__momaslopeError) { status.textContent = window.__momaslopeError; status.className = "error"; }
  var DATA = JSON.parse(document.getElementById("momaslope-data").textContent);
  function bytes(text) {
    var binary = atob(text), out = new Uint8Array(binary.length);
    for (var i = 0; i < binary.length; i++) out[i] = binary.charCodeAt(i);
    return out;
  }
  function floats(text) { return new Float64Array(bytes(text).buffer); }
  var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
  viewer.set_property(["Grid"], "visible", false);
  viewer.set_property(["Axes"], "visible", false);
  viewer.set_property(["Background"], "top_color", [0.96, 0.97, 0.99]);
  viewer.set_property(["Background"], "bottom_color", [0.80, 0.84, 0.89]);
  function inflate(data) {  // the gzip'd command stream (DecompressionStream: Chrome 80, Firefox 113, Safari 16.4)
    if (typeof DecompressionStream === "undefined") {
      throw new Error("this browser cannot decompress the scene (no DecompressionStream): use a current browser");
    }
    var stream = new Blob([data]).stream().pipeThrough(new DecompressionStream("gzip"));
    return new Response(stream).arrayBuffer().then(function (buffer) { return new Uint8Array(buffer); });
  }
  function load(stream) {
    var view = new DataView(stream.buffer, stream.byteOffset, stream.byteLength), offset = 0;
    while (offset < stream.length) {
      var size = view.getUint32(offset, true);
      offset += 4;
      viewer.handle_command_bytearray(stream.subarray(offset, offset + size));
      offset += size;
    }
    start();
  }
  if (DATA.commands_gzip) inflate(bytes(DATA.commands)).then(load);  // with meshes: a few MB, gzip'd
  else load(bytes(DATA.commands));

  function start() {
    function toThree(p) { return [p[0], p[2], -p[1]]; }  // meshcat's scene is Z-up inside a Y-up world
    var camera = viewer.camera, target = toThree(DATA.camera.target), eye = toThree(DATA.camera.position);
    camera.fov = 40;
    camera.position.set(eye[0], eye[1], eye[2]);
    viewer.controls.target.set(target[0], target[1], target[2]);
    viewer.controls.update();

    function split(path) { return path.split("/").filter(function (s) { return s.length > 0; }); }
    var nodes = DATA.nodes.map(function (item) {
      return { node: viewer.scene_tree.find(split(item.path)), matrices: new Float32Array(bytes(item.matrices).buffer),
               visible: item.visible === null ? null : bytes(item.visible) };
    });
    var count = DATA.count, times = floats(DATA.times), error = floats(DATA.position_error_mm);
    var force = floats(DATA.extras.force_n);
    var trace = viewer.scene_tree.find(["momaslope", "paths", "trace", "<object>"]).object.geometry;
    var perSegment = DATA.extras.trace_indices_per_frame;
    var support = null, rgb = null, normals = null, margin = null;
    if (DATA.contacts) {
      support = viewer.scene_tree.find(["momaslope", "robot", "platform", "support", "<object>"]).object.material;
      rgb = floats(DATA.extras.support_rgb);
      normals = floats(DATA.extras.normal_forces_n);
      margin = floats(DATA.extras.zmp_margin_m);
    }
    var legend = [["#e8590c", "end-effector and its trace"], ["#1a9e3f", "desired path"], ["#d6336c", "F_ext"]];
    if (DATA.contacts) legend.push(["#5f3dc4", "normal forces"], ["#2f9e44", "support triangle (colour: ZMP margin)"]);
    document.getElementById("legend").innerHTML = legend.map(function (item) {
      return '<span><i style="background:' + item[0] + '"></i>' + item[1] + "</span>"; }).join("");

    var readout = document.getElementById("readout"), slider = document.getElementById("slider");
    var button = document.getElementById("play"), speedSelect = document.getElementById("speed");
    slider.max = String(count - 1);
    var current = -1;
    function show(k) {
      k = Math.max(0, Math.min(count - 1, k));
      for (var i = 0; i < nodes.length; i++) {
        var item = nodes[i];
        item.node.set_transform(item.matrices.subarray(16 * k, 16 * k + 16));
        if (item.visible !== null) item.node.object.visible = item.visible[k] === 1;
      }
      trace.setDrawRange(0, perSegment * k);
      var lines = "t = " + times[k].toFixed(2) + " s / " + times[count - 1].toFixed(2) + " s   slope " +
        DATA.slope_deg + "\u00b0\n|e_p| = " + error[k].toFixed(3) + " mm   |F_ext| = " + force[k].toFixed(1) + " N";
      if (DATA.contacts) {
        support.color.setRGB(rgb[3 * k], rgb[3 * k + 1], rgb[3 * k + 2]);
        lines += "\nN = " + normals[3 * k].toFixed(1) + ", " + normals[3 * k + 1].toFixed(1) + ", " +
          normals[3 * k + 2].toFixed(1) + " N (left, right, caster)   ZMP margin " +
          (1000 * margin[k]).toFixed(1) + " mm";
      }
      readout.textContent = lines;
      slider.value = String(k);
      current = k;
      status.dataset.frame = String(k);
      viewer.set_dirty();
    }
    function frameAt(t) {  // the last frame at or before t
      var low = 0, high = count - 1;
      while (low < high) { var mid = (low + high + 1) >> 1; if (times[mid] <= t + 1e-9) low = mid; else high = mid - 1; }
      return low;
    }
    var playing = false, simTime = times[0], last = null, speed = DATA.speed;
    [0.1, 0.25, 0.5, 1, 2, 4].concat([speed]).filter(function (v, i, a) { return a.indexOf(v) === i; })
      .sort(function (a, b) { return a - b; }).forEach(function (value) {
        var option = document.createElement("option");
        option.value = String(value); option.textContent = value + "\u00d7";
        if (value === speed) option.selected = true;
        speedSelect.appendChild(option);
      });
    function setPlaying(on) {
      playing = on; last = null;
      button.innerHTML = on ? "&#10074;&#10074;" : "&#9654;";
      if (on && current >= count - 1) { simTime = times[0]; show(0); }
    }
    button.addEventListener("click", function () { setPlaying(!playing); });
    document.addEventListener("keydown", function (event) {
      if (event.code === "Space" && event.target === document.body) { event.preventDefault(); setPlaying(!playing); }
    });
    slider.addEventListener("input", function () { setPlaying(false); show(Number(slider.value));
                                                   simTime = times[current]; });
    speedSelect.addEventListener("change", function () { speed = Number(speedSelect.value); });
    function tick(now) {
      requestAnimationFrame(tick);
      if (!playing) return;
      if (last !== null) simTime += (now - last) / 1000 * speed;
      last = now;
      if (simTime >= times[count - 1]) { simTime = times[count - 1]; show(count - 1); setPlaying(false); return; }
      var k = frameAt(simTime);
      if (k !== current) show(k);
    }
    var query = new URLSearchParams(window.location.search);
    if (query.has("speed")) { speed = Number(query.get("speed")); }
    if (query.get("robot") === "0") viewer.scene_tree.find(["momaslope", "robot"]).object.visible = false;
    if (query.has("t")) { simTime = Number(query.get("t")); show(frameAt(simTime)); setPlaying(false); }
    else { show(0); setPlaying(query.get("play") !== "0"); }
    if (query.get("probe") === "1") {  // for checks: each mesh's vertex bounds in frame B (Z up), as placed
      var THREE = MeshCat.THREE, root = viewer.scene_tree.object, toBase = new THREE.Matrix4();
      var point = new THREE.Vector3(), probe = {};
      root.updateMatrixWorld(true);
      toBase.copy(root.matrixWorld).invert();
      DATA.meshes.forEach(function (item) {
        var path = item.path, object = viewer.scene_tree.find(split(path).concat(["<object>"])).object;
        var matrix = new THREE.Matrix4().multiplyMatrices(toBase, object.matrixWorld);
        var position = object.geometry.attributes.position, low = [Infinity, Infinity, Infinity];
        var high = [-Infinity, -Infinity, -Infinity];
        for (var i = 0; i < position.count; i++) {
          point.fromBufferAttribute(position, i).applyMatrix4(matrix);
          var xyz = [point.x, point.y, point.z];
          for (var a = 0; a < 3; a++) { low[a] = Math.min(low[a], xyz[a]); high[a] = Math.max(high[a], xyz[a]); }
        }
        probe[path] = { low: low, high: high, count: position.count, matrix: Array.from(matrix.elements) };
      });
      document.getElementById("probe").textContent = JSON.stringify(probe);
    }
    requestAnimationFrame(tick);
    if (status.className !== "error") status.textContent = "ready: " + count + " frames";
  }
})();
