// End-to-end test of driving the simulated robot from the browser: a real flatland-server on
// sim:two_level, the UI in Debian's Chromium. The operator takes control and holds the
// joystick towards the stair flight, first at aggressiveness 0.1: for 40 s of simulated time
// the robot walks to the flight's foot and stays on the ground floor. Then at aggressiveness 1:
// it climbs to the upper floor (its true base up by at least 1.0 m) within 120 s of simulated
// time, with no collision. Each time, letting go of the joystick (the UI then sends stops)
// stops it within the deadman timeout, measured in its true pose.
//   node e2e/sim_stairs.js --server BUILD/bin/flatland-server --root SOURCE_DIR --out DIR
// Screenshots go to --out.
import { createWriteStream, mkdirSync, writeFileSync } from "node:fs";
import { join } from "node:path";
import { chromium } from "playwright-core";

import { CHROMIUM_FLAGS, fail, parseArgs, startServer, stopServer, waitFor } from "./server.js";

const args = parseArgs(process.argv.slice(2));
const out = args.out ?? "e2e-artifacts";
mkdirSync(out, { recursive: true });
// sim:two_level's world (config/worlds/two_level.yaml): the flight's foot, and its top.
const FLIGHT_FOOT = [4.2, -1];
const FLIGHT_TOP = [5.7, -1];
const TIMID_S = 40; // simulated seconds the timid joystick is held
const LIMIT_S = 120; // simulated seconds to reach the upper floor
const DEADMAN_S = 0.5; // service.deadman_timeout_ms
const TICK_S = 0.1; // the motion command's tick

async function simStatus(port) {
  const status = await (await fetch(`http://127.0.0.1:${port}/api/v1/status`)).json();
  const sim = status.sim_robot;
  if (!sim) fail(`the server runs no simulated robot: ${JSON.stringify(status)}`);
  return { pose: sim.pose, seconds: sim.frames / sim.frame_rate_hz, collisions: sim.collisions, mapped: status.map.polygons };
}

const where = (s) => `(${s.pose.slice(0, 3).map((v) => v.toFixed(2)).join(", ")})`;

// Sets the aggressiveness slider and holds the joystick towards `towards` (x, y in W) from the
// robot's pose in `now`: the joystick's direction is the robot's (up is ahead, left is left).
async function holdJoystick(page, now, towards, aggressiveness) {
  await page.$eval(
    "#aggressiveness",
    (e, value) => {
      e.value = String(value);
      e.dispatchEvent(new Event("input"));
    },
    aggressiveness,
  );
  const [x, y, , heading] = now.pose;
  const direction = Math.atan2(towards[1] - y, towards[0] - x) - heading;
  const box = await (await page.$("#joystick")).boundingBox();
  const cx = box.x + box.width / 2, cy = box.y + box.height / 2, reach = 0.45 * box.width;
  await page.mouse.move(cx, cy);
  await page.mouse.down();
  await page.mouse.move(cx - reach * Math.sin(direction), cy - reach * Math.cos(direction), { steps: 5 });
}

// Lets go of the joystick and waits until the true pose has not changed for 2 s (simulated):
// how long after the release the robot last moved, in simulated seconds.
async function releaseJoystick(page, port) {
  await page.mouse.up();
  const released = await simStatus(port);
  let last = released;
  for (let now = released; now.seconds - last.seconds < 2.0; now = await simStatus(port)) {
    if (now.pose.some((v, i) => Math.abs(v - last.pose[i]) > 1e-9)) last = now;
    await new Promise((r) => setTimeout(r, 20)); // the next poll, not a wait for an outcome
  }
  return last.seconds - released.seconds;
}

function checkStopped(stoppedAfter, what) {
  console.log(`${what}: let go, it last moved ${stoppedAfter.toFixed(2)} s later (simulated)`);
  // The deadman timeout, plus the command tick and one for the stop to reach the body.
  if (stoppedAfter > DEADMAN_S + 2 * TICK_S) fail(`${what}: the robot moved on ${stoppedAfter.toFixed(2)} s after the joystick was let go`);
}

const { server, port } = await startServer(args.server, args.root, 0, ["--set", "service.control_token=e2e", "--source", "sim:two_level"]);
server.stderr.pipe(createWriteStream(join(out, "sim_stairs_server.log"))); // for a robot that stalls
const browser = await chromium.launch({ executablePath: "/usr/bin/chromium", args: CHROMIUM_FLAGS });
let exitCode = 0;
let page;
try {
  page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
  const errors = [];
  page.on("console", (m) => m.type() === "error" && errors.push(m.text()));
  page.on("pageerror", (e) => errors.push(String(e)));
  await page.goto(`http://127.0.0.1:${port}/`);
  const start = await waitFor("the robot's first frames mapped", async () => {
    const s = await simStatus(port);
    return s.mapped > 0 && s;
  }, 60000);
  await page.fill("#token", "e2e");
  await page.click("#take-control");

  // Timid: to the flight's foot, not up it.
  await holdJoystick(page, start, FLIGHT_FOOT, 0.1);
  const timid = await waitFor(`${TIMID_S} s (simulated) of a timid joystick`, async () => {
    const s = await simStatus(port);
    if (s.pose[2] > start.pose[2] + 0.05) fail(`a timid joystick took the robot up to ${where(s)}`);
    return s.seconds - start.seconds >= TIMID_S && s;
  }, 3 * TIMID_S * 1000);
  console.log(`aggressiveness 0.1: at ${where(timid)} after ${TIMID_S} s (simulated), ${timid.collisions} collisions`);
  if (timid.pose[0] - start.pose[0] < 3.0) fail(`a timid joystick did not walk to the flight's foot: at ${where(timid)}`);
  checkStopped(await releaseJoystick(page, port), "aggressiveness 0.1");

  // Bold: up the flight to the upper floor.
  const foot = await simStatus(port);
  await holdJoystick(page, foot, FLIGHT_TOP, 1.0);
  const up = await waitFor("the robot on the upper floor", async () => {
    const s = await simStatus(port);
    if (s.seconds - foot.seconds > LIMIT_S) fail(`not up after ${LIMIT_S} s (simulated): at ${where(s)}`);
    return s.pose[2] >= start.pose[2] + 1.0 && s;
  }, 3 * LIMIT_S * 1000);
  console.log(`aggressiveness 1: upper floor at ${where(up)} after ${(up.seconds - foot.seconds).toFixed(1)} s (simulated)`);
  await page.screenshot({ path: join(out, "ui-sim-upper-floor.png") });
  checkStopped(await releaseJoystick(page, port), "aggressiveness 1");
  const end = await simStatus(port);
  if (end.collisions !== 0) fail(`${end.collisions} collisions`);
  if (errors.length > 0) fail(`console errors: ${errors.join("\n")}`);
} catch (error) {
  console.error(`e2e: ${error.message}`);
  // Where the server has the robot, its plan and its planner's counters, for a robot that stalls.
  console.error(`status: ${await (await fetch(`http://127.0.0.1:${port}/api/v1/status`)).text()}`);
  if (page) {
    console.error(`UI: ${await page.textContent("#robot-state")}; ${await page.textContent("#plan-state")}`);
    const estimate = await page.evaluate(() => window.flatland.robotState?.tWB?.translation);
    if (estimate) console.error(`  estimated at (${[estimate.x, estimate.y, estimate.z].map((v) => v.toFixed(2)).join(", ")})`);
    const plan = await page.evaluate(() => window.flatland.lastPlan);
    for (const s of plan?.segments ?? []) {
      const ends = [s.waypoints[0], s.waypoints[s.waypoints.length - 1]].map((w) => `(${w.x.toFixed(2)}, ${w.y.toFixed(2)}, ${w.z.toFixed(2)})`);
      console.error(`  plan ${plan.planId} segment gait ${s.gait} terrain ${s.terrain}: ${ends.join(" -> ")}`);
    }
  }
  const map = await (await fetch(`http://127.0.0.1:${port}/api/v1/map?format=flmap`)).arrayBuffer();
  writeFileSync(join(out, "sim_stairs_map.flmap"), Buffer.from(map));
  const metrics = await (await fetch(`http://127.0.0.1:${port}/metrics`)).text();
  console.error(metrics.split("\n").filter((l) => !l.startsWith("#") && /plan|teleop|deadman/.test(l)).join("\n"));
  exitCode = 1;
} finally {
  await browser.close();
  await stopServer(server);
}
process.exit(exitCode);
