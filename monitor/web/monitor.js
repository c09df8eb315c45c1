// canopy monitor page: plain JavaScript and SVG, no library. Live mode listens to /ws (the
// server only pushes); report mode asks /api/state?t= for the fleet at the slider's time.
// Protocol: docs/monitor.md.
"use strict";

const STATUS_NAMES = { I: "IDLE", R: "RUNNING", S: "SUCCESS", F: "FAILURE", K: "SKIPPED" };
const TRAIL_POINTS = 400;
const monitor = { fleet: null, state: null, frames: 0, flashes: 0, selected: null, trails: {}, labels: {}, errors: [] };
window.canopyMonitor = monitor;
// A script error is shown on the page (and read by the browser tests), not only in a console.
window.addEventListener("error", (e) => {
  monitor.errors.push(String(e.message));
  document.getElementById("warnings")?.append(Object.assign(document.createElement("li"), { textContent: "page error: " + e.message }));
});

const $ = (id) => document.getElementById(id);
const svgNs = "http://www.w3.org/2000/svg";
function el(tag, attrs, text) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) e.setAttribute(k, v);
  if (text !== undefined) e.textContent = text;
  return e;
}
function svg(tag, attrs) {
  const e = document.createElementNS(svgNs, tag);
  for (const [k, v] of Object.entries(attrs || {})) e.setAttribute(k, v);
  return e;
}
const fmt = (x, d = 2) => (typeof x === "number" ? x.toFixed(d) : "–");
const show = (v) => (v === undefined || v === null ? "–" : typeof v === "string" ? v : JSON.stringify(v));

// ---- trees ----------------------------------------------------------------------------------

function childrenOf(nodes) {
  const kids = nodes.map(() => []);
  nodes.forEach((n, i) => { if (n.parent >= 0) kids[n.parent].push(i); });
  return kids;
}

/// A node and its subtree as nested <li>; `key` is host, or host[robot] for an instance.
function nodeItem(host, key, nodes, kids, i, labels) {
  const n = nodes[i];
  const li = el("li", { class: "node", "data-node": i });
  const toggle = el("span", { class: "toggle" }, kids[i].length ? "▾" : "");
  toggle.onclick = () => {
    li.classList.toggle("collapsed");
    toggle.textContent = li.classList.contains("collapsed") ? "▸" : "▾";
  };
  const label = el("span", { class: "label st-I", "data-status": "I" });
  label.append(document.createTextNode(n.label + " "), el("span", { class: "kind" }, n.kind));
  label.onclick = () => select(host, key, i, li);
  labels[i] = label;
  li.append(toggle, label);
  if (kids[i].length) {
    const ul = el("ul");
    for (const c of kids[i]) ul.append(nodeItem(host, key, nodes, kids, c, labels));
    li.append(ul);
    if (n.kind === "ForEach") li.append(el("ul", { class: "instances", "data-foreach": i }));
  }
  return li;
}

function buildTrees() {
  const box = $("trees");
  box.replaceChildren();
  monitor.labels = {};
  for (const host of monitor.fleet.hosts) {
    if (!host.nodes.length) continue;
    const details = el("details", { class: "host", "data-host": host.name, open: "" });
    const title = host.role === "planner" ? `${host.name} — planner` : `${host.name} — ${host.robot_type}`;
    const summary = el("summary", {}, `${title} (tick ${host.tick_ms} ms) `);
    summary.append(el("span", { class: "transitions" }));
    details.append(summary);
    const kids = childrenOf(host.nodes);
    const labels = [];
    const ul = el("ul");
    ul.append(nodeItem(host.name, host.name, host.nodes, kids, 0, labels));
    details.append(ul);
    box.append(details);
    monitor.labels[host.name] = { labels, kids, instances: {} };
  }
}

/// Paints a tree's (or an instance's) labels: `letters` one status letter per node; `finished`
/// (live mode, may be absent) S or F for a node that finished since the last state while its
/// letter shows something else: it flashes, as Groot flashes a ticked node.
function paint(labels, letters, finished) {
  for (let i = 0; i < labels.length && i < letters.length; ++i) {
    const l = labels[i];
    if (l && l.dataset.status !== letters[i]) {
      l.dataset.status = letters[i];
      l.className = "label st-" + letters[i];
    }
    if (l && finished && (finished[i] === "S" || finished[i] === "F")) flash(l, finished[i]);
  }
}

const FLASH_COLOURS = { S: "#2c2", F: "#e22" };
function flash(label, letter) {
  label.animate([{ boxShadow: `0 0 0 3px ${FLASH_COLOURS[letter]}` }, { boxShadow: "0 0 0 3px transparent" }],
    { duration: 900, easing: "ease-out" });
  label.dataset.flashed = letter;
  monitor.flashes += 1;
}

/// A ForEach instance's body, shown per robot under the ForEach node.
function paintInstances(hostName, entry, instances) {
  const host = monitor.fleet.hosts.find((h) => h.name === hostName);
  const seen = new Set();
  for (const inst of instances || []) {
    const key = `${hostName}[${inst.robot}]@${inst.foreach}`;
    seen.add(key);
    let shown = entry.instances[key];
    if (!shown) {
      const box = document.querySelector(`.host[data-host="${hostName}"] ul.instances[data-foreach="${inst.foreach}"]`);
      if (!box) continue;
      const li = el("li", { class: "instance", "data-robot": inst.robot });
      li.append(el("span", { class: "instance-title" }, `for ${inst.robot}:`));
      const ul = el("ul");
      const labels = [];
      for (const c of entry.kids[inst.foreach]) ul.append(nodeItem(hostName, `${hostName}[${inst.robot}]`, host.nodes, entry.kids, c, labels));
      li.append(ul);
      box.append(li);
      shown = entry.instances[key] = { li, labels };
    }
    paint(shown.labels, inst.status, inst.finished);
  }
  for (const key of Object.keys(entry.instances)) {
    if (!seen.has(key)) { entry.instances[key].li.remove(); delete entry.instances[key]; }
  }
}

function paintTrees(trees) {
  for (const [host, tree] of Object.entries(trees || {})) {
    const entry = monitor.labels[host];
    if (!entry || !tree) continue;
    paint(entry.labels, tree.status || "", tree.finished);
    if (tree.transitions !== undefined) {
      const t = document.querySelector(`.host[data-host="${host}"] .transitions`);
      t.dataset.count = tree.transitions;
      t.textContent = `${tree.alive === false ? "gone · " : ""}${tree.transitions} transitions`;
    }
    paintInstances(host, entry, tree.instances);
  }
}

function select(host, key, i, li) {
  document.querySelectorAll(".node.selected").forEach((n) => n.classList.remove("selected"));
  li.classList.add("selected");
  monitor.selected = { host, key, node: i };
  showNode();
}

function showNode() {
  const box = $("node-info");
  const sel = monitor.selected;
  if (!sel || !monitor.fleet) return;
  const host = monitor.fleet.hosts.find((h) => h.name === sel.host);
  if (!host) return;
  const n = host.nodes[sel.node];
  const path = [];
  for (let i = sel.node; i >= 0; i = host.nodes[i].parent) path.unshift(host.nodes[i].name);
  const entry = monitor.labels[sel.host];
  let status = "I";
  const inst = sel.key !== sel.host && entry ? Object.entries(entry.instances).find(([k]) => k.startsWith(sel.key + "@")) : null;
  if (inst) status = inst[1].labels[sel.node]?.dataset.status || "I";
  else if (entry && entry.labels[sel.node]) status = entry.labels[sel.node].dataset.status;
  // The host's own tree has live values (a ForEach instance's are not published).
  const values = sel.key === sel.host ? monitor.state?.trees?.[sel.host]?.values : undefined;
  const dl = el("dl");
  for (const [k, v] of nodeRows(sel, n, path, status, values)) {
    dl.append(el("dt", {}, k), el("dd", { "data-row": k }, v));
  }
  box.replaceChildren(el("h2", {}, "Node"), dl);
}

/// The node panel's rows, [name, text] in order: one place to add a row.
function nodeRows(sel, n, path, status, values) {
  const rows = [["host", sel.key], ["path", path.join("/")], ["kind", n.kind], ["status", STATUS_NAMES[status] || status]];
  if (n.type) rows.push(["type", n.type]);
  // Where the node comes from in the program, and that line (from the bundle's copy).
  if (n.at) rows.push(["at", `${n.at.file}:${n.at.line}:${n.at.column}`]);
  if (n.at?.text !== undefined) rows.push(["line", n.at.text.trim()]);
  if (n.source) rows.push(["source", n.source]);
  if (n.doc) rows.push(["doc", n.doc]);
  for (const p of n.ports || []) rows.push(["port", portText(p, values)]);
  if (n.channel) {
    rows.push(["channel", n.channel]);
    const c = monitor.state?.channels?.[n.channel.replace("~", "/" + (sel.key.match(/\[(.*)\]/)?.[1] || ""))];
    if (c) rows.push(["command", commandText(c.command)], ["state", stateText(c.state)], ["status", show(c.status)]);
  }
  return rows;
}

/// `goal = (9.0, 5.0, 3.14) (goal)`: a port bound to a slot, with the slot's value when the
/// live tree telemetry has it (the tree format's literal syntax, as the agent formatted it);
/// `goal = {goal}` without one; `map = "global"` for a constant.
function portText(p, values) {
  if (p.slot === undefined) return `${p.port} = ${show(p.value)}`;
  const v = values?.[p.slot];
  return v !== undefined ? `${p.port} = ${v} (${p.slot})` : `${p.port} = {${p.slot}}`;
}

// ---- map ------------------------------------------------------------------------------------

function buildMap() {
  const map = $("map");
  map.replaceChildren();
  const f = monitor.fleet;
  let x0 = Infinity, y0 = Infinity, x1 = -Infinity, y1 = -Infinity;
  const grow = (x, y) => { x0 = Math.min(x0, x); y0 = Math.min(y0, y); x1 = Math.max(x1, x); y1 = Math.max(y1, y); };
  if (f.map) {
    grow(f.map.origin[0], f.map.origin[1]);
    grow(f.map.origin[0] + f.map.width * f.map.resolution, f.map.origin[1] + f.map.height * f.map.resolution);
    const g = svg("g", { fill: "#555" });
    const r = f.map.resolution;
    for (const [row, a, b] of f.map.runs) {
      g.append(svg("rect", { x: f.map.origin[0] + a * r, y: -(f.map.origin[1] + (row + 1) * r), width: (b - a + 1) * r, height: r }));
    }
    map.append(g);
  }
  for (const g of f.goals) grow(g[0], g[1]);
  for (const t of Object.values(f.trajectories || {})) for (const p of t) grow(p[1], p[2]);
  if (!isFinite(x0)) { x0 = -5; y0 = -5; x1 = 5; y1 = 5; }
  const pad = 0.5;
  map.setAttribute("viewBox", `${x0 - pad} ${-(y1 + pad)} ${x1 - x0 + 2 * pad} ${y1 - y0 + 2 * pad}`);
  f.goals.forEach((g, i) => {
    map.append(svg("rect", { x: g[0] - 0.12, y: -g[1] - 0.12, width: 0.24, height: 0.24, fill: "none", stroke: "#c60", "stroke-width": 0.04 }));
    const t = svg("text", { x: g[0] + 0.16, y: -g[1] - 0.1, fill: "#c60" }); t.textContent = `goal ${i}`; map.append(t);
  });
  for (const [robot, d] of Object.entries(f.docks || {})) {
    map.append(svg("path", { d: `M${d[0] - 0.15},${-d[1] + 0.12} L${d[0] + 0.15},${-d[1] + 0.12} L${d[0]},${-d[1] - 0.14} Z`, fill: "#7ad" }));
    const t = svg("text", { x: d[0] - 0.2, y: -d[1] + 0.45, fill: "#369" }); t.textContent = `dock ${robot}`; map.append(t);
  }
  const colours = ["#d33", "#36c", "#2a2", "#a3c", "#e80", "#099", "#960", "#c39"];
  monitor.robotGlyphs = {};
  f.robots.forEach((r, i) => {
    const colour = colours[i % colours.length];
    const whole = svg("polyline", { fill: "none", stroke: colour, "stroke-opacity": 0.25, "stroke-width": 0.03 });
    const trail = svg("polyline", { fill: "none", stroke: colour, "stroke-width": 0.05 });
    const goal = svg("line", { stroke: colour, "stroke-dasharray": "0.1 0.08", "stroke-width": 0.03, visibility: "hidden" });
    const g = svg("g", { class: "robot-glyph", "data-robot": r.name, visibility: "hidden" });
    g.append(svg("circle", { r: r.radius, fill: colour, "fill-opacity": 0.5, stroke: colour, "stroke-width": 0.03 }),
      svg("line", { x1: 0, y1: 0, x2: r.radius * 1.6, y2: 0, stroke: "#000", "stroke-width": 0.05 }));
    const label = svg("text", { fill: "#000" }); label.textContent = r.name;
    map.append(whole, trail, goal, g, label);
    const traj = (f.trajectories || {})[r.name];
    if (traj) whole.setAttribute("points", traj.map((p) => `${p[1]},${-p[2]}`).join(" "));
    monitor.robotGlyphs[r.name] = { g, trail, goal, label, traj };
  });
  const tbody = $("robots").tBodies[0];
  tbody.replaceChildren();
  for (const r of f.robots) {
    const tr = el("tr", { class: "robot", "data-robot": r.name });
    tr.append(el("td", {}, r.name), el("td", { class: "nav" }, "–"), el("td", { class: "battery" }, "–"), el("td", { class: "goal" }, "–"), el("td", { class: "pos" }, "–"));
    tbody.append(tr);
  }
}

function paintRobots(robots) {
  for (const [name, s] of Object.entries(robots || {})) {
    const glyph = monitor.robotGlyphs?.[name];
    if (!glyph) continue;
    const row = document.querySelector(`#robots tr[data-robot="${name}"]`);
    if (!s) { glyph.g.setAttribute("visibility", "hidden"); glyph.label.setAttribute("visibility", "hidden"); continue; }
    glyph.g.setAttribute("visibility", "visible");
    glyph.label.setAttribute("visibility", "visible");
    glyph.g.setAttribute("transform", `translate(${s.x},${-s.y}) rotate(${(-s.yaw * 180) / Math.PI})`);
    glyph.label.setAttribute("x", s.x + 0.25);
    glyph.label.setAttribute("y", -s.y - 0.25);
    if (monitor.fleet.mode === "report") {
      const t = monitor.state.t;
      const pts = (glyph.traj || []).filter((p) => p[0] <= t);
      glyph.trail.setAttribute("points", pts.map((p) => `${p[1]},${-p[2]}`).join(" "));
    } else {
      const trail = (monitor.trails[name] ||= []);
      const last = trail[trail.length - 1];
      if (!last || Math.hypot(last[0] - s.x, last[1] - s.y) > 0.02) trail.push([s.x, s.y]);
      if (trail.length > TRAIL_POINTS) trail.splice(0, trail.length - TRAIL_POINTS);
      glyph.trail.setAttribute("points", trail.map((p) => `${p[0]},${-p[1]}`).join(" "));
    }
    if (s.goal) {
      glyph.goal.setAttribute("visibility", "visible");
      for (const [k, v] of Object.entries({ x1: s.x, y1: -s.y, x2: s.goal[0], y2: -s.goal[1] })) glyph.goal.setAttribute(k, v);
    } else {
      glyph.goal.setAttribute("visibility", "hidden");
    }
    if (row) {
      row.querySelector(".nav").textContent = s.nav ?? "–";
      row.querySelector(".battery").textContent = s.battery !== undefined ? `${Math.round(s.battery * 100)}%${s.charging ? " ⚡" : ""}` : "–";
      row.querySelector(".goal").textContent = s.goal ? `(${fmt(s.goal[0], 1)}, ${fmt(s.goal[1], 1)})` : "–";
      row.querySelector(".pos").textContent = `(${fmt(s.x, 2)}, ${fmt(s.y, 2)})`;
    }
  }
}

// ---- channels, events -----------------------------------------------------------------------

/// A channel's command as the paper's action variable reads: "START #8 goal=(9, 5, 3.14)".
function commandText(c) {
  if (!c || typeof c !== "object" || !c.kind) return show(c);
  const values = Object.entries(c.values || {}).map(([k, v]) => `${k}=${valueText(v)}`).join(" ");
  return `${c.kind} #${c.goal}${values ? " " + values : ""}`;
}
function valueText(v) {
  if (Array.isArray(v)) return `(${v.map((x) => (typeof x === "number" ? +x.toFixed(3) : valueText(x))).join(", ")})`;
  return show(v);
}
function stateText(s) {
  if (!s || typeof s !== "object") return show(s);
  return Object.entries(s).map(([k, v]) => `${k}=${valueText(v)}`).join(" ") || "–";
}

function paintChannels(channels) {
  const tbody = $("channels").tBodies[0];
  if (monitor.fleet.mode === "report") tbody.replaceChildren();  // the channels as of t only
  for (const [name, c] of Object.entries(channels || {})) {
    let tr = tbody.querySelector(`tr[data-channel="${name}"]`);
    if (!tr) {
      tr = el("tr", { "data-channel": name });
      tr.append(el("td", {}, name), el("td", { class: "val command" }), el("td", { class: "val state" }), el("td", { class: "status" }));
      tbody.append(tr);
    }
    tr.querySelector(".command").textContent = commandText(c.command);
    tr.querySelector(".state").textContent = stateText(c.state);
    tr.querySelector(".status").textContent = show(c.status);
  }
}

function paintEvents(events) {
  const list = $("events");
  if (monitor.fleet.mode === "report") list.replaceChildren();
  const last = monitor.fleet.mode === "report" ? -1 : Number(list.dataset.last ?? -1);
  for (const e of events || []) {
    if (e.seq <= last) continue;
    list.append(el("li", { "data-seq": e.seq }, `${fmt(e.t, 1)} s  ${e.robot ? e.robot + ": " : ""}${e.event}`));
    list.dataset.last = e.seq;
  }
  while (list.children.length > 300) list.firstChild.remove();
  list.scrollTop = list.scrollHeight;
}

// ---- messages -------------------------------------------------------------------------------

function onFleet(fleet) {
  monitor.fleet = fleet;
  document.body.dataset.mode = fleet.mode;
  $("program").textContent = fleet.program || "";
  buildTrees();
  buildMap();
  $("channels").tBodies[0].replaceChildren();
  $("events").replaceChildren();
  const warnings = $("warnings");
  warnings.replaceChildren(...(fleet.warnings || []).map((w) => el("li", {}, w)));
  if (fleet.mode === "report") {
    $("timeline").hidden = false;
    $("slider").max = fleet.duration;
    $("at").max = fleet.duration;
  }
}

function onState(state) {
  if (!monitor.fleet) return;
  if (state.version !== monitor.fleet.version && monitor.fleet.mode === "live") { refetchFleet(); return; }
  monitor.state = state;
  monitor.frames += 1;
  document.body.dataset.frames = monitor.frames;
  document.body.dataset.t = state.t.toFixed(3);
  $("clock").textContent = `t = ${fmt(state.t, 1)} s`;
  paintTrees(state.trees);
  paintRobots(state.robots);
  paintChannels(state.channels);
  paintEvents(state.events);
  showNode();
}

let fetchingFleet = false;
async function refetchFleet() {
  if (fetchingFleet) return;
  fetchingFleet = true;
  try { onFleet(await (await fetch("/api/fleet")).json()); } finally { fetchingFleet = false; }
}

function connect() {
  const ws = new WebSocket(`ws://${location.host}/ws`);
  ws.onopen = () => { $("connection").textContent = "live"; $("connection").className = "on"; };
  ws.onclose = () => {
    $("connection").textContent = "disconnected — retrying";
    $("connection").className = "off";
    setTimeout(connect, 1000);
  };
  ws.onmessage = (m) => {
    const msg = JSON.parse(m.data);
    if (msg.type === "fleet") onFleet(msg);
    else if (msg.type === "state") onState(msg);
  };
}

// Report mode: one request in flight; the slider's newest position wins.
let wanted = null, asking = false;
async function askState(t) {
  wanted = t;
  if (asking) return;
  asking = true;
  while (wanted !== null) {
    const at = wanted;
    wanted = null;
    const state = await (await fetch(`/api/state?t=${at}`)).json();
    onState(state);
  }
  asking = false;
}

async function start() {
  const mode = await (await fetch("/api/mode")).json();
  if (mode.mode === "report") {
    onFleet(await (await fetch("/api/fleet")).json());
    $("connection").textContent = "report " + (monitor.fleet.report || "");
    $("connection").className = "on";
    const params = new URLSearchParams(location.search);
    const t0 = Math.min(Number(params.get("at") || 0), monitor.fleet.duration);
    $("slider").value = t0;
    $("at").value = t0;
    $("slider").oninput = () => { $("at").value = $("slider").value; askState($("slider").value); };
    $("at").onchange = () => { $("slider").value = $("at").value; askState($("at").value); };
    askState(t0);
  } else {
    connect();
  }
}
start();
