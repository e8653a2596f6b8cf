// qpdw walk viewer: draws the frames embedded as JSON (sampled from the integrator's
// dense output; nothing is simulated here). URL hash: #t=1.5&speed=0.5&play
"use strict";
(function () {
  const D = JSON.parse(document.getElementById("walk-data").textContent);
  const C = {};
  D.columns.forEach((c, i) => (C[c] = i));
  const F = D.frames;
  const G = D.geometry;
  const T = D.end_time;
  const HOLD = 1.0; // seconds the end posture is held before looping
  const LEG = ["#1f5fa8", "#e07b1a"];
  const PUSH = "#c0182a";
  const $ = (id) => document.getElementById(id);

  // Camera: the hip's x averaged over +-0.5 s, so the walker visibly advances.
  const cam = new Float64Array(F.length);
  {
    let lo = 0, hi = 0, sum = 0;
    for (let i = 0; i < F.length; i++) {
      const t = F[i][C.t];
      while (hi < F.length && F[hi][C.t] <= t + 0.5) sum += F[hi++][C.hip_x];
      while (F[lo][C.t] < t - 0.5) sum -= F[lo++][C.hip_x];
      cam[i] = sum / (hi - lo);
    }
  }

  const state = { t: 0, playing: true, speed: D.speed, held: 0, last: null };

  // Largest i with F[i].t <= t.
  function index(t) {
    let lo = 0, hi = F.length - 1;
    if (t <= F[0][C.t]) return 0;
    if (t >= F[hi][C.t]) return hi;
    while (hi - lo > 1) {
      const mid = (lo + hi) >> 1;
      if (F[mid][C.t] <= t) lo = mid; else hi = mid;
    }
    return lo;
  }

  // The walker at time t, interpolated linearly between frames.
  function sample(t) {
    const i = index(t);
    const a = F[i];
    const b = F[Math.min(i + 1, F.length - 1)];
    const span = b[C.t] - a[C.t];
    const u = span > 0 ? Math.min(1, Math.max(0, (t - a[C.t]) / span)) : 0;
    const lerp = (c) => a[c] + u * (b[c] - a[c]);
    const camX = cam[i] + u * (cam[Math.min(i + 1, F.length - 1)] - cam[i]);
    return {
      t: t,
      step: u >= 1 ? b[C.step] : a[C.step],
      hip: [lerp(C.hip_x), lerp(C.hip_y)],
      thigh: [lerp(C.thigh_a), lerp(C.thigh_b)],
      shank: [lerp(C.shank_a), lerp(C.shank_b)],
      cam: camX,
    };
  }

  const along = (p, l, phi) => [p[0] + l * Math.sin(phi), p[1] - l * Math.cos(phi)];

  function drawLeg(ctx, s, leg) {
    const knee = along(s.hip, G.thigh, s.thigh[leg]);
    const ankle = along(knee, G.shank, s.shank[leg]);
    const centre = along(knee, G.shank - G.radius, s.shank[leg]);
    ctx.strokeStyle = LEG[leg];
    ctx.lineCap = "round";
    ctx.lineWidth = 0.02;
    ctx.beginPath(); ctx.moveTo(s.hip[0], s.hip[1]); ctx.lineTo(knee[0], knee[1]); ctx.stroke();
    ctx.lineWidth = 0.016;
    ctx.beginPath(); ctx.moveTo(knee[0], knee[1]); ctx.lineTo(ankle[0], ankle[1]); ctx.stroke();
    const down = s.shank[leg] - Math.PI / 2; // the sole faces e(phi)
    ctx.lineWidth = 0.01;
    ctx.beginPath(); ctx.arc(centre[0], centre[1], G.radius, down - 0.9, down + 0.9, false); ctx.stroke();
    ctx.fillStyle = "#fff"; ctx.lineWidth = 0.005;
    ctx.beginPath(); ctx.arc(knee[0], knee[1], 0.011, 0, 2 * Math.PI); ctx.fill(); ctx.stroke();
  }

  const pushing = (t) => D.pushes.some((p) => t >= p.start && t < p.end);

  function drawWalker(s) {
    const cv = $("walker"), ctx = cv.getContext("2d");
    const W = cv.width, H = cv.height;
    const k = H / (1.9 * (G.thigh + G.shank));
    ctx.setTransform(1, 0, 0, 1, 0, 0);
    ctx.fillStyle = "#fbfaf6"; ctx.fillRect(0, 0, W, H);
    ctx.save();
    ctx.translate(0.5 * W, 0.78 * H); ctx.scale(k, -k); ctx.rotate(-G.slope); ctx.translate(-s.cam, 0);
    const x0 = s.cam - W / k, x1 = s.cam + W / k;
    ctx.fillStyle = "#e6e1d3"; ctx.fillRect(x0, -0.4, x1 - x0, 0.4);
    ctx.strokeStyle = "#b9b09a"; ctx.lineWidth = 0.03;
    for (let x = Math.floor(x0 * 10) / 10; x < x1; x += 0.1) {
      ctx.beginPath(); ctx.moveTo(x, -0.04); ctx.lineTo(x + 0.02, -0.04); ctx.stroke();
    }
    ctx.strokeStyle = "#555"; ctx.lineWidth = 0.008;
    ctx.beginPath(); ctx.moveTo(x0, 0); ctx.lineTo(x1, 0); ctx.stroke();
    for (const m of D.steps) {
      if (m.t > s.t) break;
      ctx.fillStyle = m.stumble ? PUSH : "#7a6f55";
      ctx.beginPath(); ctx.moveTo(m.contact_x, 0); ctx.lineTo(m.contact_x - 0.03, -0.022);
      ctx.lineTo(m.contact_x + 0.03, -0.022); ctx.closePath(); ctx.fill();
    }
    drawLeg(ctx, s, 1);
    drawLeg(ctx, s, 0);
    ctx.fillStyle = "#333";
    ctx.beginPath(); ctx.arc(s.hip[0], s.hip[1], 0.034, 0, 2 * Math.PI); ctx.fill();
    if (pushing(s.t)) {
      ctx.strokeStyle = PUSH; ctx.lineWidth = 0.012;
      ctx.beginPath(); ctx.arc(s.hip[0], s.hip[1], 0.072, Math.PI * 0.2, Math.PI * 0.8); ctx.stroke();
    }
    ctx.restore();
    ctx.fillStyle = "#222"; ctx.font = "14px sans-serif";
    ctx.fillText("t = " + s.t.toFixed(3) + " s   step " + s.step + "   stance leg " + "AB"[s.step % 2], 12, 22);
    if (pushing(s.t)) { ctx.fillStyle = PUSH; ctx.fillText("push", 12, 42); }
    if (s.t >= T && D.outcome !== "max_steps") {
      ctx.fillStyle = PUSH; ctx.font = "bold 26px sans-serif"; ctx.textAlign = "right";
      ctx.fillText(D.outcome.replace(/_/g, " "), W - 14, 34); ctx.textAlign = "left";
    }
  }

  function drawTimeline(s) {
    const cv = $("timeline"), ctx = cv.getContext("2d");
    const W = cv.width, H = cv.height, X = (t) => (W - 2) * (T > 0 ? t / T : 0) + 1;
    ctx.clearRect(0, 0, W, H);
    ctx.fillStyle = "#eee"; ctx.fillRect(0, 8, W, H - 16);
    ctx.fillStyle = "rgba(224,123,26,0.7)";
    for (const p of D.pushes) ctx.fillRect(X(p.start), 4, Math.max(2, X(p.end) - X(p.start)), H - 8);
    for (const m of D.steps) {
      ctx.fillStyle = m.stumble ? PUSH : "#666";
      ctx.fillRect(X(m.t) - (m.stumble ? 1.5 : 0.5), m.stumble ? 0 : 8, m.stumble ? 3 : 1, m.stumble ? H : H - 16);
    }
    ctx.fillStyle = "#000"; ctx.fillRect(X(s.t) - 1, 0, 2, H);
  }

  // Return maps x_{n+1} against x_n of theta_n and omega_n; the current step highlighted.
  function drawReturn(s) {
    const cv = $("return"), ctx = cv.getContext("2d");
    const W = cv.width, H = cv.height;
    ctx.clearRect(0, 0, W, H);
    const panels = [["theta", "\u03b8\u2099 [rad]"], ["omega", "\u03c9\u2099 [rad/s]"]];
    panels.forEach(([key, label], p) => {
      const top = p * (H / 2), size = Math.min(W, H / 2) - 54, left = 46, y0 = top + 14;
      const v = D.steps.map((m) => m[key]);
      let lo = Math.min(...v), hi = Math.max(...v);
      const pad = 0.08 * (hi - lo || 1); lo -= pad; hi += pad;
      const X = (x) => left + size * (x - lo) / (hi - lo);
      const Y = (y) => y0 + size - size * (y - lo) / (hi - lo);
      ctx.strokeStyle = "#999"; ctx.lineWidth = 1; ctx.strokeRect(left, y0, size, size);
      ctx.setLineDash([4, 4]); ctx.beginPath(); ctx.moveTo(X(lo), Y(lo)); ctx.lineTo(X(hi), Y(hi)); ctx.stroke(); ctx.setLineDash([]);
      ctx.fillStyle = "#222"; ctx.font = "12px sans-serif";
      ctx.fillText(label.replace("\u2099", "\u2099\u208a\u2081") + " against " + label, left, y0 - 3);
      ctx.fillText(lo.toFixed(2), left - 4, y0 + size + 14); ctx.fillText(hi.toFixed(2), left + size - 26, y0 + size + 14);
      ctx.save(); ctx.translate(left - 6, y0 + size); ctx.rotate(-Math.PI / 2);
      ctx.fillText(lo.toFixed(2), 0, 0); ctx.fillText(hi.toFixed(2), size - 26, 0); ctx.restore();
      ctx.strokeStyle = "rgba(31,95,168,0.35)"; ctx.beginPath();
      for (let n = 0; n + 1 < v.length; n++) {
        if (n === 0) ctx.moveTo(X(v[0]), Y(v[1])); else ctx.lineTo(X(v[n]), Y(v[n + 1]));
      }
      ctx.stroke();
      for (let n = 0; n + 1 < v.length; n++) {
        const past = n + 1 <= s.step, m = D.steps[n], next = D.steps[n + 1];
        ctx.globalAlpha = past ? 1 : 0.25;
        ctx.fillStyle = m.pushed ? "#e07b1a" : "#1f5fa8";
        ctx.beginPath(); ctx.arc(X(v[n]), Y(v[n + 1]), m.pushed ? 4.5 : 3, 0, 2 * Math.PI); ctx.fill();
        if (next.stumble) {
          ctx.strokeStyle = PUSH; ctx.lineWidth = 2; const x = X(v[n]), y = Y(v[n + 1]);
          ctx.beginPath(); ctx.moveTo(x - 5, y - 5); ctx.lineTo(x + 5, y + 5); ctx.moveTo(x + 5, y - 5); ctx.lineTo(x - 5, y + 5); ctx.stroke();
        }
      }
      ctx.globalAlpha = 1;
      const c = Math.min(s.step, v.length - 1);
      if (c >= 1) {
        ctx.strokeStyle = "#000"; ctx.lineWidth = 2;
        ctx.beginPath(); ctx.arc(X(v[c - 1]), Y(v[c]), 8, 0, 2 * Math.PI); ctx.stroke();
      }
    });
  }

  function readout(s) {
    const m = D.steps[Math.min(s.step, D.steps.length - 1)];
    let text = "step " + m.n + ": \u03b8 = " + m.theta.toFixed(4) + " rad, \u03c9 = " + m.omega.toFixed(4) + " rad/s";
    if (m.pushed) text += " \u00b7 pushed";
    if (m.stumble) text += " \u00b7 stumble";
    if (s.t >= T) text += " \u00b7 end: " + D.outcome.replace(/_/g, " ");
    $("readout").textContent = text;
  }

  function draw() {
    const s = sample(state.t);
    drawWalker(s); drawTimeline(s); drawReturn(s); readout(s);
    $("time").value = state.t;
    $("play").textContent = state.playing ? "Pause" : "Play";
    $("speed").value = state.speed;
    $("speedval").textContent = state.speed.toFixed(1) + "\u00d7";
  }

  function seek(t) { state.t = Math.min(T, Math.max(0, t)); state.held = 0; draw(); }

  function jump(dir) {
    state.playing = false;
    const times = D.steps.map((m) => m.t).concat([T]);
    const eps = 1e-9;
    const t = dir > 0
      ? times.find((x) => x > state.t + eps)
      : times.filter((x) => x < state.t - eps).pop();
    seek(t === undefined ? (dir > 0 ? T : 0) : t);
  }

  function tick(ts) {
    if (state.last !== null && state.playing) {
      const dt = Math.min(0.1, (ts - state.last) / 1000) * state.speed;
      if (state.t >= T) {
        state.held += dt / state.speed;
        if (state.held >= HOLD) { state.t = 0; state.held = 0; }
      } else {
        state.t = Math.min(T, state.t + dt);
      }
      draw();
    }
    state.last = ts;
    requestAnimationFrame(tick);
  }

  function fromHash() {
    const q = new URLSearchParams(location.hash.replace(/^#/, ""));
    if (q.has("speed")) {
      const v = parseFloat(q.get("speed"));
      if (isFinite(v)) state.speed = Math.min(2, Math.max(0.1, v));
    }
    if (q.has("t")) {
      const v = parseFloat(q.get("t"));
      if (isFinite(v)) { state.t = Math.min(T, Math.max(0, v)); state.playing = q.has("play"); }
    }
  }

  $("play").addEventListener("click", () => {
    if (!state.playing && state.t >= T) state.t = 0;
    state.playing = !state.playing; draw();
  });
  $("prev").addEventListener("click", () => jump(-1));
  $("next").addEventListener("click", () => jump(1));
  $("time").max = T;
  $("time").addEventListener("input", (e) => { state.playing = false; seek(parseFloat(e.target.value)); });
  $("speed").addEventListener("input", (e) => { state.speed = parseFloat(e.target.value); draw(); });
  $("timeline").addEventListener("click", (e) => {
    const r = e.target.getBoundingClientRect();
    state.playing = false; seek(T * (e.clientX - r.left) / r.width);
  });
  document.addEventListener("keydown", (e) => {
    if (e.key === " ") { e.preventDefault(); $("play").click(); }
    else if (e.key === "ArrowRight") jump(1);
    else if (e.key === "ArrowLeft") jump(-1);
  });
  window.addEventListener("hashchange", () => { fromHash(); draw(); });
  fromHash();
  draw();
  requestAnimationFrame(tick);
})();
