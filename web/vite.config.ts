import { defineConfig } from "vite";

// The build is embedded in the sprung binary (crates/sprung-serve/build.rs): relative
// paths, one folder, no source maps.
export default defineConfig({
  base: "./",
  build: { outDir: "dist", emptyOutDir: true, sourcemap: false, chunkSizeWarningLimit: 1000 },
  server: { proxy: { "/ws": { target: "ws://127.0.0.1:8080", ws: true } } },
});
