// The grasp viewer: a spec in, the service's /v1/solve answer out, drawn in 3D beside its numbers.
// Every request goes to this service; the one library (plotly.js) is served by it too.
"use strict";

const $ = (id) => document.getElementById(id);
const fmt = (x) => (x === null || x === undefined ? "-" : Math.abs(x) < 1e-9 ? "0" : Number(x).toPrecision(4));

// --- vectors ------------------------------------------------------------------------------
const add = (a, b) => a.map((x, i) => x + b[i]);
const mul = (a, k) => a.map((x) => x * k);
const dot = (a, b) => a.reduce((s, x, i) => s + x * b[i], 0);
const norm = (a) => Math.sqrt(dot(a, a));
const unit = (a) => mul(a, 1 / (norm(a) || 1));
const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];

function tangents(n) {
  const helper = Math.abs(n[0]) < 0.9 ? [1, 0, 0] : [0, 1, 0];
  const o1 = unit(cross(n, helper));
  return [o1, cross(n, o1)];
}

// --- the scene ------------------------------------------------------------------------------
// Lines of one colour as one trace: segments separated by nulls.
function lines(segments, name, color, width, dash) {
  const xs = [], ys = [], zs = [];
  for (const [a, b] of segments) {
    xs.push(a[0], b[0], null); ys.push(a[1], b[1], null); zs.push(a[2], b[2], null);
  }
  return { type: "scatter3d", mode: "lines", name, x: xs, y: ys, z: zs, hoverinfo: "skip",
           line: { color, width, dash: dash || "solid" } };
}

function points(ps, labels, name, color, symbol, hover) {
  return { type: "scatter3d", mode: labels ? "markers+text" : "markers", name,
           x: ps.map((p) => p[0]), y: ps.map((p) => p[1]), z: ps.map((p) => p[2]),
           text: labels || undefined, textposition: "top center", hovertext: hover, hoverinfo: "text",
           marker: { size: 4, color, symbol } };
}

function cone(c, height) {
  // generators and rim of the friction cone around the normal (the force on the object lies inside)
  const n = unit(c.normal), [o1, o2] = tangents(n);
  const r = height * (c.friction || 0), tip = c.position, segs = [], rim = [];
  for (let k = 0; k <= 16; k++) {
    const th = (2 * Math.PI * k) / 16;
    rim.push(add(add(tip, mul(n, height)), add(mul(o1, r * Math.cos(th)), mul(o2, r * Math.sin(th)))));
  }
  for (let k = 0; k < 16; k += 4) segs.push([tip, rim[k]]);
  for (let k = 0; k < 16; k++) segs.push([rim[k], rim[k + 1]]);
  return segs;
}

function scene(geometry, result) {
  // geometry: the service's /v1/scene of the spec (contacts, joints, limbs, in the spec's frame)
  const contacts = geometry.contacts, joints = geometry.joints, extent = geometry.extent;
  const forces = Object.fromEntries(result.contacts.map((c) => [c.name, c.force]));
  const biggest = Math.max(...result.contacts.map((c) => norm(c.force)), 1e-9);
  const scale = (0.3 * extent) / biggest; // m per N: the largest arrow is 30 % of the grasp's size
  const traces = [];
  if (geometry.limbs.length) traces.push(lines(geometry.limbs, "limbs", "#8a8f98", 6));
  if (joints.length) {
    // a hand's many joint names would hide it: past six, they show on hover only
    const names = joints.length <= 6 ? joints.map((j) => j.name) : null;
    traces.push(points(joints.map((j) => j.origin), names, "joints", "#444", "diamond", joints.map((j) => `joint ${j.name}`)));
  }
  const cones = contacts.filter((c) => c.friction && ["hard_finger", "soft_finger"].includes(c.model));
  if (cones.length) traces.push(lines(cones.flatMap((c) => cone(c, 0.22 * extent)), "friction cones", "#c9a227", 2));
  const arrows = contacts.filter((c) => forces[c.name]).map((c) => [c.position, add(c.position, mul(forces[c.name], scale))]);
  traces.push(lines(arrows, "total contact force", "#1f5fbf", 7));
  traces.push({ ...points(arrows.map((s) => s[1]), null, "force tips", "#1f5fbf", "circle"), showlegend: false });
  // names off the geometry: on the outer side of each contact (against the normal)
  const labelAt = contacts.map((c) => add(c.position, mul(c.normal, -0.1 * extent)));
  const byName = Object.fromEntries(result.contacts.map((c) => [c.name, c]));
  const said = contacts.map((c) => `${c.name}: f_n ${fmt(byName[c.name].normal_force)} N, margin ${fmt(byName[c.name].margin)} N`);
  traces.push(points(contacts.map((c) => c.position), null, "contacts", "#b42318", "circle", said));
  traces.push({ ...points(labelAt, contacts.map((c) => c.name), "contact names", "#b42318", "circle", said),
                mode: "text", showlegend: false, textfont: { color: "#b42318" } });
  const layout = { margin: { l: 0, r: 0, t: 0, b: 0 }, showlegend: true, legend: { x: 0, y: 1 },
                   scene: { aspectmode: "data", xaxis: { title: "x [m]" }, yaxis: { title: "y [m]" }, zaxis: { title: "z [m]" } } };
  Plotly.react($("view3d"), traces, layout, { displaylogo: false, responsive: true });
  $("scale").textContent = `Arrows: the total force on the object at each contact, 1 cm = ${fmt(0.01 / scale)} N. ` +
    "Drag to rotate, scroll to zoom.";
}

function noScene(text) {
  Plotly.purge($("view3d"));
  $("scale").textContent = text;
}

// --- the result -----------------------------------------------------------------------------
function rows(tbody, data) {
  tbody.replaceChildren(...data.map((cells) => {
    const tr = document.createElement("tr");
    for (const [text, cls] of cells) {
      const td = document.createElement("td");
      td.textContent = text;
      if (cls) td.className = cls;
      tr.append(td);
    }
    return tr;
  }));
}

function show(r) {
  const verdict = $("verdict");
  // the CLI table's order: a warning that the answer left the linear model comes first
  const outside = r.validity.linear_model_ok === false, check = r.checks.length > 0;
  verdict.textContent = `${check ? "CHECK THE SPEC, " : ""}${outside ? "OUTSIDE THE LINEAR MODEL, " : ""}` +
    `${r.status}, ${r.holds ? "holds" : "does NOT hold"}`;
  verdict.className = !r.holds ? "slips" : check || outside ? "outside" : "holds";
  $("message").textContent = r.message;
  const warned = [...r.checks.map((c) => `${c.field}: ${c.message}`), ...r.validity.warnings];
  $("warnings").replaceChildren(...warned.map((w) => Object.assign(document.createElement("li"), { textContent: w })));
  rows($("contacts").tBodies[0], r.contacts.map((c) => [
    [c.name], [fmt(c.normal_force)], [fmt(c.tangential_force)], [fmt(c.margin), c.margin !== null && c.margin < 0 ? "negative" : ""],
  ]));
  const dq = r.joint_displacement || [], moves = r.joint_motion || [];
  rows($("joints").tBodies[0], r.analysis.joint_names.map((n, i) => [[n], [fmt(dq[i])], [fmt(moves[i])], [fmt(r.joint_torques[i])]]));
  $("info").textContent = `e = ${r.analysis.e}, p = ${r.analysis.p}; ${r.solver.backend}, ` +
    `${Math.round(r.solver.total_time_s * 1e6)} µs`;
}

function fail(text) {
  const box = $("error");
  box.textContent = text;
  box.hidden = false;
}

async function solve() {
  $("error").hidden = true;
  let spec;
  try {
    spec = JSON.parse($("spec").value);
  } catch (e) {
    fail(`The spec is not valid JSON: ${e.message}`);
    return;
  }
  const answer = await post("/v1/solve", spec);
  const body = await answer.json();
  if (!answer.ok) {
    const fields = (body.errors || []).map((e) => (e.field ? `${e.field}: ${e.message}` : e.message));
    fail(`${answer.status}: ${fields.join("\n") || body.message}`);
    return;
  }
  show(body);
  const drawn = await post("/v1/scene", spec);
  if (drawn.ok) scene(await drawn.json(), body);
  else noScene("No 3D scene: the matrix form gives no contact positions.");
}

function post(path, data) {
  return fetch(path, { method: "POST", headers: { "content-type": "application/json" }, body: JSON.stringify(data) });
}

let exampleNames = [];

async function load(name) {
  // only a listed name is fetched: "." or ".." would be resolved by the browser to another path
  const answer = exampleNames.includes(name) ? await fetch(`/v1/examples/${encodeURIComponent(name)}`) : null;
  if (!answer || !answer.ok) {
    fail(`no example '${name}'; known: ${exampleNames.join(", ")}`);
    return;
  }
  $("spec").value = JSON.stringify(await answer.json(), null, 2);
  $("example").value = name;
  history.replaceState(null, "", `/viewer?example=${encodeURIComponent(name)}`); // a link one can share
  await solve();
}

async function start() {
  exampleNames = await (await fetch("/v1/examples")).json();
  for (const name of exampleNames) $("example").append(new Option(name, name));
  $("example").addEventListener("change", (e) => e.target.value && load(e.target.value));
  $("solve").addEventListener("click", solve);
  $("upload").addEventListener("change", async (e) => {
    const file = e.target.files[0];
    if (file) {
      $("spec").value = await file.text();
      await solve();
    }
  });
  const asked = new URLSearchParams(location.search).get("example");
  if (asked) await load(asked);
  document.body.dataset.ready = "true"; // for tests: the page has done its first work
}

start();
