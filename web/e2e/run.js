// End-to-end test of the UI: a real flatland-server on synthetic:two_level serving web/dist,
// driven in Debian's Chromium (WebGL through SwiftShader) with playwright-core.
//   node e2e/run.js --server BUILD/bin/flatland-server --root SOURCE_DIR --out DIR
// Checks: no console errors; the canvas shows the label colours and the HUD polygons > 0;
// dragging the joystick sends teleop commands (the server counts them) and a path appears;
// the aggressiveness slider changes the plan; the page reconnects and resumes after the
// server restarts; on a --source robot server the panel says the robot is offline, online
// while flatland-robot pushes frames (its camera's view in the panel), and offline again when
// that robot is killed.
// Screenshots go to --out.
import { spawn } from "node:child_process";
import { mkdirSync } from "node:fs";
import { dirname, join } from "node:path";
import { chromium } from "playwright-core";

import { CHROMIUM_FLAGS, fail, parseArgs, startServer as startServerIn, stopServer, waitFor } from "./server.js";

const args = parseArgs(process.argv.slice(2));
const root = args.root;
const out = args.out ?? "e2e-artifacts";
mkdirSync(out, { recursive: true });

function startServer(port, source = ["--source", "synthetic:two_level"]) {
  return startServerIn(args.server, root, port, ["--set", "service.control_token=e2e", ...source]);
}

const hudNumber = (page, id) => page.$eval(`#${id}`, (e) => Number(e.textContent));

// Pixels of the WebGL canvas whose colour is the label's hue (lit, so only the hue counts).
function countLabelPixels(page) {
  return page.evaluate(() => {
    const canvas = document.getElementById("view");
    const copy = document.createElement("canvas");
    copy.width = canvas.width;
    copy.height = canvas.height;
    const g = copy.getContext("2d");
    g.drawImage(canvas, 0, 0);
    const data = g.getImageData(0, 0, copy.width, copy.height).data;
    let ground = 0, level = 0, vertical = 0;
    for (let i = 0; i < data.length; i += 4) {
      const [r, gr, b] = [data[i], data[i + 1], data[i + 2]];
      if (gr > r + 50 && gr > b + 50) ground++;
      if (r > 120 && gr > 110 && b < 0.5 * gr && Math.abs(r - gr) < 60) level++;
      if (r > gr + 60 && r > b + 60) vertical++;
    }
    return { ground, level, vertical };
  });
}

async function metric(port, name) {
  const text = await (await fetch(`http://127.0.0.1:${port}/metrics`)).text();
  const m = new RegExp(`^${name} (\\S+)$`, "m").exec(text);
  return m ? Number(m[1]) : 0;
}

async function setAggressiveness(page, value) {
  await page.$eval("#aggressiveness", (e, v) => {
    e.value = String(v);
    e.dispatchEvent(new Event("input"));
  }, value);
}

// The first plan that answers a teleop command sent after this call (so with the settings of
// now, not of a command already in flight).
async function nextPlan(page) {
  const sent = await page.evaluate(() => window.flatland.lastTeleopSeq);
  return waitFor(`a plan answering a command after #${sent}`, () =>
    page.evaluate((after) => {
      const p = window.flatland.lastPlan;
      if (!p || Number(p.requestSeq) <= after) return null;
      return { id: Number(p.planId), cost: p.totalCost, waypoints: p.segments.flatMap((s) => s.waypoints.map((w) => [w.x, w.y])) };
    }, sent), 20000);
}

let { server, port } = await startServer(0);
const browser = await chromium.launch({ executablePath: "/usr/bin/chromium", args: CHROMIUM_FLAGS });
let exitCode = 0;
try {
  const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
  const errors = [];
  page.on("console", (m) => m.type() === "error" && errors.push(m.text()));
  page.on("pageerror", (e) => errors.push(String(e)));
  await page.goto(`http://127.0.0.1:${port}/`);

  await waitFor("polygons in the HUD", async () => {
    if (errors.length > 0) fail(`console errors: ${errors.join("\n")}`);
    return (await hudNumber(page, "hud-polygons")) > 0;
  });
  // More of the map arrives and renders: enough ground colour on the canvas.
  const pixels = await waitFor("ground colour on the canvas", async () => {
    const counted = await countLabelPixels(page);
    return counted.ground >= 2000 && counted;
  });
  await page.screenshot({ path: join(out, "ui-map.png") });
  console.log(`map: ${await hudNumber(page, "hud-polygons")} polygons, label pixels ${JSON.stringify(pixels)}`);
  // The schematic view draws every polygon in its label's colour: the walls turn red.
  await page.selectOption("#view-mode", "1");
  await waitFor("schematic polygons", async () => (await hudNumber(page, "hud-polygons")) > 0);
  const schematic = await waitFor("the schematic view's ground and vertical colours", async () => {
    const counted = await countLabelPixels(page);
    return counted.ground >= 2000 && counted.vertical >= 200 && counted;
  });
  await page.screenshot({ path: join(out, "ui-schematic.png") });
  console.log(`schematic view: label pixels ${JSON.stringify(schematic)}`);
  await page.selectOption("#view-mode", "3");

  // Drive: take control, hold the joystick forward.
  await page.fill("#token", "e2e");
  await page.click("#take-control");
  const stick = await page.$("#joystick");
  const box = await stick.boundingBox();
  const cx = box.x + box.width / 2, cy = box.y + box.height / 2;
  await page.mouse.move(cx, cy);
  await page.mouse.down();
  await page.mouse.move(cx, cy - 55, { steps: 5 });
  await waitFor("a planned path", () => page.evaluate(() => window.flatland.lastPlan !== null), 20000);
  const commands = await metric(port, "flatland_teleop_commands_total");
  console.log(`teleop commands counted by the server: ${commands}`);
  if (!(commands > 0)) fail("the server counted no teleop commands");
  await page.screenshot({ path: join(out, "ui-plan.png") });

  // Aggressiveness: low and high give different plans for the same joystick.
  await setAggressiveness(page, 0.05);
  const low = await nextPlan(page);
  await setAggressiveness(page, 0.95);
  const high = await nextPlan(page);
  console.log(`plans: aggressiveness 0.05 cost ${low?.cost}, 0.95 cost ${high?.cost}`);
  if (!low || !high || low.id === high.id) fail("no new plan after moving the aggressiveness slider");
  if (JSON.stringify(low.waypoints) === JSON.stringify(high.waypoints) && low.cost === high.cost)
    fail("the aggressiveness slider did not change the plan");
  await page.mouse.up();
  await page.click("#release-control");
  if (errors.length > 0) fail(`console errors: ${errors.join("\n")}`);

  // A phone-sized viewport keeps the HUD, the panel and the joystick on screen, apart.
  await page.setViewportSize({ width: 390, height: 844 });
  await waitFor("the phone layout", () => page.evaluate(() => window.innerWidth === 390));
  const boxes = {};
  for (const id of ["hud", "panel", "joystick"]) boxes[id] = await (await page.$(`#${id}`)).boundingBox();
  await page.screenshot({ path: join(out, "ui-phone.png") });
  const inside = (b) => b.x >= 0 && b.y >= 0 && b.x + b.width <= 390 && b.y + b.height <= 844;
  const apart = (a, b) => a.x + a.width <= b.x || b.x + b.width <= a.x || a.y + a.height <= b.y || b.y + b.height <= a.y;
  if (!Object.values(boxes).every(inside)) fail(`on a phone viewport a control is off screen: ${JSON.stringify(boxes)}`);
  if (!apart(boxes.hud, boxes.panel) || !apart(boxes.panel, boxes.joystick) || !apart(boxes.hud, boxes.joystick))
    fail(`on a phone viewport controls overlap: ${JSON.stringify(boxes)}`);
  await page.setViewportSize({ width: 1280, height: 800 });

  // Restart the server on the same port: the page reconnects and streams the map again.
  await stopServer(server);
  await waitFor("the page to notice", async () => (await page.textContent("#hud-connection")) !== "connected", 10000);
  ({ server } = await startServer(port));
  await waitFor("reconnection", async () => (await page.textContent("#hud-connection")) === "connected", 20000);
  await waitFor("polygons after reconnecting", async () => (await hudNumber(page, "hud-polygons")) > 0);
  await page.screenshot({ path: join(out, "ui-reconnected.png") });
  console.log("reconnected and streaming again");

  // A robot's server: offline until a robot pushes, online while it does, offline once killed.
  await stopServer(server);
  ({ server } = await startServer(port, ["--source", "robot", "--set", "service.robot_token=e2e-robot"]));
  const robotState = () => page.textContent("#robot-state");
  await waitFor("robot offline before any robot", async () => (await robotState()) === "robot offline", 20000);
  const robot = spawn(join(dirname(args.server), "flatland-robot"), [
    "--url", `ws://127.0.0.1:${port}/robot`, "--token", "e2e-robot", "--realtime",
    "--source", `synthetic:${join(root, "config/worlds/flat.yaml")}`,
  ], { stdio: ["ignore", "ignore", "inherit"] });
  await waitFor("robot online", async () => (await robotState()).startsWith("robot: online"), 20000);
  await waitFor("the robot's frames mapped", async () => (await hudNumber(page, "hud-polygons")) > 0);
  // Its camera's view shows in the panel, decoded at the server's preview width.
  const cameraWidth = await waitFor("the robot's camera in the panel", () =>
    page.$eval("#robot-camera", (img) => !img.hidden && img.complete && img.naturalWidth), 20000);
  if (cameraWidth !== 320) fail(`the camera view is ${cameraWidth} px wide, not 320`);
  await page.screenshot({ path: join(out, "ui-robot.png") });
  const killed = Date.now();
  robot.kill("SIGKILL");
  await waitFor("robot offline after the kill", async () => (await robotState()) === "robot offline", 10000);
  console.log(`robot link: online while pushing; "robot offline" ${Date.now() - killed} ms after the kill`);
} catch (error) {
  console.error(`e2e: ${error.message}`);
  exitCode = 1;
} finally {
  await browser.close();
  await stopServer(server);
}
process.exit(exitCode);
