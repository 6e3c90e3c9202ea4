// The LOGOS dashboard page: the live stream drawn as it comes, and the boxes that ask the services.
import cytoscape from "/vendor/cytoscape.mjs";
import * as THREE from "three";
import { OrbitControls } from "/vendor/OrbitControls.js";

const $ = (id) => document.getElementById(id);
const el = (tag, attrs = {}, ...children) => {
  const node = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) k === "class" ? (node.className = v) : node.setAttribute(k, v);
  for (const c of children) node.append(c);
  return node;
};
const fact = (f) => `${f.predicate}(${f.args.join(", ")})`;
const round = (x) => Math.round(x * 100) / 100;

async function api(body) {
  const response = await fetch("/api", {
    method: "POST", headers: { "Content-Type": "application/json" }, body: JSON.stringify(body),
  });
  return response.json();
}

// ---------------------------------------------------------------------------- goal and stages
const FINAL = { achieved: "goal achieved", failed: "goal failed", rehearsed: "plan rehearsed" };
const stepStatus = {};  // by plan id, by step: what its stages said last

function showGoal(goal) {
  $("stages").replaceChildren();
  $("goal-status").textContent = "working";
  $("goal-status").className = "status";
  for (const stage of goal.stages) showStage(stage);
}

function showStage(p) {
  const last = $("stages").dataset.goal;
  if (last !== p.goal_id) {
    $("stages").replaceChildren();
    $("stages").dataset.goal = p.goal_id;
  }
  $("stages").append(el("li", { "data-stage": p.stage }, el("span", { class: `stage ${p.stage}` }, p.stage), " ",
    p.message));
  $("stages").lastChild.scrollIntoView({ block: "nearest" });
  const status = $("goal-status");
  if (p.stage !== "recorded") {  // the recording is written after the outcome: the outcome stays
    status.textContent = FINAL[p.stage] || `working: ${p.stage}`;
    status.className = `status ${p.stage}`;
  }
  $("goal-summary").textContent = p.stage === "received" ? p.message : $("goal-summary").textContent;
  if (p.step !== null && p.step !== undefined && p.plan_id) {
    const mark = { executing: "executing", executed: p.failure ? "failed" : "done", imagined: "failed", mismatch: "failed" };
    if (mark[p.stage]) (stepStatus[p.plan_id] ||= {})[p.step] = mark[p.stage];
    paintSteps();
  }
}

// ---------------------------------------------------------------------------- the plan graph
let currentPlan = "";
const planGraph = cytoscape({
  container: $("plan-graph"),
  style: [
    { selector: "node", style: { label: "data(label)", "text-wrap": "wrap", "text-max-width": 190, "font-size": 12,
      "text-valign": "center", shape: "round-rectangle", width: 200, height: 40, "background-color": "#dce6f7",
      "border-width": 1, "border-color": "#2d6cdf" } },
    { selector: "node.terminal", style: { "background-color": "#eef0f3", "border-color": "#9aa4b1", width: 60 } },
    { selector: "node.executing", style: { "background-color": "#fff2c2" } },
    { selector: "node.done", style: { "background-color": "#cdebd8", "border-color": "#2e8b57" } },
    { selector: "node.failed", style: { "background-color": "#f5d0cb", "border-color": "#b03a2e" } },
    { selector: "node:selected", style: { "border-width": 3 } },
    { selector: "edge", style: { "curve-style": "bezier", "target-arrow-shape": "triangle", width: 1.5,
      "font-size": 8, label: "data(label)", "text-rotation": "autorotate", color: "#2d4e8a" } },
    { selector: "edge.causal", style: { "line-color": "#2d6cdf", "target-arrow-color": "#2d6cdf" } },
    { selector: "edge.from-init", style: { "text-opacity": 0, width: 1, "line-color": "#a9c1ee", "target-arrow-color": "#a9c1ee" } },
    { selector: "edge.from-init:selected, edge.from-init.hover", style: { "text-opacity": 1 } },
    { selector: "edge.order", style: { "line-style": "dashed", "line-color": "#9aa4b1", "target-arrow-color": "#9aa4b1" } },
  ],
  userZoomingEnabled: true,
});

function showPlan(item) {
  currentPlan = item.plan_id;
  $("plan-id").textContent = item.plan_id.slice(0, 8);
  const { steps, causal_links: links, precedes } = item.plan;
  const name = (i) => (i === -1 ? "init" : i === -2 ? "goal" : `s${i}`);
  const elements = [
    { data: { id: "init", label: "INIT" }, classes: "terminal" },
    { data: { id: "goal", label: "GOAL" }, classes: "terminal" },
    ...steps.map((s) => ({ data: { id: `s${s.index}`, step: s.index, label: `${s.index}: ${s.schema}(${s.args.join(", ")})` },
      classes: "step" })),
  ];
  const linked = new Set();
  links.forEach((l, i) => {
    linked.add(`${l.producer}>${l.consumer}`);
    elements.push({ data: { id: `l${i}`, source: name(l.producer), target: name(l.consumer),
      label: (l.negated ? "not " : "") + fact(l.fact) }, classes: l.producer === -1 ? "causal from-init" : "causal" });
  });
  precedes.filter((o) => !linked.has(`${o.before}>${o.after}`)).forEach((o, i) => {
    elements.push({ data: { id: `o${i}`, source: name(o.before), target: name(o.after), label: "" }, classes: "order" });
  });
  planGraph.elements().remove();
  planGraph.add(elements);
  planGraph.layout({ name: "preset", positions: layered(planGraph), fit: true, padding: 20 }).run();
  paintSteps();
}

// rows by the longest chain of links and orderings from INIT, so every edge points down
function layered(graph) {
  const level = { init: 0 };
  const order = graph.nodes(".step").map((n) => n.id()).sort((a, b) => a.slice(1) - b.slice(1));
  for (const id of [...order, "goal"]) {
    const before = graph.getElementById(id).incomers("edge").map((e) => level[e.source().id()] ?? 0);
    level[id] = 1 + Math.max(0, ...before);
  }
  const rows = {};
  for (const [id, row] of Object.entries(level)) (rows[row] ||= []).push(id);
  const positions = {};
  for (const [row, ids] of Object.entries(rows)) {
    ids.forEach((id, i) => { positions[id] = { x: (i - (ids.length - 1) / 2) * 230, y: row * 75 }; });
  }
  return positions;
}

function paintSteps() {
  planGraph.nodes(".step").forEach((n) => {
    n.removeClass("executing done failed");
    const status = (stepStatus[currentPlan] || {})[n.data("step")];
    if (status) n.addClass(status);
  });
}

planGraph.on("mouseover", "edge.from-init", (e) => e.target.addClass("hover"));
planGraph.on("mouseout", "edge.from-init", (e) => e.target.removeClass("hover"));
planGraph.on("tap", "node.step", (event) => {
  $("why-step").value = event.target.data("step");
  $("why-before").value = "";
  askWhy();
});

async function askWhy() {
  if (!currentPlan) {
    $("why-answer").replaceChildren(el("p", { class: "muted" }, "no plan yet"));
    return;
  }
  const before = $("why-before").value;
  const reply = await api({ type: "why", plan_id: currentPlan, step: Number($("why-step").value),
    before: before === "" ? null : Number(before) });
  if (reply.type === "why_answer") {
    $("why-answer").replaceChildren(...reply.sentences.map((s) => el("p", {}, s)));
  } else {
    $("why-answer").replaceChildren(el("p", { class: "error" }, reply.message));
  }
}

$("why-form").addEventListener("submit", (e) => { e.preventDefault(); askWhy(); });

// ---------------------------------------------------------------------------- the request box
let pending = { utterance: "", choices: [] };

async function send(confirmed = false) {
  const reply = await api({ type: "request", utterance: pending.utterance, choices: pending.choices, confirmed });
  const box = $("request-reply");
  switch (reply.type) {
    case "goal_started":
      box.replaceChildren(el("p", { "data-goal": reply.goal_id }, "goal ", el("code", {}, reply.parsed.text),
        reply.queue_position ? ` (queued behind ${reply.queue_position})` : ""));
      break;
    case "needs_confirmation": {
      const yes = el("button", { type: "button", class: "choice" }, "yes, do it");
      yes.onclick = () => send(true);
      box.replaceChildren(el("p", {}, "Did you mean ", el("code", {}, reply.parsed.text), "?"), yes);
      break;
    }
    case "clarification": {
      const buttons = reply.candidates.map((candidate) => {
        const b = el("button", { type: "button", class: "choice", "data-candidate": candidate }, candidate);
        b.onclick = () => { pending.choices = [...pending.choices, { words: reply.words, entity: candidate }]; send(); };
        return b;
      });
      box.replaceChildren(el("p", {}, reply.question), ...buttons);
      break;
    }
    default:
      box.replaceChildren(el("p", { class: "error" }, reply.message));
  }
}

$("request-form").addEventListener("submit", (e) => {
  e.preventDefault();
  pending = { utterance: $("request").value, choices: [] };
  $("request-reply").replaceChildren(el("p", { class: "muted" }, "asking hermes…"));
  send();
});

// ---------------------------------------------------------------------------- the world in 3D
const view = $("world");
const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(window.devicePixelRatio);
view.append(renderer.domElement);
const scene3d = new THREE.Scene();
scene3d.background = new THREE.Color("#dde3ea");
const camera = new THREE.PerspectiveCamera(40, 1, 0.01, 20);
camera.up.set(0, 0, 1);
camera.position.set(0.9, -1.2, 1.15);
const controls = new OrbitControls(camera, renderer.domElement);
controls.target.set(0, 0, 0.42);
controls.update();
scene3d.add(new THREE.HemisphereLight("#ffffff", "#8090a0", 2.2));
const sun = new THREE.DirectionalLight("#ffffff", 1.6);
sun.position.set(0.5, -0.8, 2);
scene3d.add(sun);

const bodies = {};
const box = (size, colour) => new THREE.Mesh(new THREE.BoxGeometry(...size),
  new THREE.MeshStandardMaterial({ color: new THREE.Color(colour || "#888888"), roughness: 0.7 }));
const sizeOf = (e, fallback) => e.size.map((v, i) => (v === null ? fallback[i] : v));

function buildScene(items) {
  for (const obj of Object.values(bodies)) scene3d.remove(obj);
  for (const key of Object.keys(bodies)) delete bodies[key];
  for (const e of items) {
    const pos = e.position.map((v) => v || 0);
    let obj = null;
    if (e.kind === "Table" || e.kind === "Surface") {
      const size = sizeOf(e, [0.8, 0.8, 0.05]);
      obj = box(size, "#a98a6a");
      obj.position.set(pos[0], pos[1], e.position[2] === null ? 0.375 : pos[2]);
    } else if (e.kind === "Bin") {
      obj = openBox(sizeOf(e, [0.16, 0.16, 0.07]), e.colour || "#4050c0");
    } else if (e.kind === "Gripper") {
      obj = gripper();
    } else if (e.kind === "Block" || e.kind === "Obstacle") {
      obj = box(sizeOf(e, [0.04, 0.04, 0.04]), e.colour);
      obj.position.set(...pos);
    }
    if (obj) {
      obj.name = e.name;
      bodies[e.name] = obj;
      scene3d.add(obj);
    }
  }
}

function openBox([sx, sy, sz], colour) {
  const group = new THREE.Group();
  const wall = 0.01;
  const parts = [
    [[sx, sy, wall], [0, 0, wall / 2]],
    [[wall, sy, sz], [-sx / 2 + wall / 2, 0, sz / 2]], [[wall, sy, sz], [sx / 2 - wall / 2, 0, sz / 2]],
    [[sx, wall, sz], [0, -sy / 2 + wall / 2, sz / 2]], [[sx, wall, sz], [0, sy / 2 - wall / 2, sz / 2]],
  ];
  for (const [size, at] of parts) {
    const part = box(size, colour);
    part.position.set(...at);
    group.add(part);
  }
  return group;
}

function gripper() {
  const group = new THREE.Group();
  const carriage = box([0.06, 0.1, 0.02], "#39424e");
  carriage.name = "carriage";
  const left = box([0.02, 0.01, 0.06], "#5d6875");
  const right = box([0.02, 0.01, 0.06], "#5d6875");
  left.name = "left";
  right.name = "right";
  group.add(carriage, left, right);
  group.userData.fingers = [left, right];
  return group;
}

function place(poses, tool, opening) {
  for (const [name, pose] of Object.entries(poses)) {
    const obj = bodies[name];
    if (!obj) continue;
    if (obj.userData.fingers) {
      const t = tool || pose.position;
      obj.position.set(t[0], t[1], t[2]);
      obj.getObjectByName("carriage").position.set(0, 0, pose.position[2] - t[2] + 0.04);
      const [left, right] = obj.userData.fingers;
      left.position.set(0, opening / 2 + 0.005, 0.01);
      right.position.set(0, -opening / 2 - 0.005, 0.01);
      continue;
    }
    obj.position.set(...pose.position);
    const [w, x, y, z] = pose.quaternion;
    obj.quaternion.set(x, y, z, w);
  }
}

function showWorld(item) {
  const s = item.state;
  place(s.poses, s.tool_position, s.gripper_opening);
  $("world-time").textContent = `t = ${round(s.time)} s (${item.source})`;
  $("world-facts").textContent = s.facts.map(fact).join("  ");
}

// frames arrive in bursts (the physics runs faster than real time): play them at simulated speed
const frames = [];
let playClock = null;
let lastTick = performance.now();

function animate(now) {
  const dt = (now - lastTick) / 1000;
  lastTick = now;
  if (frames.length) {
    if (playClock === null || frames[0].time < playClock - 1 || frames[frames.length - 1].time - playClock > 3) {
      playClock = frames[0].time;
    }
    playClock += dt;
    let frame = null;
    while (frames.length && frames[0].time <= playClock) frame = frames.shift();
    if (frame) {
      place(frame.poses, frame.tool_position, frame.gripper_opening);
      $("world-time").textContent = `t = ${round(frame.time)} s (moving)`;
    }
  } else {
    playClock = null;
  }
  const { clientWidth: w, clientHeight: h } = view;
  if (renderer.domElement.width !== Math.floor(w * window.devicePixelRatio)) {
    renderer.setSize(w, h);
    camera.aspect = w / h;
    camera.updateProjectionMatrix();
  }
  renderer.render(scene3d, camera);
  requestAnimationFrame(animate);
}
requestAnimationFrame(animate);

// ---------------------------------------------------------------------------- the HCG explorer
const nodeGraph = cytoscape({
  container: $("node-graph"),
  style: [
    { selector: "node", style: { label: "data(label)", "font-size": 9, "background-color": "#7a4fd1", width: 14, height: 14 } },
    { selector: "node.centre", style: { "background-color": "#2d6cdf", width: 22, height: 22 } },
    { selector: "edge", style: { "curve-style": "bezier", "target-arrow-shape": "triangle", width: 1,
      label: "data(label)", "font-size": 7, "line-color": "#b8c0ca", "target-arrow-color": "#b8c0ca" } },
  ],
});
const nodeName = (n) => n.properties.name || `${n.labels[0]} ${n.uuid.slice(0, 6)}`;

$("search-form").addEventListener("submit", async (e) => {
  e.preventDefault();
  const reply = await api({ type: "search", text: $("search").value });
  if (reply.type !== "search_reply") {
    $("hits").replaceChildren(el("li", { class: "error" }, reply.message));
    return;
  }
  $("hits").replaceChildren(...reply.hits.map((hit) => {
    const link = el("a", { "data-uuid": hit.uuid }, hit.name);
    link.onclick = () => explore(hit);
    return el("li", {}, link, ` ${hit.labels[0]} · ${round(hit.score)}`);
  }));
});

async function explore(hit) {
  const reply = await api({ type: "neighbourhood", uuid: hit.uuid });
  if (reply.type !== "subgraph") {
    $("node-detail").replaceChildren(el("p", { class: "error" }, reply.message));
    return;
  }
  const ids = new Set(reply.nodes.map((n) => n.uuid));
  nodeGraph.elements().remove();
  nodeGraph.add([
    ...reply.nodes.map((n) => ({ data: { id: n.uuid, label: nodeName(n) }, classes: n.uuid === hit.uuid ? "centre" : "" })),
    ...reply.rels.filter((r) => ids.has(r.start) && ids.has(r.end)).map((r, i) => ({
      data: { id: `r${i}`, source: r.start, target: r.end, label: r.type } })),
  ]);
  nodeGraph.layout({ name: "cose", animate: false }).run();
  const detail = [el("h3", {}, `${hit.name} (${hit.labels.join(", ")})`)];
  if (hit.labels.includes("Entity")) {
    const history = await api({ type: "history", entity: hit.name });
    if (history.type === "entity_history") {
      detail.push(el("p", {}, "holds now: ", el("code", {}, history.current.join(", ") || "nothing")));
      detail.push(el("p", {}, "held before: ", el("code", {}, history.earlier.join(", ") || "nothing")));
      const seen = history.seen.map((s) => el("li", {}, `${s.stage}${s.step === null ? "" : ` ${s.step}`}: `,
        el("code", {}, s.facts.join(", "))));
      if (seen.length) detail.push(el("p", {}, "seen as the goals ran:"), el("ol", {}, ...seen));
    }
  }
  $("node-detail").replaceChildren(...detail);
}

// ---------------------------------------------------------------------------- validation failures
function showRejection(r) {
  const list = $("rejections");
  if (list.querySelector(".muted")) list.replaceChildren();
  list.prepend(el("li", {}, el("strong", {}, r.reason || "a change"), ` (${r.nodes} nodes, ${r.rels} relationships) refused:`,
    el("ul", {}, ...r.violations.map((v) => el("li", {}, el("code", {}, `${v.focus_node}${v.path ? ` ${v.path}` : ""}`),
      `: ${v.message}`)))));
}

// ---------------------------------------------------------------------------- the live stream
const stream = new EventSource("/events");
const on = (kind, fn) => stream.addEventListener(kind, (e) => fn(JSON.parse(e.data)));
stream.onopen = () => { $("connection").textContent = "live"; $("connection").className = "badge live"; };
stream.onerror = () => { $("connection").textContent = "reconnecting…"; $("connection").className = "badge down"; };
on("scene", (s) => buildScene(s.entities));
on("world", showWorld);
let framesSeen = 0;
on("frame", (f) => { framesSeen += 1; frames.push(f); });
on("goal", showGoal);
on("progress", showStage);
on("plan", showPlan);
on("rejection", showRejection);
window.logos = { planGraph, nodeGraph, bodies, framesSeen: () => framesSeen };
