// Bundles src/ into OUT (default dist/): app.js (three included), index.html, style.css.
// Run by web/CMakeLists.txt at build time; no network.
import { buildSync } from 'esbuild';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
const out = process.argv[2] || path.join(here, 'dist');
fs.mkdirSync(out, { recursive: true });
buildSync({
  entryPoints: [path.join(here, 'src', 'app.js')],
  bundle: true,
  minify: true,
  format: 'esm',
  target: 'es2020',
  logLevel: 'warning',
  legalComments: 'linked',
  outfile: path.join(out, 'app.js'),
});
for (const f of ['index.html', 'style.css']) fs.copyFileSync(path.join(here, 'src', f), path.join(out, f));
