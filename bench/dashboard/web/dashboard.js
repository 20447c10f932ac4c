// The live bench view: reads the server's event stream (/events, Server-Sent Events) and draws
// the newest values into canvas plots, the service health and the fault ledger. The elements'
// text (ids below) is also what the headless-browser test reads from the DOM.
"use strict";

const params = new URLSearchParams(location.search);
const token = params.get("token") || "";
const withToken = (path) => (token ? path + (path.includes("?") ? "&" : "?") + "token=" + encodeURIComponent(token) : path);
const $ = (id) => document.getElementById(id);
const deg = (rad) => (rad == null ? null : (rad * 180) / Math.PI);
const fmt = (v, d = 3) => (v == null || !isFinite(v) ? "-" : Number(v).toFixed(d));

const kWindowS = 10; // seconds of history on every plot
// scv::control::ControllerStatus
const kStatus = ["ok", "fallback", "infeasible", "timeout", "invalid input", "not ready", "relaxed", "clipped"];

// A strip chart over bench time: several series, optional horizontal limit lines.
class Plot {
  constructor(canvas, series) {
    this.c = canvas;
    this.ctx = canvas.getContext("2d");
    this.series = series; // [{name, color}]
    this.data = series.map(() => []);
    this.limits = [];
  }
  push(t, values) {
    values.forEach((v, i) => {
      if (v == null || !isFinite(v)) return;
      const d = this.data[i];
      if (d.length && t < d[d.length - 1][0]) d.length = 0; // a new run: bench time went back
      d.push([t, v]);
      while (d.length && d[0][0] < t - kWindowS) d.shift();
    });
  }
  draw() {
    const { ctx, c } = this;
    const w = c.width, h = c.height, padL = 46, padB = 16;
    ctx.clearRect(0, 0, w, h);
    let tmax = -Infinity, lo = Infinity, hi = -Infinity;
    for (const d of this.data) for (const [t, v] of d) { tmax = Math.max(tmax, t); lo = Math.min(lo, v); hi = Math.max(hi, v); }
    for (const l of this.limits) { lo = Math.min(lo, l); hi = Math.max(hi, l); }
    if (!isFinite(tmax)) { ctx.fillStyle = "#999"; ctx.fillText("no data yet", padL + 10, h / 2); return; }
    if (hi - lo < 1e-9) { hi += 0.5; lo -= 0.5; }
    const m = (hi - lo) * 0.08; hi += m; lo -= m;
    const t0 = tmax - kWindowS;
    const X = (t) => padL + ((t - t0) / kWindowS) * (w - padL - 4);
    const Y = (v) => 4 + (1 - (v - lo) / (hi - lo)) * (h - padB - 8);
    ctx.strokeStyle = "#ccc"; ctx.lineWidth = 1; ctx.strokeRect(padL, 4, w - padL - 4, h - padB - 8);
    ctx.fillStyle = "#555"; ctx.font = "10px sans-serif";
    ctx.fillText(hi.toPrecision(3), 2, 12); ctx.fillText(lo.toPrecision(3), 2, h - padB - 2);
    ctx.fillText(t0.toFixed(1) + " s", padL, h - 3); ctx.fillText(tmax.toFixed(1) + " s", w - 40, h - 3);
    ctx.setLineDash([4, 3]); ctx.strokeStyle = "#c62828";
    for (const l of this.limits) { ctx.beginPath(); ctx.moveTo(padL, Y(l)); ctx.lineTo(w - 4, Y(l)); ctx.stroke(); }
    ctx.setLineDash([]);
    this.series.forEach((s, i) => {
      const d = this.data[i];
      ctx.strokeStyle = s.color; ctx.lineWidth = 1.5; ctx.beginPath();
      d.forEach(([t, v], k) => (k ? ctx.lineTo(X(t), Y(v)) : ctx.moveTo(X(t), Y(v))));
      ctx.stroke();
      ctx.fillStyle = s.color; ctx.fillText(s.name, padL + 6 + i * 70, 14);
    });
  }
}

const plots = {
  depth: new Plot($("plot-depth"), [{ name: "z", color: "#1565c0" }, { name: "z_ref", color: "#888" }]),
  pitch: new Plot($("plot-pitch"), [{ name: "θ", color: "#6a1b9a" }]),
  fin: new Plot($("plot-fin"), [{ name: "applied", color: "#00838f" }, { name: "commanded", color: "#bbb" }]),
  cav: new Plot($("plot-cav"), [{ name: "applied", color: "#ef6c00" }, { name: "commanded", color: "#bbb" }]),
  force: new Plot($("plot-force"), [{ name: "F_plane", color: "#c62828" }]),
  solve: new Plot($("plot-solve"), [{ name: "solve", color: "#2e7d32" }]),
};

let messages = 0;
let ledgerCount = 0;

function setLimits(limits) {
  if (!Array.isArray(limits)) return;
  const l = (ch) => (ch && ch.travel_limit ? [deg(ch.travel_min_rad), deg(ch.travel_max_rad)] : []);
  plots.fin.limits = l(limits[0]);
  plots.cav.limits = l(limits[1]);
}

function showServices(services) {
  const box = $("services");
  for (const s of services) {
    let el = $("svc-" + s.name);
    if (!el) {
      el = document.createElement("div");
      el.id = "svc-" + s.name;
      box.appendChild(el);
    }
    el.className = "svc " + (s.alive ? "alive" : "down");
    el.dataset.alive = s.alive ? "up" : "down";
    el.textContent = `${s.name}: ${s.alive ? "up" : "down"} (${s.state}), misses ${s.deadline_misses}`;
  }
}

function addLedger(events) {
  const body = $("ledger");
  for (const e of events) {
    const tr = document.createElement("tr");
    tr.className = "ledger-row " + (e.type === "command" ? "cmd" : "sev" + e.severity);
    const what = e.type === "command" ? `${e.action} ${e.kind} ${e.target} (id ${e.id})` : `${e.kind}: ${e.text}`;
    for (const v of [fmt(e.t_s, 3), e.source, what]) {
      const td = document.createElement("td");
      td.textContent = v;
      tr.appendChild(td);
    }
    body.appendChild(tr);
    ledgerCount++;
  }
  $("ledger-count").textContent = ledgerCount;
  if (events.length) $("ledger-box").scrollTop = 1e9;
}

function onMessage(m) {
  messages++;
  $("samples").textContent = messages;
  $("bench").textContent = m.bench;
  $("truth-count").textContent = m.counts.truth;
  setLimits(m.limits);
  const L = m.latest, tr = L.truth, c = L.command, a = L.actuator;
  if (tr) {
    $("t").textContent = fmt(tr.t_s, 2);
    $("z").textContent = fmt(tr.z_m, 4);
    $("theta").textContent = fmt(deg(tr.theta_rad), 3);
    $("force").textContent = fmt(tr.planing_force_N, 1);
    $("contact").textContent = tr.contact === 0 ? "none" : tr.contact > 0 ? "bottom" : "top";
    plots.depth.push(tr.t_s, [tr.z_m, c ? c.z_ref_m : null]);
    plots.pitch.push(tr.t_s, [deg(tr.theta_rad)]);
    plots.force.push(tr.t_s, [tr.planing_force_N]);
  }
  if (c) {
    $("zref").textContent = fmt(c.z_ref_m, 4);
    $("ctrl-status").textContent = c.status == null ? "-" : kStatus[c.status] || String(c.status);
    $("solve-ms").textContent = fmt(c.solve_time_ms, 3);
    if (c.solve_time_ms != null) plots.solve.push(c.t_s, [c.solve_time_ms]);
  }
  if (a) {
    $("df").textContent = fmt(deg(a.delta_f_rad), 3);
    $("dc").textContent = fmt(deg(a.delta_c_rad), 3);
    const sat = [];
    if (a.travel_saturated[0] || a.rate_saturated[0]) sat.push("fin");
    if (a.travel_saturated[1] || a.rate_saturated[1]) sat.push("cavitator");
    $("sat").textContent = sat.length ? sat.join(", ") : "no";
    plots.fin.push(a.t_s, [deg(a.delta_f_rad), c ? deg(c.delta_f_rad) : null]);
    plots.cav.push(a.t_s, [deg(a.delta_c_rad), c ? deg(c.delta_c_rad) : null]);
  }
  showServices(m.services);
  addLedger(m.events);
}

function connect() {
  const es = new EventSource(withToken("events"));
  es.onopen = () => { $("conn").textContent = "connected"; $("conn").className = "connected"; };
  es.onerror = () => {
    // EventSource reconnects by itself (the server's retry: 1 s); a restarted server replays its
    // ledger, so the table starts over
    $("conn").textContent = "reconnecting"; $("conn").className = "reconnecting";
    $("ledger").textContent = ""; ledgerCount = 0;
  };
  es.onmessage = (ev) => onMessage(JSON.parse(ev.data));
}

function draw() {
  for (const p of Object.values(plots)) p.draw();
  requestAnimationFrame(draw);
}

async function post(path, body) {
  $("msg").textContent = "…";
  try {
    const r = await fetch(withToken(path), { method: "POST", body: new URLSearchParams(body), headers: { "X-Scv-Token": token } });
    const j = await r.json();
    $("msg").textContent = (j.ok ? "ok: " : "error: ") + j.message;
  } catch (e) {
    $("msg").textContent = "error: " + e;
  }
}

$("inject-form").addEventListener("submit", (ev) => {
  ev.preventDefault();
  post("api/inject", new FormData($("inject-form")));
});
$("btn-clear").addEventListener("click", () => post("api/clear", { id: $("f-clear-id").value || "all" }));
$("btn-stop").addEventListener("click", () => {
  if (confirm("Stop the bench (as scvbench down)?")) post("api/stop", {});
});

connect();
requestAnimationFrame(draw);
