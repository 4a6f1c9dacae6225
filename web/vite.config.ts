// Builds the viewer into one self-contained HTML file (scripts, styles and images
// inlined) inside the Python package, so `skyroute view` can embed a plan into it and
// `pip install` needs no Node.
import { defineConfig } from "vite";
import { viteSingleFile } from "vite-plugin-singlefile";

export default defineConfig({
  root: ".",
  base: "./",
  plugins: [viteSingleFile()],
  build: {
    outDir: "../python/skyroute/viewer/dist",
    emptyOutDir: true,
    target: "es2022",
    chunkSizeWarningLimit: 2000,
    reportCompressedSize: false,
  },
});
