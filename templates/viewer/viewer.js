(function () {
  "use strict";
  var root = document.currentScript.parentElement;
  var data = JSON.parse(root.querySelector(".bt-data").textContent);
  if (!data.runs.length) { return; }
  root.hidden = false;
  var COLOURS = ["#1565c0", "#2e7d32", "#ef6c00", "#6a1b9a"];
  var TIP = "#ff00ff";  // the tip marker: a colour drawn nowhere else (the tests find it)
  var EVENT_COLOURS = {speed: "#c62828", accel: "#f9a825", stop: "#37474f",
                       deviated: "#d81b60"};
  var side = root.querySelector(".bt-side"), plan = root.querySelector(".bt-plan");
  var plots = root.querySelector(".bt-plots"), slider = root.querySelector(".bt-slider");
  var timeText = root.querySelector(".bt-time"), runSelect = root.querySelector(".bt-run");
  var playButton = root.querySelector(".bt-play"), speedSelect = root.querySelector(".bt-speed");
  var state = {run: 0, frame: 0, playing: false, startWall: 0, startT: 0};
  data.runs.forEach(function (run, i) {
    var o = document.createElement("option");
    o.value = String(i); o.textContent = run.label; runSelect.appendChild(o);
  });
  var ws = data.workspace;
  // side view: one metre is the same number of pixels along r and z
  var box = {r0: ws.r[0], r1: ws.r[1], z0: ws.z[0], z1: ws.z[1]};
  var margin = 14;
  // the side view as wide as the workspace needs at the canvas's height (at most 720 px)
  side.width = Math.round(Math.min(720, 2 * margin + (box.r1 - box.r0) *
                                   (side.height - 2 * margin) / (box.z1 - box.z0)));
  var sideScale = Math.min((side.width - 2 * margin) / (box.r1 - box.r0),
                           (side.height - 2 * margin) / (box.z1 - box.z0));
  function toPixel(r, z) {
    return [margin + (r - box.r0) * sideScale, side.height - margin - (z - box.z0) * sideScale];
  }
  var planReach = ws.reach * 1.08;
  var planScale = (plan.width / 2 - margin) / planReach;
  function toPlan(x, y) {
    return [plan.width / 2 + x * planScale, plan.height / 2 - y * planScale];
  }
  var workspaceImage = (function () {
    var c = document.createElement("canvas");
    c.width = side.width; c.height = side.height;
    var g = c.getContext("2d"), nr = ws.rows[0].length, nz = ws.rows.length;
    var dr = (box.r1 - box.r0) / (nr - 1), dz = (box.z1 - box.z0) / (nz - 1);
    g.fillStyle = "#e8eef5";
    for (var j = 0; j < nz; j++) {
      for (var i = 0; i < nr; i++) {
        if (ws.rows[j].charAt(i) === "1") {
          var p = toPixel(box.r0 + (i - 0.5) * dr, box.z0 + (j + 0.5) * dz);
          g.fillRect(p[0], p[1], dr * sideScale + 1, dz * sideScale + 1);
        }
      }
    }
    g.strokeStyle = "#90a4ae"; g.setLineDash([4, 3]);
    data.zones.forEach(function (zone) {
      var c0 = toPixel(zone.r, zone.z);
      [zone.rho_min, zone.rho_max].forEach(function (rho) {
        g.beginPath();
        if (zone.half === "upper") { g.arc(c0[0], c0[1], rho * sideScale, Math.PI, 2 * Math.PI); }
        else { g.arc(c0[0], c0[1], rho * sideScale, 0, Math.PI); }
        g.stroke();
      });
    });
    g.setLineDash([]);
    return c;
  })();
  function current() { return data.runs[state.run]; }
  function point(run, name, k) {
    var i = ["pivot", "jib_joint", "extension_root", "extension_end", "tip"].indexOf(name);
    return [run.points[i][2 * k], run.points[i][2 * k + 1]];
  }
  function drawSide() {
    var run = current(), k = state.frame, g = side.getContext("2d");
    g.clearRect(0, 0, side.width, side.height);
    g.drawImage(workspaceImage, 0, 0);
    var origin = toPixel(0, 0);
    g.strokeStyle = "#b0bec5"; g.lineWidth = 1;
    g.beginPath(); g.moveTo(0, origin[1]); g.lineTo(side.width, origin[1]); g.stroke();
    // the tip's path so far
    g.strokeStyle = "rgba(96,125,139,0.55)"; g.beginPath();
    for (var j = 0; j <= k; j++) {
      var q = toPixel(run.tip[0][j], run.tip[1][j]);
      if (j === 0) { g.moveTo(q[0], q[1]); } else { g.lineTo(q[0], q[1]); }
    }
    g.stroke();
    var sat = run.sat[k];
    var pivot = point(run, "pivot", k), knuckle = point(run, "jib_joint", k);
    var rootP = point(run, "extension_root", k), end = point(run, "extension_end", k);
    var tip = [run.tip[0][k], run.tip[1][k]];
    function segment(a, b, colour, width) {
      var p = toPixel(a[0], a[1]), q2 = toPixel(b[0], b[1]);
      g.strokeStyle = colour; g.lineWidth = width; g.lineCap = "round";
      g.beginPath(); g.moveTo(p[0], p[1]); g.lineTo(q2[0], q2[1]); g.stroke();
    }
    segment([0, 0], [data.column[0], 0], "#455a64", 5);
    segment([data.column[0], 0], pivot, "#455a64", 5);
    segment(pivot, knuckle, (sat & 2) ? "#c62828" : "#546e7a", 4);
    segment(knuckle, rootP, (sat & 4) ? "#c62828" : "#607d8b", 3.5);
    segment(rootP, end, (sat & 8) ? "#c62828" : COLOURS[3], 3);
    segment(end, tip, "#78909c", 1.5);
    Object.keys(run.cylinders || {}).forEach(function (name) {
      var c = run.cylinders[name];  // base pin, rod pin per frame
      segment([c[4 * k], c[4 * k + 1]], [c[4 * k + 2], c[4 * k + 3]], "#8d6e63", 2.5);
    });
    var tp = toPixel(tip[0], tip[1]);
    if (run.deviated[k]) {
      g.strokeStyle = "#d81b60"; g.lineWidth = 2;
      g.beginPath(); g.arc(tp[0], tp[1], 9, 0, 2 * Math.PI); g.stroke();
    }
    g.fillStyle = TIP; g.beginPath(); g.arc(tp[0], tp[1], 3.5, 0, 2 * Math.PI); g.fill();
    if (run.ghost) { drawGhostSide(g, run.ghost, run.t[k]); }
    g.fillStyle = "#263238"; g.font = "12px sans-serif";
    g.fillText("side view (r, z)" + (run.ghost ? "; dashed: " + run.ghost.name : ""), 8, 14);
  }
  function ghostFrame(ghost, t) {
    var ts = ghost.t, lo = 0, hi = ts.length - 1;
    if (t <= ts[0]) { return 0; }
    if (t >= ts[hi]) { return hi; }
    while (hi - lo > 1) { var m = (lo + hi) >> 1; if (ts[m] <= t) { lo = m; } else { hi = m; } }
    return (t - ts[lo] <= ts[hi] - t) ? lo : hi;
  }
  function drawGhostSide(g, ghost, t) {
    // the other variant's crane at the same time, dashed (report A B)
    var k = ghostFrame(ghost, t), pts = [[0, 0], [data.column[0], 0]];
    for (var i = 0; i < 4; i++) { pts.push([ghost.points[i][2 * k], ghost.points[i][2 * k + 1]]); }
    pts.push([ghost.tip[0][k], ghost.tip[1][k]]);
    g.strokeStyle = "rgba(230,81,0,0.85)"; g.lineWidth = 2.5; g.setLineDash([6, 4]);
    g.beginPath();
    pts.forEach(function (p, j) {
      var q = toPixel(p[0], p[1]);
      if (j === 0) { g.moveTo(q[0], q[1]); } else { g.lineTo(q[0], q[1]); }
    });
    g.stroke(); g.setLineDash([]);
  }
  function drawPlan() {
    var run = current(), k = state.frame, g = plan.getContext("2d");
    g.clearRect(0, 0, plan.width, plan.height);
    var c = toPlan(0, 0);
    g.strokeStyle = "#cfd8dc"; g.lineWidth = 1;
    g.beginPath(); g.arc(c[0], c[1], ws.reach * planScale, 0, 2 * Math.PI); g.stroke();
    g.strokeStyle = "rgba(96,125,139,0.55)"; g.beginPath();
    for (var j = 0; j <= k; j++) {
      var q = toPlan(run.plan[2 * j], run.plan[2 * j + 1]);
      if (j === 0) { g.moveTo(q[0], q[1]); } else { g.lineTo(q[0], q[1]); }
    }
    g.stroke();
    var p = toPlan(run.plan[2 * k], run.plan[2 * k + 1]);
    g.strokeStyle = (run.sat[k] & 1) ? "#c62828" : "#546e7a"; g.lineWidth = 4;
    g.beginPath(); g.moveTo(c[0], c[1]); g.lineTo(p[0], p[1]); g.stroke();
    if (run.ghost) {
      var kg = ghostFrame(run.ghost, run.t[k]);
      var pg = toPlan(run.ghost.plan[2 * kg], run.ghost.plan[2 * kg + 1]);
      g.strokeStyle = "rgba(230,81,0,0.85)"; g.lineWidth = 2.5; g.setLineDash([6, 4]);
      g.beginPath(); g.moveTo(c[0], c[1]); g.lineTo(pg[0], pg[1]); g.stroke(); g.setLineDash([]);
    }
    g.fillStyle = "#263238"; g.beginPath(); g.arc(c[0], c[1], 4, 0, 2 * Math.PI); g.fill();
    g.font = "12px sans-serif"; g.fillText("plan view", 8, 14);
  }
  var plotBox = {left: 56, right: 12, top: 10, lanes: 5, lane: 56, events: 48};
  function plotX(t) {
    var run = current();
    var width = plots.width - plotBox.left - plotBox.right;
    return plotBox.left + (run.duration > 0 ? t / run.duration : 0) * width;
  }
  function drawPlots() {
    var run = current(), g = plots.getContext("2d");
    g.clearRect(0, 0, plots.width, plots.height);
    g.font = "11px sans-serif";
    var names = data.joints.concat(["scale"]);
    for (var lane = 0; lane < plotBox.lanes; lane++) {
      var top = plotBox.top + lane * plotBox.lane, mid = top + plotBox.lane / 2;
      var half = plotBox.lane / 2 - 4;
      g.strokeStyle = "#eceff1"; g.lineWidth = 1;
      g.strokeRect(plotBox.left, top, plots.width - plotBox.left - plotBox.right, plotBox.lane - 2);
      g.fillStyle = "#455a64"; g.fillText(names[lane], 4, mid + 4);
      var series = lane < 4 ? [[run.cmd[lane], 1], [run.speed[lane], 2.2]] : [[run.scale, 2]];
      series.forEach(function (entry) {
        var values = entry[0];
        g.strokeStyle = lane < 4 ? COLOURS[lane] : "#37474f"; g.lineWidth = entry[1];
        g.beginPath();
        for (var j = 0; j < values.length; j++) {
          var x = plotX(run.t[j]);
          var y = lane < 4 ? mid - values[j] * half : top + plotBox.lane - 4 - values[j] * (plotBox.lane - 8);
          if (j === 0) { g.moveTo(x, y); } else { g.lineTo(x, y); }
        }
        g.stroke();
      });
    }
    var evTop = plotBox.top + plotBox.lanes * plotBox.lane + 4;
    var kinds = ["speed", "accel", "stop", "deviated"];
    kinds.forEach(function (kind, row) {
      var y = evTop + row * 11;
      g.fillStyle = "#455a64"; g.fillText(kind, 4, y + 9);
      run.events.forEach(function (e) {
        if (e.kind !== kind) { return; }
        var x0 = plotX(e.t0), x1 = Math.max(plotX(e.t1), x0 + 2);
        g.fillStyle = EVENT_COLOURS[kind]; g.fillRect(x0, y, x1 - x0, 9);
      });
    });
    (run.marks || []).forEach(function (m) {
      // the worst point of a motion gate on this run: a triangle above the plots, named
      var mx = plotX(m.t);
      g.fillStyle = "#b71c1c"; g.beginPath();
      g.moveTo(mx - 5, plotBox.top - 1); g.lineTo(mx + 5, plotBox.top - 1);
      g.lineTo(mx, plotBox.top + 8); g.fill();
      g.fillText(m.label + (m.joint ? " (" + m.joint + ")" : ""), mx + 6, plotBox.top + 8);
    });
    var x = plotX(run.t[state.frame]);
    g.strokeStyle = "#d32f2f"; g.lineWidth = 1;
    g.beginPath(); g.moveTo(x, plotBox.top); g.lineTo(x, plots.height - 4); g.stroke();
  }
  function draw() {
    var run = current();
    timeText.textContent = "t = " + run.t[state.frame].toFixed(3) + " s";
    drawSide(); drawPlan(); drawPlots();
  }
  function frameAt(t) {
    var ts = current().t, lo = 0, hi = ts.length - 1;
    if (t <= ts[0]) { return 0; }
    if (t >= ts[hi]) { return hi; }
    while (hi - lo > 1) { var m = (lo + hi) >> 1; if (ts[m] <= t) { lo = m; } else { hi = m; } }
    return (t - ts[lo] <= ts[hi] - t) ? lo : hi;
  }
  function setFrame(k) {
    var n = current().t.length;
    state.frame = Math.max(0, Math.min(n - 1, k));
    slider.value = String(state.frame);
    draw();
  }
  function selectRun(i) {
    state.run = i; runSelect.value = String(i);
    slider.max = String(current().t.length - 1);
    stop(); setFrame(0);
  }
  function tick(now) {
    if (!state.playing) { return; }
    var run = current(), rate = parseFloat(speedSelect.value);
    var t = state.startT + (now - state.startWall) / 1000 * rate;
    if (t >= run.duration) { setFrame(run.t.length - 1); stop(); return; }
    setFrame(frameAt(t));
    window.requestAnimationFrame(tick);
  }
  function play() {
    var run = current();
    if (state.frame >= run.t.length - 1) { setFrame(0); }
    state.playing = true; playButton.textContent = "pause";
    state.startWall = performance.now(); state.startT = run.t[state.frame];
    window.requestAnimationFrame(tick);
  }
  function stop() { state.playing = false; playButton.textContent = "play"; }
  playButton.addEventListener("click", function () { if (state.playing) { stop(); } else { play(); } });
  root.querySelector(".bt-back").addEventListener("click", function () { stop(); setFrame(state.frame - 1); });
  root.querySelector(".bt-fwd").addEventListener("click", function () { stop(); setFrame(state.frame + 1); });
  slider.addEventListener("input", function () { stop(); setFrame(parseInt(slider.value, 10)); });
  runSelect.addEventListener("change", function () { selectRun(parseInt(runSelect.value, 10)); });
  speedSelect.addEventListener("change", function () { if (state.playing) { play(); } });
  plots.addEventListener("mousemove", function (ev) {
    var rect = plots.getBoundingClientRect(), run = current();
    var x = (ev.clientX - rect.left) * plots.width / rect.width;
    var share = (x - plotBox.left) / (plots.width - plotBox.left - plotBox.right);
    stop(); setFrame(frameAt(Math.max(0, Math.min(1, share)) * run.duration));
  });
  root.querySelector(".bt-legend").textContent = "joints: " + data.joints.map(function (n, i) {
    return n + " (" + ["blue", "green", "orange", "purple"][i] + ")";
  }).join(", ") + "; events: speed limit, acceleration limit, position limit, off the line.";
  // for tests and scripts: the state, the time-to-frame lookup and the side view's transform
  root.boomtoolViewer = {
    state: state, data: data, setTime: function (t) { stop(); setFrame(frameAt(t)); },
    selectRun: selectRun, frameAt: frameAt, toPixel: toPixel, tipColour: TIP,
    time: function () { return current().t[state.frame]; }
  };
  selectRun(0);
})();
