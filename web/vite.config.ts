// Builds the viewer into one self-contained HTML file (scripts, styles and images
// inlined) inside the Python package, so `skyroute view` can embed a plan into it and
// `pip install` needs no Node.
//
// The page carries <meta name="skyroute-source" content="sha256:..."> over the sources it
// was built from (the same digest tests/test_viewer.py computes), so a test notices a
// dist/ that was not rebuilt after a change in web/.
import { createHash } from "node:crypto";
import { readdirSync, readFileSync, statSync } from "node:fs";
import { join, relative } from "node:path";
import { defineConfig, type Plugin } from "vite";
import { viteSingleFile } from "vite-plugin-singlefile";

const ROOT = __dirname;
const SOURCES = ["index.html", "package-lock.json", "vite.config.ts", "src"];

function files(p: string): string[] {
  const full = join(ROOT, p);
  if (statSync(full).isDirectory()) return readdirSync(full).flatMap((f) => files(join(p, f)));
  return [p];
}

export function sourceDigest(): string {
  const h = createHash("sha256");
  for (const f of SOURCES.flatMap(files).map((f) => relative(ROOT, join(ROOT, f)).split("\\").join("/")).sort()) {
    h.update(f + "\0");
    h.update(readFileSync(join(ROOT, f)));
    h.update("\0");
  }
  return h.digest("hex");
}

function stamp(): Plugin {
  return {
    name: "skyroute-source-stamp",
    transformIndexHtml: (html) =>
      html.replace("<!-- skyroute: data -->", `<meta name="skyroute-source" content="sha256:${sourceDigest()}" />`),
  };
}

export default defineConfig({
  root: ".",
  base: "./",
  plugins: [stamp(), viteSingleFile()],
  build: {
    outDir: "../python/skyroute/viewer/dist",
    emptyOutDir: true,
    target: "es2022",
    chunkSizeWarningLimit: 2000,
    reportCompressedSize: false,
  },
});
