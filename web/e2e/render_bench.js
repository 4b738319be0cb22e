// Runs bench.html in Debian's Chromium (WebGL through SwiftShader, so on the CPU) and prints
// the frame times: node e2e/render_bench.js [--out FILE.json]
import { createServer } from "node:http";
import { readFile, writeFile } from "node:fs/promises";
import { extname, join, normalize } from "node:path";
import { chromium } from "playwright-core";

const out = process.argv.includes("--out") ? process.argv[process.argv.indexOf("--out") + 1] : null;
const dist = new URL("../dist/", import.meta.url).pathname;
const types = { ".html": "text/html", ".js": "text/javascript", ".css": "text/css", ".wasm": "application/wasm" };
const server = createServer(async (request, response) => {
  const path = normalize(decodeURIComponent(new URL(request.url, "http://x").pathname)).replace(/^(\.\.[/\\])+/, "");
  try {
    const body = await readFile(join(dist, path));
    response.writeHead(200, { "content-type": types[extname(path)] ?? "application/octet-stream" });
    response.end(body);
  } catch {
    response.writeHead(404);
    response.end();
  }
}).listen(0, "127.0.0.1");
await new Promise((r) => server.once("listening", r));
const browser = await chromium.launch({
  executablePath: "/usr/bin/chromium",
  args: ["--headless", "--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader", "--use-angle=swiftshader",
    "--disable-background-networking", "--disable-component-update", "--no-first-run"],
});
try {
  const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
  await page.goto(`http://127.0.0.1:${server.address().port}/bench.html`);
  const result = await page.evaluate(() => window.benchResult);
  const row = (name, r) =>
    console.log(`| ${name} | ${r.draw_objects} | ${r.median_ms.toFixed(1)} | ${r.p95_ms.toFixed(1)} | ${(r.median_ms / result.merged.median_ms).toFixed(2)} |`);
  console.log(`rendering ${result.polygons} polygons and ${result.points} points, 1280x800, SwiftShader`);
  console.log("| layout | draw objects | median ms/frame | p95 ms/frame | ratio to merged |\n|---|---|---|---|---|");
  row("one object per streamed chunk (the UI)", result.chunked);
  row("merged into one mesh and one point cloud", result.merged);
  if (out) await writeFile(out, JSON.stringify(result, null, 2));
} finally {
  await browser.close();
  server.close();
}
