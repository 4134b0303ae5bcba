// The page: plots what the bridge forwards, turns the controls into control
// messages. People type SI (MPa, s, m/s); the protocol is nondimensional, so
// every input shows its nondimensional value beside it and is sent as that.
"use strict";

const token = new URLSearchParams(location.search).get("token") || "";
const $ = id => document.getElementById(id);
let units = null, ws = null, nextId = 1, framesShown = 0;
// The server's loads now [E], as the bridge last reported them. The load
// fields show them until the person edits one; "Set loads" sends only the
// edited fields whose value differs from the server's, so a field left alone
// can never put a load back to what the page happened to show.
let serverLoads = null, lastClock = null;
const LOAD_FIELDS = ["tau", "p_inj"];
const edited = new Set();
const pending = new Map();  // request id -> control name, to put its reply next to it

const plots = {
  v: new Plot($("plot_v"), {title: "top-wall |V| [m/s]", xlabel: "t [s]", logy: true,
                            series: [{name: "|V|", colour: "#c33"}]}),
  mu: new Plot($("plot_mu"), {title: "mu = tau / (sigma_n − P_inj) [1]", xlabel: "t [s]",
                              series: [{name: "mu", colour: "#36c"}]}),
  p: new Plot($("plot_p"), {title: "pressure [MPa]", xlabel: "t [s]",
                            series: [{name: "P_inj", colour: "#e80"}, {name: "top wall P", colour: "#080"}]}),
  phi: new Plot($("plot_phi"), {title: "porosity (2D) [1]", xlabel: "t [s]",
                                series: [{name: "porosity", colour: "#863"}]}),
  z: new Plot($("plot_z"), {title: "coordination Z [1]", xlabel: "t [s]",
                            series: [{name: "Z", colour: "#555"}]}),
  muv: new Plot($("plot_muv"), {title: "mu–V plane: mu [1] against log10 |V| [m/s]", xlabel: "log10 |V| [m/s]",
                                scatter: true, series: [{name: "P_inj rising", colour: "#e80"},
                                                        {name: "P_inj falling", colour: "#36c"}]}),
};
let lastPinj = null, branch = 0, lastSnapshot = null;
for (const radio of document.querySelectorAll('input[name="colour"]'))
  radio.addEventListener("change", () => { if (lastSnapshot) drawLayer(lastSnapshot); });

// ------------------------------------------------------------------ units
const MPA = () => units.stress_pa / 1e6;           // one E in MPa
const SECONDS = () => units.time_s;                 // one t0 in s
const MPS = () => units.velocity_m_s;               // one d̄/t0 in m/s
const inputs = {  // id -> [SI per nondimensional unit, nondimensional unit name]
  tau: [MPA, "E"], p_inj: [MPA, "E"], ramp: [SECONDS, "t0"], duration: [SECONDS, "t0"],
  background: [MPA, "E"], tl_background: [MPA, "E"], tl_pmax: [MPA, "E"],
  tl_amber: [MPS, "d̄/t0"], tl_red: [MPS, "d̄/t0"],
  tl_rise: [() => MPA() / SECONDS(), "E/t0"],
};

function nondimensional(id) {
  const text = $(id).value.trim();
  if (text === "") return null;
  const v = Number(text);
  if (!Number.isFinite(v)) throw {field: id, message: `${id} = "${text}": allowed a number`};
  return v / inputs[id][0]();
}

function showNondimensional(id) {
  const span = $("nd_" + id);
  if (!span || !units) return;
  try {
    const v = nondimensional(id);
    span.textContent = v === null ? "" : `= ${Number(v.toPrecision(4))} ${inputs[id][1]}`;
  } catch (e) { span.textContent = "not a number"; }
}

// ------------------------------------------------------------------ controls
function clearErrors(names) { for (const n of names) { const e = $("err_" + n); if (e) e.textContent = ""; } }

function send(control, op, args, errorNames) {
  clearErrors(errorNames);
  if (!ws || ws.readyState !== WebSocket.OPEN) { $("err_" + control).textContent = "not connected"; return; }
  const id = nextId++;
  pending.set(id, control);
  ws.send(JSON.stringify({id, op, args}));
}

function control(control, op, build, errorNames) {
  return () => {
    let args;
    try { args = build(); } catch (e) { $("err_" + (e.field && $("err_" + e.field) ? e.field : control)).textContent = e.message; return; }
    send(control, op, args, errorNames || [control]);
  };
}

function sameLoad(a, b) { return Math.abs(a - b) <= 1e-9 * Math.max(Math.abs(a), Math.abs(b)); }

function editedLoads() {
  const args = {};
  for (const id of LOAD_FIELDS) {
    if (!edited.has(id)) continue;
    const v = nondimensional(id);
    if (v === null) throw {field: id, message: `${id} is empty: allowed a number in MPa`};
    if (!serverLoads || !sameLoad(v, serverLoads[id])) args[id] = v;
  }
  if (Object.keys(args).length === 0)
    throw {field: "set_load", message: "nothing to change: the fields show the server's loads; edit tau or P_inj first"};
  const ramp = nondimensional("ramp");
  if (ramp) args.ramp = ramp;
  return args;
}

function showLoads(loads) {
  serverLoads = loads;
  for (const id of LOAD_FIELDS)
    if (!edited.has(id) && loads[id] !== undefined) {
      $(id).value = String(Number((loads[id] * MPA()).toPrecision(4)));
      showNondimensional(id);
    }
  showNow();
}

function showNow() {
  if (!serverLoads || !units) return;
  const clock = lastClock ? `step ${lastClock.step}, t = ${(lastClock.time * SECONDS()).toExponential(3)} s ` +
    `(${lastClock.time.toFixed(1)} t0), ` : "";
  $("now").textContent = clock + `P_inj = ${(serverLoads.p_inj * MPA()).toFixed(3)} MPa ` +
    `(${serverLoads.p_inj.toExponential(3)} E), tau = ${(serverLoads.tau * MPA()).toFixed(3)} MPa`;
}

for (const id of LOAD_FIELDS) $(id).addEventListener("input", () => edited.add(id));
$("set_load").onclick = control("set_load", "set_load", editedLoads, ["set_load", "tau", "p_inj", "ramp"]);
$("run").onclick = control("run", "run", () => ({duration: nondimensional("duration")}));
for (const op of ["pause", "resume", "stop"]) $(op).onclick = control("run", op, () => ({}));
$("shut_in").onclick = control("shut_in", "shut_in", () => ({background: nondimensional("background")}));
$("tl_on").onclick = control("traffic_light", "traffic_light", () => ({
  on: true, amber: nondimensional("tl_amber"), red: nondimensional("tl_red"),
  background: nondimensional("tl_background"), rise_rate: nondimensional("tl_rise"),
  p_max: nondimensional("tl_pmax")}));
$("tl_off").onclick = control("traffic_light", "traffic_light", () => ({on: false}));
for (const id of Object.keys(inputs)) $(id).addEventListener("input", () => showNondimensional(id));

function onReply(m) {
  const name = pending.get(m.id) || "set_load";
  pending.delete(m.id);
  if (m.ok) {
    if (name === "set_load" || name === "shut_in") {
      // The fields sent are the server's now: they follow it again.
      for (const id of LOAD_FIELDS) if (m.result.target[id] !== undefined) edited.delete(id);
      showLoads(m.result.target);
    }
    if (name === "set_load") $("ok_set_load").textContent = `set at step ${m.result.step}`;
    if (name === "traffic_light") showLight(m.result);
    return;
  }
  // A server error names its field (set_load.p_inj): show it next to that input.
  const field = (m.error.field || "").split(".").pop();
  const target = $("err_" + field) && name === "set_load" ? $("err_" + field) : $("err_" + name);
  target.textContent = m.error.message + (m.error.allowed ? ` (allowed: ${m.error.allowed})` : "");
  if (name === "set_load") $("ok_set_load").textContent = "";
}

// ------------------------------------------------------------------ data
function onFrame(f) {
  framesShown++;
  const t = f.time * SECONDS();
  const v = Math.abs(f.velocity) * MPS();
  plots.v.add(0, t, v);
  plots.mu.add(0, t, f.mu);
  plots.p.add(0, t, f.p_inj * MPA());
  plots.p.add(1, t, f.top_pressure * MPA());
  plots.phi.add(0, t, f.porosity);
  plots.z.add(0, t, f.coordination);
  if (lastPinj !== null && f.p_inj !== lastPinj) branch = f.p_inj > lastPinj ? 0 : 1;
  lastPinj = f.p_inj;
  if (v > 0) plots.muv.add(branch, Math.log10(v), f.mu);
  lastClock = {step: f.step, time: f.time};
  serverLoads = {...(serverLoads || {}), tau: f.tau, sigma_n: f.sigma_n, p_inj: f.p_inj};
  showNow();
}

function onEvents(events) {
  const list = $("events");
  for (const e of events) {
    const li = document.createElement("li");
    li.className = "event " + e.kind;
    li.textContent = `${(e.time * SECONDS()).toExponential(3)} s (step ${e.step}): ${e.kind} — ${e.detail}`;
    list.insertBefore(li, list.firstChild);
  }
  while (list.children.length > 300) list.removeChild(list.lastChild);
}

function showLight(t) {
  const light = $("light");
  light.className = "light " + (t && t.on ? t.state : "off");
  light.textContent = t && t.on ? t.state : "off";
}

function drawLayer(s) {
  const c = $("layer").getContext("2d"), W = c.canvas.width, H = c.canvas.height;
  c.clearRect(0, 0, W, H);
  let zmin = Infinity, zmax = -Infinity;
  s.z.forEach((z, i) => { zmin = Math.min(zmin, z - s.r[i]); zmax = Math.max(zmax, z + s.r[i]); });
  const scale = Math.min(W / s.box_length, H / (zmax - zmin));
  const X = x => (((x % s.box_length) + s.box_length) % s.box_length) * scale;
  const Y = z => H - (z - zmin) * scale;
  const mode = document.querySelector('input[name="colour"]:checked').value;
  const vmax = Math.max(1e-12, ...s.vx.map(Math.abs));
  const p = s.pressure;
  let pmin = 0, pmax = 1;
  if (p) { pmin = Math.min(...p.values); pmax = Math.max(pmin + 1e-30, ...p.values); }
  // Pressure at a grain: the nearest grid node (rows from z0, periodic columns).
  const pressureAt = (x, z) => {
    const j = Math.min(p.nz - 1, Math.max(0, Math.round((z - p.z0) / p.dz)));
    const i = ((Math.round(x / p.dx) % p.nx) + p.nx) % p.nx;
    return p.values[j * p.nx + i];
  };
  for (let i = 0; i < s.x.length; i++) {
    let colour = "#bbb";
    if (s.kind[i] !== 0) colour = "#666";
    else if (mode === "vx") { const u = s.vx[i] / vmax; colour = `rgb(${Math.round(128 + 127 * u)},${Math.round(128 - 100 * Math.abs(u))},${Math.round(128 - 127 * u)})`; }
    else if (mode === "pressure" && p) { const u = (pressureAt(s.x[i], s.z[i]) - pmin) / (pmax - pmin); colour = `rgb(${Math.round(40 + 215 * u)},${Math.round(80 + 60 * u)},${Math.round(220 - 200 * u)})`; }
    c.fillStyle = colour;
    c.beginPath(); c.arc(X(s.x[i]), Y(s.z[i]), Math.max(0.5, s.r[i] * scale), 0, 2 * Math.PI); c.fill();
  }
  $("layer_scale").textContent = mode === "vx" ? `v_x from −${(vmax * MPS()).toPrecision(3)} (blue) to +${(vmax * MPS()).toPrecision(3)} m/s (red)`
    : mode === "pressure" && p ? `P from ${(pmin * MPA()).toFixed(3)} (blue) to ${(pmax * MPA()).toFixed(3)} MPa (red)`
    : mode === "pressure" ? "dry scene: no pore pressure" : "";
  const fmax = Math.max(1e-30, ...s.cf);
  c.strokeStyle = "rgba(0,0,0,0.7)";
  for (let k = 0; k < s.ci.length; k++) {
    const i = s.ci[k], j = s.cj[k];
    if (Math.abs(s.x[i] - s.x[j]) > s.box_length / 2) continue;  // across the periodic seam
    c.lineWidth = 3 * s.cf[k] / fmax;
    c.beginPath(); c.moveTo(X(s.x[i]), Y(s.z[i])); c.lineTo(X(s.x[j]), Y(s.z[j])); c.stroke();
  }
  $("layer_step").textContent = `step ${s.step}; lines: contact forces`;
}

// ------------------------------------------------------------------ socket
function connect() {
  ws = new WebSocket(`ws://${location.host}/ws?token=${encodeURIComponent(token)}`);
  ws.onopen = () => { $("connection").textContent = "connected"; $("connection").className = "good"; };
  ws.onclose = () => {
    $("connection").textContent = "disconnected, retrying"; $("connection").className = "bad";
    setTimeout(connect, 2000);
  };
  ws.onmessage = msg => {
    const m = JSON.parse(msg.data);
    if (m.type === "hello") {
      units = m.units;
      $("scene").textContent = `${m.scene} (${m.grains} grains, ${m.wet ? "wet" : "dry"}) at ${m.endpoint}`;
      showLoads(m.loads);
      for (const id of Object.keys(inputs)) showNondimensional(id);
      // A key that may only observe gets the view without the controls.
      for (const panel of document.querySelectorAll(".steer")) panel.hidden = !m.may_steer;
      $("observing").hidden = m.may_steer;
      onEvents(m.events || []);
      showLight(m.traffic);
    } else if (m.type === "update") {
      for (const f of m.frames || []) onFrame(f);
      if (m.loads) showLoads(m.loads);
      onEvents(m.events || []);
      $("frames_count").textContent = String(framesShown);
      if (m.status && m.status.state) $("status").textContent = m.status.state;
      showLight(m.traffic);
    } else if (m.type === "snapshot") {
      lastSnapshot = m;
      drawLayer(m);
    } else if (m.type === "reply") {
      onReply(m);
    }
  };
}
connect();
