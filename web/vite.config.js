// Vite build of the Flatland UI: flatland-server serves dist/ (service.static_dir);
// bench.html is the rendering benchmark (e2e/render_bench.js).
import { defineConfig } from "vite";

export default defineConfig({
  base: "./",
  build: {
    outDir: "dist",
    emptyOutDir: true,
    chunkSizeWarningLimit: 1500,
    rollupOptions: { input: { main: "index.html", bench: "bench.html" } },
  },
  test: { include: ["test/**/*.test.js"], environment: "node" },
});
