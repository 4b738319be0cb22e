// What the end-to-end tests share: a real flatland-server started on a free port (the ports it
// logs), stopped with SIGTERM, and waiting on a condition.
import { spawn } from "node:child_process";
import { join } from "node:path";

// The command line's "--name value" pairs, by name.
export function parseArgs(argv) {
  return Object.fromEntries(argv.reduce((pairs, a, i, all) => (a.startsWith("--") ? [...pairs, [a.slice(2), all[i + 1]]] : pairs), []));
}

// Debian's Chromium, headless, WebGL through SwiftShader, nothing fetched from the network.
export const CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader", "--use-angle=swiftshader",
  "--disable-quic", "--no-first-run", "--disable-background-networking", "--disable-component-update", "--disable-sync"];

export function fail(message) {
  throw new Error(message);
}

// Starts `binary` with the repository's default config under `root`, then `extra` arguments;
// resolves once it logs its port (and, with service.foxglove_enabled, its Foxglove port).
export function startServer(binary, root, port, extra) {
  const server = spawn(binary, [
    "--config", join(root, "config/default.yaml"),
    "--set", `service.port=${port}`,
    "--set", `source.worlds_dir=${join(root, "config/worlds")}`,
    "--set", `planning.robot_profile=${join(root, "config/robots/rhex.yaml")}`,
    "--set", `service.static_dir=${join(root, "web/dist")}`,
    ...extra,
  ], { stdio: ["ignore", "ignore", "pipe"] });
  const foxglove = extra.includes("service.foxglove_enabled=true");
  return new Promise((resolve, reject) => {
    let log = "";
    const timer = setTimeout(() => reject(new Error(`server did not start:\n${log}`)), 20000);
    server.stderr.on("data", (data) => {
      log += data;
      const m = /serving on http:\/\/127\.0\.0\.1:(\d+)\//.exec(log);
      const f = /Foxglove on ws:\/\/127\.0\.0\.1:(\d+)\//.exec(log);
      if (m && (f || !foxglove)) {
        clearTimeout(timer);
        resolve({ server, port: Number(m[1]), foxglovePort: f ? Number(f[1]) : -1 });
      }
    });
    server.on("exit", (code) => reject(new Error(`server exited with ${code}:\n${log}`)));
  });
}

export async function stopServer(server) {
  server.removeAllListeners("exit");
  if (server.exitCode !== null) return;
  const exited = new Promise((resolve) => server.once("exit", resolve));
  server.kill("SIGTERM");
  await exited;
}

// Polls `check` every 200 ms until it returns something truthy, which it resolves to.
export async function waitFor(what, check, timeoutMs = 30000) {
  const start = Date.now();
  for (;;) {
    const value = await check();
    if (value) return value;
    if (Date.now() - start > timeoutMs) fail(`timed out waiting for ${what}`);
    await new Promise((r) => setTimeout(r, 200));
  }
}
