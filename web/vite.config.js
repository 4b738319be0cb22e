// Vite build of the Flatland UI: flatland-server serves dist/ (service.static_dir).
import { defineConfig } from "vite";

export default defineConfig({
  base: "./",
  build: { outDir: "dist", emptyOutDir: true, chunkSizeWarningLimit: 1500 },
  test: { include: ["test/**/*.test.js"], environment: "node" },
});
