// Shared set-up of the browser tests: build the page's assets when missing, serve www/ on a free
// localhost port, and launch Debian's Chromium through playwright-core with a fresh profile.
// Every request the browser makes (pages, workers, service worker) is recorded, so that the
// tests can assert that none leaves the local origin.

import { existsSync, mkdirSync, mkdtempSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { execFileSync } from 'node:child_process';
import { fileURLToPath } from 'node:url';
import { startServer } from '../../scripts/serve.mjs';

export const ROOT = fileURLToPath(new URL('../../', import.meta.url));
export const ARTIFACTS = join(ROOT, 'test-artifacts');
export const CHROMIUM = '/usr/bin/chromium';
/** The BROAD recordings' directory: `$IMU_SELFCAL_BROAD_DIR`, else `../shared/data/broad` next to
 * the repository, as for the Rust and JS tests. */
const BROAD_DIR = process.env.IMU_SELFCAL_BROAD_DIR || join(ROOT, '../shared/data/broad');
export const BROAD = join(BROAD_DIR, '14_undisturbed_slow_translation_with_breaks_B.imu.csv');
export const BROAD_REF = BROAD.replace(/\.imu\.csv$/, '.ref.csv');
/** A magnet beside a still device: the magnetometer is disregarded (MAG_INCONSISTENT). */
export const BROAD_MAGNET = join(BROAD_DIR, '31_disturbed_stationary_magnet_D.imu.csv');

/** Why the browser tests cannot run here, or null. */
export function skipReason() {
  if (!existsSync(CHROMIUM)) return `${CHROMIUM} is missing (apt-get install chromium)`;
  if (!existsSync(join(ROOT, 'node_modules/playwright-core'))) return 'playwright-core is not installed (npm ci)';
  if (!existsSync(join(ROOT, 'pkg/imu_selfcal_bg.wasm'))) return 'pkg/ is not built (bash scripts/build.sh)';
  return null;
}

/**
 * Start the server and the browser. Returns a session with `page`, `context`, `requests`,
 * `foreign`, `consoleErrors`, `relaunch()` and `close()`. The request and console logs span
 * relaunches.
 */
export async function openSession() {
  // Always rebuild www/gen from pkg/ and js/: cheap (copies), and never tests stale assets.
  execFileSync(process.execPath, [join(ROOT, 'scripts/build-www.mjs')], { stdio: ['ignore', 'ignore', 'inherit'] });
  mkdirSync(ARTIFACTS, { recursive: true });
  const { chromium } = await import('playwright-core');
  const server = await startServer({ root: join(ROOT, 'www'), port: 0 });
  const origin = new URL(server.url).origin;
  const requests = [];
  const foreign = [];
  const consoleErrors = [];
  const profiles = [];
  const watch = (page) => {
    page.on('console', (m) => {
      if (m.type() === 'error') consoleErrors.push(m.text());
    });
    page.on('pageerror', (e) => consoleErrors.push(`pageerror: ${e.message}`));
  };
  const launch = async () => {
    const profile = mkdtempSync(join(tmpdir(), 'imu-selfcal-chromium-'));
    profiles.push(profile);
    const context = await chromium.launchPersistentContext(profile, {
      executablePath: CHROMIUM,
      headless: true,
      args: [
        '--headless',
        '--no-sandbox',
        '--disable-gpu',
        '--disable-background-networking',
        '--disable-component-update',
        '--disable-sync',
        '--no-first-run',
      ],
      viewport: { width: 1280, height: 900 },
      acceptDownloads: true,
    });
    // Context-level: also sees the workers' and the service worker's requests.
    context.on('request', (r) => {
      requests.push(r.url());
      const u = new URL(r.url());
      // data: and blob: URLs are local by construction; anything else must be this origin.
      if (u.protocol !== 'data:' && u.protocol !== 'blob:' && u.origin !== origin) foreign.push(r.url());
    });
    context.on('page', watch);
    const page = context.pages()[0] ?? (await context.newPage());
    watch(page);
    return { context, page };
  };
  const session = {
    server,
    origin,
    url: server.url,
    requests,
    foreign,
    consoleErrors,
    ...(await launch()),
    /** A new browser (after the old one crashed): sets and returns `page`. */
    async relaunch() {
      await session.context.close().catch(() => {});
      Object.assign(session, await launch());
      return session.page;
    },
    async close() {
      await session.context.close().catch(() => {});
      await server.close();
      for (const p of profiles) rmSync(p, { recursive: true, force: true });
    },
  };
  return session;
}

/** The number of calibrations the page has started (`body[data-runs]`). */
export async function runs(page) {
  return Number(await page.evaluate(() => document.body.dataset.runs || 0));
}

/**
 * After an action that starts a calibration: wait until a run later than `before` has started
 * and the page has settled in one of `states` (fast runs can go running → results between two
 * polls, so 'running' itself may never be seen); returns the state.
 */
export async function waitNewRun(page, before, states, timeout) {
  const h = await page.waitForFunction(
    ([b, s]) => Number(document.body.dataset.runs || 0) > b && s.includes(document.body.dataset.state) && document.body.dataset.state,
    [before, states],
    { timeout, polling: 50 },
  );
  return h.jsonValue();
}

/** Wait until `body[data-state]` is one of `states`; returns it. */
export async function waitState(page, states, timeout) {
  const h = await page.waitForFunction((s) => s.includes(document.body.dataset.state) && document.body.dataset.state, states, { timeout, polling: 100 });
  return h.jsonValue();
}
