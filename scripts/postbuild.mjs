// After wasm-pack: drop what it writes for publishing pkg/ on its own (pkg/.gitignore
// containing "*" would make npm pack leave out the wasm; pkg/package.json is not ours).
import { rmSync, existsSync } from 'node:fs';
const dir = new URL('../pkg/', import.meta.url);
for (const f of ['.gitignore', 'package.json', 'README.md', 'LICENSE', 'LICENSE-MIT', 'LICENSE-APACHE']) {
  rmSync(new URL(f, dir), { force: true });
}
for (const f of ['imu_selfcal.js', 'imu_selfcal_bg.wasm']) {
  if (!existsSync(new URL(f, dir))) {
    console.error(`postbuild: pkg/${f} is missing`);
    process.exit(1);
  }
}
