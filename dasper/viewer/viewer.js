/* dasper's 3D view of the printed parts: plain WebGL 1, no library, no network.

   The page holds the parts as JSON in <script type="application/json" id="dasper-parts">:
   {"parts": [{name, label, colour: [r, g, b] 0..1, triangles, lo: [x, y, z] mm,
   step: [x, y, z] mm per unit, positions: base64 uint16 x y z (little-endian),
   indices: base64 uint16 or uint32 (index_bytes 2 or 4), placements: {layout: 16 numbers,
   a column-major 4x4 matrix from the part's coordinates to the scene's, mm}}],
   "layouts": [[key, label], ...], "grid_mm": 10}.
   DasperViewer.start(element) draws them into `element` with a tool bar: one check box per
   part, the layouts, the grid, "fit". Mouse: drag rotates, shift-drag or right-drag pans,
   the wheel zooms, a double click fits; touch: one finger rotates, two pinch. The state, for
   tests: window.dasperViewer (parts, triangles, frames drawn, camera, error). */
(function () {
  "use strict";

  var FOV = 22 * Math.PI / 180;
  var BACKGROUND = [0.96, 0.965, 0.975];

  function decode(b64) {
    var s = atob(b64), n = s.length, out = new Uint8Array(n);
    for (var i = 0; i < n; i++) { out[i] = s.charCodeAt(i); }
    return out;
  }

  // 4x4 matrices, column-major (m[column * 4 + row]), as WebGL takes them
  function multiply(a, b) {
    var o = new Float32Array(16);
    for (var c = 0; c < 4; c++) {
      for (var r = 0; r < 4; r++) {
        var s = 0;
        for (var k = 0; k < 4; k++) { s += a[k * 4 + r] * b[c * 4 + k]; }
        o[c * 4 + r] = s;
      }
    }
    return o;
  }

  function perspective(fovy, aspect, near, far) {
    var f = 1 / Math.tan(fovy / 2), o = new Float32Array(16);
    o[0] = f / aspect; o[5] = f; o[10] = (far + near) / (near - far); o[11] = -1;
    o[14] = 2 * far * near / (near - far);
    return o;
  }

  function sub(a, b) { return [a[0] - b[0], a[1] - b[1], a[2] - b[2]]; }
  function cross(a, b) {
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
  }
  function dot(a, b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
  function normalize(a) {
    var n = Math.sqrt(dot(a, a)) || 1;
    return [a[0] / n, a[1] / n, a[2] / n];
  }

  function lookAt(eye, at, up) {
    var z = normalize(sub(eye, at)), x = normalize(cross(up, z)), y = cross(z, x);
    return new Float32Array([x[0], y[0], z[0], 0, x[1], y[1], z[1], 0, x[2], y[2], z[2], 0,
      -dot(x, eye), -dot(y, eye), -dot(z, eye), 1]);
  }

  function apply(m, p) {
    return [m[0] * p[0] + m[4] * p[1] + m[8] * p[2] + m[12],
      m[1] * p[0] + m[5] * p[1] + m[9] * p[2] + m[13],
      m[2] * p[0] + m[6] * p[1] + m[10] * p[2] + m[14]];
  }

  // one vertex per triangle corner with the triangle's normal: flat shading in WebGL 1
  function expand(part) {
    var q = new Uint16Array(decode(part.positions).buffer);
    var raw = decode(part.indices).buffer;
    var idx = part.index_bytes === 4 ? new Uint32Array(raw) : new Uint16Array(raw);
    var lo = part.lo, st = part.step, nt = idx.length / 3;
    var pos = new Float32Array(nt * 9), nrm = new Float32Array(nt * 9);
    var corner = [[0, 0, 0], [0, 0, 0], [0, 0, 0]];
    for (var t = 0; t < nt; t++) {
      for (var c = 0; c < 3; c++) {
        var v = idx[t * 3 + c] * 3, p = corner[c];
        p[0] = lo[0] + q[v] * st[0]; p[1] = lo[1] + q[v + 1] * st[1];
        p[2] = lo[2] + q[v + 2] * st[2];
        pos.set(p, t * 9 + c * 3);
      }
      var n = normalize(cross(sub(corner[1], corner[0]), sub(corner[2], corner[0])));
      for (c = 0; c < 3; c++) { nrm.set(n, t * 9 + c * 3); }
    }
    var hi = [lo[0] + 65535 * st[0], lo[1] + 65535 * st[1], lo[2] + 65535 * st[2]];
    return {position: pos, normal: nrm, count: nt * 3, lo: lo, hi: hi};
  }

  var VERTEX = [
    "attribute vec3 aPos;", "attribute vec3 aNormal;",
    "uniform mat4 uModel;", "uniform mat4 uViewProj;",
    "varying vec3 vNormal;", "varying vec3 vWorld;",
    "void main() {",
    "  vec4 w = uModel * vec4(aPos, 1.0);",
    "  vWorld = w.xyz;",
    "  vNormal = (uModel * vec4(aNormal, 0.0)).xyz;",  // placements are rigid motions
    "  gl_Position = uViewProj * w;",
    "}"].join("\n");
  var FRAGMENT = [
    "precision highp float;",
    "uniform vec3 uColour;", "uniform vec3 uEye;", "uniform float uLit;",
    "varying vec3 vNormal;", "varying vec3 vWorld;",
    "void main() {",
    "  if (uLit < 0.5) { gl_FragColor = vec4(uColour, 1.0); return; }",
    "  vec3 v = normalize(uEye - vWorld);",
    "  vec3 n = normalize(vNormal);",
    "  if (dot(n, v) < 0.0) { n = -n; }",  // two-sided: a cut-open view shows inner faces
    "  vec3 key = normalize(v + vec3(0.0, 0.0, 0.7));",
    "  float d = max(dot(n, key), 0.0);",
    "  float s = pow(max(dot(n, normalize(key + v)), 0.0), 32.0);",
    "  gl_FragColor = vec4(uColour * (0.32 + 0.68 * d) + vec3(0.12 * s), 1.0);",
    "}"].join("\n");

  function compile(gl, kind, text) {
    var s = gl.createShader(kind);
    gl.shaderSource(s, text);
    gl.compileShader(s);
    if (!gl.getShaderParameter(s, gl.COMPILE_STATUS)) {
      throw new Error("shader: " + gl.getShaderInfoLog(s));
    }
    return s;
  }

  function program(gl) {
    var p = gl.createProgram();
    gl.attachShader(p, compile(gl, gl.VERTEX_SHADER, VERTEX));
    gl.attachShader(p, compile(gl, gl.FRAGMENT_SHADER, FRAGMENT));
    gl.linkProgram(p);
    if (!gl.getProgramParameter(p, gl.LINK_STATUS)) {
      throw new Error("program: " + gl.getProgramInfoLog(p));
    }
    var u = {};
    ["uModel", "uViewProj", "uColour", "uEye", "uLit"].forEach(function (k) {
      u[k] = gl.getUniformLocation(p, k);
    });
    return {id: p, pos: gl.getAttribLocation(p, "aPos"),
      normal: gl.getAttribLocation(p, "aNormal"), u: u};
  }

  function element(tag, attrs, text) {
    var e = document.createElement(tag);
    Object.keys(attrs || {}).forEach(function (k) { e.setAttribute(k, attrs[k]); });
    if (text) { e.textContent = text; }
    return e;
  }

  function hex(c) {
    return "#" + c.map(function (x) {
      return ("0" + Math.round(255 * x).toString(16)).slice(-2);
    }).join("");
  }

  function start(root) {
    var state = {parts: [], triangles: 0, frames: 0, error: null};
    window.dasperViewer = state;
    var source = document.getElementById("dasper-parts");
    var data = source ? JSON.parse(source.textContent) : {parts: []};
    var layouts = data.layouts || [["print", "print layout"]];
    var bar = element("div", {"class": "dv-bar"});
    var canvas = element("canvas", {"class": "dv-canvas", "aria-label":
      "the printed parts in 3D: drag to rotate, wheel to zoom"});
    var note = element("div", {"class": "dv-note"});
    root.appendChild(bar);
    root.appendChild(canvas);
    root.appendChild(note);
    var gl = canvas.getContext("webgl", {antialias: true}) ||
      canvas.getContext("experimental-webgl");
    if (!gl) {
      state.error = "no WebGL";
      note.textContent = "This browser shows no WebGL, so no 3D view: parts.png shows the " +
        "parts; the print files are beside this page.";
      return state;
    }
    if (!data.parts.length) {
      state.error = "no parts";
      note.textContent = "No printed parts in this report.";
    }
    var prog = program(gl);
    var layout = layouts[0][0];
    var parts = data.parts.map(function (p) {
      var m = expand(p);
      var buf = {pos: gl.createBuffer(), normal: gl.createBuffer()};
      gl.bindBuffer(gl.ARRAY_BUFFER, buf.pos);
      gl.bufferData(gl.ARRAY_BUFFER, m.position, gl.STATIC_DRAW);
      gl.bindBuffer(gl.ARRAY_BUFFER, buf.normal);
      gl.bufferData(gl.ARRAY_BUFFER, m.normal, gl.STATIC_DRAW);
      state.triangles += m.count / 3;
      state.parts.push(p.name);
      return {info: p, buf: buf, count: m.count, lo: m.lo, hi: m.hi, visible: true};
    });
    var grid = {buf: gl.createBuffer(), count: 0, visible: true};
    var cam = {az: -60 * Math.PI / 180, el: 20 * Math.PI / 180, dist: 100,
      target: [0, 0, 0], radius: 50};
    state.camera = cam;

    // the corners of a part's box in the scene, under the current layout
    function corners(p) {
      var m = p.info.placements[layout], out = [];
      for (var i = 0; i < 8; i++) {
        out.push(apply(m, [i & 1 ? p.hi[0] : p.lo[0], i & 2 ? p.hi[1] : p.lo[1],
          i & 4 ? p.hi[2] : p.lo[2]]));
      }
      return out;
    }

    function bounds(only) {
      var lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
      parts.forEach(function (p) {
        if (only && !p.visible) { return; }
        corners(p).forEach(function (c) {
          for (var k = 0; k < 3; k++) {
            lo[k] = Math.min(lo[k], c[k]); hi[k] = Math.max(hi[k], c[k]);
          }
        });
      });
      return lo[0] <= hi[0] ? {lo: lo, hi: hi} : null;
    }

    function makeGrid() {  // a square grid under every part of the layout, on its floor
      var b = bounds(false), step = data.grid_mm || 10, lines = [];
      if (b) {
        var x0 = Math.floor(b.lo[0] / step - 1) * step, x1 = Math.ceil(b.hi[0] / step + 1) * step;
        var y0 = Math.floor(b.lo[1] / step - 1) * step, y1 = Math.ceil(b.hi[1] / step + 1) * step;
        var z = b.lo[2] - 0.01;
        for (var x = x0; x <= x1 + 1e-9; x += step) { lines.push(x, y0, z, x, y1, z); }
        for (var y = y0; y <= y1 + 1e-9; y += step) { lines.push(x0, y, z, x1, y, z); }
      }
      gl.bindBuffer(gl.ARRAY_BUFFER, grid.buf);
      gl.bufferData(gl.ARRAY_BUFFER, new Float32Array(lines), gl.STATIC_DRAW);
      grid.count = lines.length / 3;
    }

    // the camera's distance at which every corner of the visible parts' box is in the picture
    function fit() {
      var b = bounds(true) || bounds(false);
      if (!b) { return; }
      cam.target = [(b.lo[0] + b.hi[0]) / 2, (b.lo[1] + b.hi[1]) / 2, (b.lo[2] + b.hi[2]) / 2];
      cam.radius = Math.max(0.5 * Math.sqrt(dot(sub(b.hi, b.lo), sub(b.hi, b.lo))), 1);
      var aspect = Math.max(canvas.clientWidth / Math.max(canvas.clientHeight, 1), 0.2);
      var ty = Math.tan(FOV / 2), tx = ty * aspect, c = Math.cos(cam.el);
      var back = [c * Math.cos(cam.az), c * Math.sin(cam.az), Math.sin(cam.el)];
      var right = normalize(cross([0, 0, 1], back)), up = cross(back, right), dist = 0;
      for (var i = 0; i < 8; i++) {
        var p = sub([i & 1 ? b.hi[0] : b.lo[0], i & 2 ? b.hi[1] : b.lo[1],
          i & 4 ? b.hi[2] : b.lo[2]], cam.target);
        dist = Math.max(dist, dot(p, back) + Math.abs(dot(p, right)) / tx,
          dot(p, back) + Math.abs(dot(p, up)) / ty);
      }
      cam.dist = 1.08 * dist;
    }

    function eye() {
      var c = Math.cos(cam.el);
      return [cam.target[0] + cam.dist * c * Math.cos(cam.az),
        cam.target[1] + cam.dist * c * Math.sin(cam.az),
        cam.target[2] + cam.dist * Math.sin(cam.el)];
    }

    var pending = false;
    function render() {
      pending = false;
      var dpr = window.devicePixelRatio || 1;
      var w = Math.max(1, Math.round(canvas.clientWidth * dpr));
      var h = Math.max(1, Math.round(canvas.clientHeight * dpr));
      if (canvas.width !== w || canvas.height !== h) { canvas.width = w; canvas.height = h; }
      gl.viewport(0, 0, w, h);
      gl.clearColor(BACKGROUND[0], BACKGROUND[1], BACKGROUND[2], 1);
      gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
      gl.enable(gl.DEPTH_TEST);
      gl.useProgram(prog.id);
      var e = eye();
      var near = Math.max(cam.dist - 2 * cam.radius, cam.dist * 0.01, 0.01);
      var far = cam.dist + 4 * cam.radius;
      var vp = multiply(perspective(FOV, w / h, near, far), lookAt(e, cam.target, [0, 0, 1]));
      gl.uniformMatrix4fv(prog.u.uViewProj, false, vp);
      gl.uniform3fv(prog.u.uEye, e);
      if (grid.visible && grid.count) {
        gl.uniformMatrix4fv(prog.u.uModel, false, new Float32Array(
          [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]));
        gl.uniform1f(prog.u.uLit, 0);
        gl.uniform3fv(prog.u.uColour, [0.78, 0.8, 0.83]);
        gl.bindBuffer(gl.ARRAY_BUFFER, grid.buf);
        gl.enableVertexAttribArray(prog.pos);
        gl.vertexAttribPointer(prog.pos, 3, gl.FLOAT, false, 0, 0);
        gl.disableVertexAttribArray(prog.normal);
        gl.vertexAttrib3f(prog.normal, 0, 0, 1);
        gl.drawArrays(gl.LINES, 0, grid.count);
      }
      gl.uniform1f(prog.u.uLit, 1);
      parts.forEach(function (p) {
        if (!p.visible) { return; }
        gl.uniformMatrix4fv(prog.u.uModel, false, new Float32Array(p.info.placements[layout]));
        gl.uniform3fv(prog.u.uColour, p.info.colour);
        gl.bindBuffer(gl.ARRAY_BUFFER, p.buf.pos);
        gl.enableVertexAttribArray(prog.pos);
        gl.vertexAttribPointer(prog.pos, 3, gl.FLOAT, false, 0, 0);
        gl.bindBuffer(gl.ARRAY_BUFFER, p.buf.normal);
        gl.enableVertexAttribArray(prog.normal);
        gl.vertexAttribPointer(prog.normal, 3, gl.FLOAT, false, 0, 0);
        gl.drawArrays(gl.TRIANGLES, 0, p.count);
      });
      state.frames += 1;
    }
    function redraw() {
      if (!pending) { pending = true; window.requestAnimationFrame(render); }
    }

    // the tool bar: the parts, the layouts, the grid, fit
    parts.forEach(function (p) {
      var label = element("label", {"class": "dv-part"});
      var box = element("input", {type: "checkbox", "data-part": p.info.name});
      box.checked = true;
      box.addEventListener("change", function () { p.visible = box.checked; redraw(); });
      var swatch = element("span", {"class": "dv-swatch"});
      swatch.style.background = hex(p.info.colour);
      label.appendChild(box);
      label.appendChild(swatch);
      label.appendChild(document.createTextNode(p.info.label));
      label.title = p.info.triangles + " triangles in this view";
      bar.appendChild(label);
    });
    if (layouts.length > 1) {
      var select = element("select", {"class": "dv-layout", "aria-label": "layout"});
      layouts.forEach(function (l) {
        var o = element("option", {value: l[0]}, l[1]);
        select.appendChild(o);
      });
      select.addEventListener("change", function () {
        layout = select.value; makeGrid(); fit(); redraw();
      });
      bar.appendChild(select);
    }
    var gridLabel = element("label", {"class": "dv-part"});
    var gridBox = element("input", {type: "checkbox"});
    gridBox.checked = true;
    gridBox.addEventListener("change", function () { grid.visible = gridBox.checked; redraw(); });
    gridLabel.appendChild(gridBox);
    gridLabel.appendChild(document.createTextNode("grid " + (data.grid_mm || 10) + " mm"));
    bar.appendChild(gridLabel);
    var fitButton = element("button", {type: "button"}, "fit");
    fitButton.addEventListener("click", function () { fit(); redraw(); });
    bar.appendChild(fitButton);
    if (!state.error) {
      note.textContent = "drag: rotate; shift-drag or right-drag: pan; wheel or pinch: " +
        "zoom; double click: fit";
    }

    // pointer input: rotate, pan, pinch
    var pointers = {}, lastPinch = 0;
    function pan(dx, dy) {
      var scale = 2 * cam.dist * Math.tan(FOV / 2) / Math.max(canvas.clientHeight, 1);
      var fwd = normalize(sub(cam.target, eye()));
      var right = normalize(cross(fwd, [0, 0, 1])), up = cross(right, fwd);
      for (var k = 0; k < 3; k++) {
        cam.target[k] += (-dx * right[k] + dy * up[k]) * scale;
      }
    }
    canvas.addEventListener("contextmenu", function (ev) { ev.preventDefault(); });
    canvas.addEventListener("pointerdown", function (ev) {
      try { canvas.setPointerCapture(ev.pointerId); } catch (e) { /* a synthetic event */ }
      pointers[ev.pointerId] = {x: ev.clientX, y: ev.clientY,
        pan: ev.button === 2 || ev.shiftKey};
    });
    canvas.addEventListener("pointermove", function (ev) {
      var p = pointers[ev.pointerId];
      if (!p) { return; }
      var dx = ev.clientX - p.x, dy = ev.clientY - p.y, ids = Object.keys(pointers);
      p.x = ev.clientX; p.y = ev.clientY;
      if (ids.length === 2) {
        var a = pointers[ids[0]], b = pointers[ids[1]];
        var d = Math.hypot(a.x - b.x, a.y - b.y);
        if (lastPinch) { cam.dist *= lastPinch / Math.max(d, 1); }
        lastPinch = d;
      } else if (p.pan) {
        pan(dx, dy);
      } else {
        cam.az -= dx * 0.01;
        cam.el = Math.max(-1.55, Math.min(1.55, cam.el + dy * 0.01));
      }
      redraw();
    });
    function release(ev) { delete pointers[ev.pointerId]; lastPinch = 0; }
    canvas.addEventListener("pointerup", release);
    canvas.addEventListener("pointercancel", release);
    canvas.addEventListener("wheel", function (ev) {
      ev.preventDefault();
      cam.dist *= Math.exp(Math.max(-1, Math.min(1, ev.deltaY * 0.002)));
      redraw();
    }, {passive: false});
    canvas.addEventListener("dblclick", function () { fit(); redraw(); });
    window.addEventListener("resize", redraw);

    makeGrid();
    fit();
    render();
    return state;
  }

  window.DasperViewer = {start: start};
}());
