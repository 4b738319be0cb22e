// Flatland teleoperation UI: connects to the server that served the page, streams the map
// into the three.js view, shows the robot, its plan and the HUD, and drives under the
// control lease.
import "./style.css";
import { Connection } from "./connection.js";
import { createDecoder } from "./decoder.js";
import { Hud } from "./hud.js";
import { MapState } from "./map_state.js";
import { DriveInput } from "./controls.js";
import { MapView } from "./scene.js";
import { GAIT_COLORS, GAIT_NAMES, LABEL_COLORS, LABEL_NAMES, RobotLinkState, robotText } from "./protocol.js";

const $ = (id) => document.getElementById(id);
const COMMAND_PERIOD_MS = 200; // well inside the server's 500 ms deadman

const view = new MapView($("view"));
const hud = new Hud();
const decode = createDecoder();
const map = new MapState(
  (chunk) => decode(chunk),
  ({ added, removed }) => {
    for (const { id } of removed) view.removeChunk(id);
    for (const { id, chunk } of added) if (chunk.geometry) view.addChunk(id, chunk.geometry);
  },
);
const page = new URLSearchParams(location.search);
// ?token=T (the view token) and, on a relay of several robots, ?robot=NAME pass on to /ws.
const wsQuery = new URLSearchParams();
for (const key of ["token", "robot"]) if (page.get(key)) wsQuery.set(key, page.get(key));
const wsUrl = `${location.protocol === "https:" ? "wss" : "ws"}://${location.host}/ws${`${wsQuery}` ? `?${wsQuery}` : ""}`;

// What tests and the console may inspect.
// lastTeleopSeq: the sequence number of the newest teleop command sent (plans answer it).
const state = { map, lastPlan: null, robotState: null, teleopSent: 0, lastTeleopSeq: 0, controlling: false, errors: [], cameraImages: 0 };
window.flatland = state;

// The robot camera's view: a few images a second are enough to see where it is going, and
// they share the viewer's byte budget with the map.
const CAMERA_RATE_HZ = 2;

function subscribe() {
  const haveVersion = map.complete ? map.version : 0n;
  connection.send({
    case: "subscribe",
    value: {
      budgetBytesPerS: BigInt($("budget").value),
      viewMode: Number($("view-mode").value),
      haveVersion,
      cameraRateHz: CAMERA_RATE_HZ,
    },
  });
}

let cameraUrl = null;
function showCamera(image) {
  if (cameraUrl) URL.revokeObjectURL(cameraUrl);
  cameraUrl = URL.createObjectURL(new Blob([image.jpeg], { type: "image/jpeg" }));
  const img = $("robot-camera");
  img.src = cameraUrl;
  img.hidden = false;
  state.cameraImages += 1;
}

const connection = new Connection(wsUrl, {
  open: () => {},
  close: () => {},
  message: (message) => {
    const { case: kind, value } = message.body;
    if (kind === "hello") {
      // A server that restarted with an older map than ours: start from scratch.
      if (value.mapVersion < map.version) map.clear();
      subscribe();
    } else if (kind === "mapDelta") {
      map.apply(value).catch((error) => {
        state.errors.push(String(error.message));
        map.clear();
        subscribe();
      });
    } else if (kind === "robotState") {
      state.robotState = value;
      if (value.tWB) view.setRobot(value.tWB);
      $("robot-state").textContent = robotText(value);
      const offline = value.robotLink === RobotLinkState.ROBOT_LINK_OFFLINE;
      $("robot-state").className = offline ? "offline" : value.stopped ? "stopped" : "";
    } else if (kind === "plan") {
      if (value.segments.length > 0) {
        state.lastPlan = value;
        view.setPlan(value);
      }
      $("plan-state").textContent =
        `plan ${value.planId}: ${value.segments.length} segments, cost ${value.totalCost.toFixed(2)}, ` +
        `${value.planningTimeMs.toFixed(1)} ms${value.message ? ` (${value.message})` : ""}`;
    } else if (kind === "stats") {
      hud.stats(value);
    } else if (kind === "cameraImage") {
      showCamera(value);
    } else if (kind === "error") {
      $("control-state").textContent = `refused: ${value.message}`;
      if (value.code === 2 || value.code === 4) stopControlling();
    }
  },
});

// ------------------------------------------------------------------------------ driving
const drive = new DriveInput($("joystick"), $("joystick-knob"));
let controlToken = "";
let pointTarget = null;
let commandTimer = null;

function stopControlling() {
  state.controlling = false;
  clearInterval(commandTimer);
  commandTimer = null;
  $("take-control").disabled = false;
  $("release-control").disabled = true;
}

function sendCommand() {
  const aggressiveness = Number($("aggressiveness").value);
  const intent = drive.intent();
  let body;
  if (intent) {
    pointTarget = null;
    body = { case: "directionRad", value: Math.atan2(-intent.x, intent.y) };
  } else if (pointTarget) {
    body = { case: "pointTarget", value: pointTarget };
  } else {
    body = { case: "stop", value: true };
  }
  const speed = intent ? Math.min(1, Math.hypot(intent.x, intent.y)) : 0;
  const seq = connection.send({ case: "teleop", value: { controlToken, aggressiveness, speed, intent: body } });
  if (seq !== null) {
    state.teleopSent += 1;
    state.lastTeleopSeq = Number(seq);
  }
}

$("take-control").addEventListener("click", () => {
  controlToken = $("token").value;
  state.controlling = true;
  $("take-control").disabled = true;
  $("release-control").disabled = false;
  $("control-state").textContent = "you have control";
  commandTimer = setInterval(sendCommand, COMMAND_PERIOD_MS);
});
$("release-control").addEventListener("click", () => {
  stopControlling();
  $("control-state").textContent = "viewing (control released)";
});
$("aggressiveness").addEventListener("input", () => {
  $("aggressiveness-value").textContent = Number($("aggressiveness").value).toFixed(2);
});
$("view").addEventListener("click", (event) => {
  if (!state.controlling) return;
  const point = view.pick(event.clientX, event.clientY);
  if (point) pointTarget = { x: point.x, y: point.y, z: point.z };
});
$("view").addEventListener("pointermove", (event) => {
  const tip = view.segmentAt(event.clientX, event.clientY);
  const tooltip = $("tooltip");
  tooltip.style.display = tip ? "block" : "none";
  if (tip) {
    tooltip.textContent = tip;
    tooltip.style.left = `${event.clientX + 12}px`;
    tooltip.style.top = `${event.clientY + 12}px`;
  }
});
$("budget").addEventListener("change", subscribe);
$("view-mode").addEventListener("change", () => {
  map.clear();
  subscribe();
});
$("camera-mode").addEventListener("change", () => view.setCameraMode($("camera-mode").value));

// ------------------------------------------------------------------------------ legend
$("legend").innerHTML =
  Object.entries(LABEL_NAMES)
    .map(([label, name]) => `<span><i style="background: rgb(${LABEL_COLORS[label].join(",")})"></i>${name}</span>`)
    .join("") +
  Object.entries(GAIT_NAMES)
    .map(([gait, name]) => `<span><i class="line" style="background: #${GAIT_COLORS[gait].toString(16).padStart(6, "0")}"></i>${name}</span>`)
    .join("");

// ------------------------------------------------------------------------------ render loop
let frames = 0;
let fps = 0;
let fpsSince = performance.now();
function frame(now) {
  view.render();
  frames += 1;
  if (now - fpsSince >= 1000) {
    fps = (frames * 1000) / (now - fpsSince);
    frames = 0;
    fpsSince = now;
  }
  hud.update({ connection, map, fps });
  requestAnimationFrame(frame);
}
requestAnimationFrame(frame);
