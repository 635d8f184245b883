// The web page in a real browser (Debian's Chromium via playwright-core), one session through
// every state: the sample at start-up, colouring, downloads, cancel, a malformed file, live
// recording without sensors, a BROAD upload, phone width, offline reload. Across the whole
// session: no request to another origin, no console error. Screenshots go to test-artifacts/.

import { describe, it, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { existsSync, readFileSync } from 'node:fs';
import { join } from 'node:path';
import { lib, sensorLoggerFiles } from '../js/helpers.mjs';
import { ARTIFACTS, BROAD, BROAD_MAGNET, BROAD_REF, openSession, runs, skipReason, waitNewRun, waitState } from './helpers.mjs';

/** BROAD 05 (slow rotations with breaks): its reference is added after its results. */
const BROAD_05 = BROAD.replace(/14_undisturbed_slow_translation_with_breaks_B/, '05_undisturbed_slow_rotation_with_breaks_B');

const skip = skipReason();
if (skip) console.log(`browser tests skipped: ${skip}`);

describe('web page', { skip: skip ?? false, timeout: 240_000 }, () => {
  let s;
  let page;
  let calibratedCsv = '';
  let crashes = 0;
  const shot = async (name, opts = {}) => {
    try {
      await page.screenshot({ path: join(ARTIFACTS, name), fullPage: true, ...opts });
    } catch (e) {
      // Headless Chromium's software renderer has crashed in about 1 of 10 runs while capturing
      // the whole tall results page with its WebGL view, sometimes taking the browser with it.
      // A screenshot is an artifact, not a check: reopen the page (in a new browser if the old
      // one is gone) at the state every later test starts from, the sample's results, and say
      // so. A second crash, or a crash anywhere else, still fails.
      const crashed = /Target crashed|has been closed|Browser closed/.test(String(e?.message));
      if (!crashed || crashes > 0) throw e;
      crashes++;
      await page.close().catch(() => {});
      let reopened = 'page';
      try {
        page = await s.context.newPage();
      } catch {
        page = await s.relaunch();
        reopened = 'browser';
      }
      console.log(`# the renderer crashed while capturing ${name}: artifact skipped, ${reopened} reopened on the sample`);
      await page.goto(s.url);
      assert.equal(await waitState(page, ['results', 'error'], 90_000), 'results');
    }
  };
  const text = (sel) => page.locator(sel).innerText();
  /**
   * The before/after table's change columns: "−x %" green, "+x %" red when x > 5 (material),
   * grey ("slight") from 1 to 5, a change that rounds to nothing "0 %" in neither colour (never
   * "−0 %" or "+0 %"). Returns the cells.
   */
  const vsCellsAgree = async () => {
    const cells = await page.locator('#metrics tbody tr:not(.dim) td:nth-child(n+5)').evaluateAll((tds) => tds.map((td) => [td.textContent, td.className]));
    for (const [t, c] of cells) {
      const x = Number(/^[−+](\d+) %$/.exec(t)?.[1] ?? NaN);
      const want = x > 5 ? (t[0] === '−' ? 'better' : 'worse') : x >= 1 ? 'slight' : /^(0 %|—)$/.test(t) ? '' : null;
      assert.notEqual(want, null, `a change reads ${t}`);
      assert.equal(c.replace('num', '').trim(), want, `${t}: class ${c}`);
    }
    return cells.map(([t]) => t);
  };

  before(async () => {
    s = await openSession();
    page = s.page;
  });
  after(async () => {
    await s?.close();
  });

  it('runs the sample at once on opening and draws a non-empty trajectory', async () => {
    const t0 = Date.now();
    await page.goto(s.url);
    const st = await waitState(page, ['results', 'error'], 90_000);
    const wall = Date.now() - t0;
    assert.equal(st, 'results', `the sample failed: ${await text('#error').catch(() => '')}`);
    const inPage = await page.evaluate(() => globalThis.__imuSelfcal.sampleResultsMs);
    console.log(`time from opening the page to the sample's results: ${(wall / 1000).toFixed(2)} s (wall clock, goto → results); ${(inPage / 1000).toFixed(2)} s after navigation start (in-page performance.now)`);
    assert.ok(inPage > 0 && inPage < 60_000);
    const d = await page.evaluate(() => ({
      pathPixels: globalThis.__imuSelfcal.pathPixels(),
      topPixels: globalThis.__imuSelfcal.topPixels(),
      points: globalThis.__imuSelfcal.scenePoints(),
      params: document.querySelectorAll('#params tr.param').length,
      metrics: document.querySelectorAll('#metrics tbody tr').length,
      metricsHidden: document.getElementById('metrics-card').hidden,
      title: document.getElementById('res-title').textContent,
      uplots: document.querySelectorAll('.uplot').length,
      isolated: globalThis.crossOriginIsolated,
    }));
    console.log(`sample: ${d.points} path points in the scene, ${d.pathPixels} path pixels in 3-D, ${d.topPixels} in the top view`);
    assert.match(d.title, /torso_walk/);
    assert.ok(d.points >= 1000, `scene points ${d.points}`);
    assert.ok(d.pathPixels > 300, `only ${d.pathPixels} pixels of the path are drawn in 3-D`);
    assert.ok(d.topPixels > 300, `only ${d.topPixels} pixels drawn in the top view`);
    assert.equal(d.params, 42);
    assert.equal(d.metricsHidden, false, 'the before/after table is shown for the sample');
    assert.ok(d.metrics >= 5, `${d.metrics} metric rows`);
    assert.equal(d.uplots, 2, 'signals and magnetometer-weight plots');
    assert.equal(d.isolated, true, 'the page is cross-origin isolated (cooperative cancel)');
    // the table is scored against the simulation's truth, said so, and its terms are defined
    assert.match(await text('#metrics-ref'), /^\(scored against the simulation's truth; /);
    assert.match(await text('#metrics-how'), /^Orientation: gyro-only strapdown vs the simulation's truth\. Velocity and position: free strapdown over 10-s windows\. Lower is better\. A change is coloured \(green better, red worse\) only beyond ±5 %; smaller ones \(grey\) are within the noise of \d+ windows\.$/);
    // "worse" only for a material change, and then linked to its likely cause (the one-pose tip)
    const cells = await vsCellsAgree();
    const worseRows = cells.filter((c) => Number(/^\+(\d+) %$/.exec(c)?.[1] ?? 0) > 5).length;
    assert.equal(await page.locator('#metrics-worse').isVisible(), worseRows > 0, cells.join(' '));
    if (worseRows > 0 && (await page.locator('#res-tip').isVisible())) {
      const link = page.locator('#metrics-worse a[href="#res-tip"]');
      if ((await link.count()) > 0) {
        // (by keyboard: a mouse click would leave the next test's programmatic focus without its ring)
        await link.focus();
        await page.keyboard.press('Enter');
        assert.equal(await page.evaluate(() => document.activeElement?.id), 'res-tip', 'the link takes the focus to the advice');
      }
    }
    const terms = await page.locator('#metrics-legend li').allInnerTexts();
    assert.deepEqual(terms.map((t) => t.split(':')[0]), ['integrated-acc velocity error 10 s', 'integrated-acc position error 10 s', 'with the best constant bias (oracle)', 'navigation orientation RMSE'], terms.join(' | '));
    assert.match(terms[1], /the accelerometer integrated for 10 s with the orientation of the simulation's truth: the accelerometer's share of the position error/);
    assert.match(terms[3], /as BROAD scores orientation filters/);
    const titles = await page.locator('#metrics tbody tr:not(.dim) td:first-child').evaluateAll((tds) => tds.map((td) => td.title));
    assert.ok(titles.length >= 5 && titles.every((t) => /^[^:]+: .{20,}/.test(t) && !/the reference/.test(t)), titles.join(' | '));
    // the sample rests in one pose only: the page says how to record better
    // (the sample is nobody's recording: it says what it shows and what to do when recording)
    const tip = await text('#res-tip');
    assert.match(tip, /^To calibrate better: this simulated walk rests in one pose, like most recordings, so .*could not be told from a tilt of the gyro \(here ±0\.\d+ m\/s², about \d+\.\d m of position after 10 s\)\. When you record, start by resting the device .*two or three other faces/);
    assert.doesNotMatch(tip, /next recording/);
    // Every parameter has a unit, a value, a 1σ and an observability mark.
    const row = await page.locator('#params tr.param').first().locator('td').allInnerTexts();
    // parameter, value, 1σ, prior σ, true, |err|/σ, unit, observability (the sample has a truth)
    assert.equal(row.length, 8, row.join(' | '));
    assert.match(row[0], /^b_a\.x$/);
    for (const i of [1, 2, 3, 4, 5]) assert.ok(Number.isFinite(Number(row[i])), `cell ${i}: ${row.join(' | ')}`);
    assert.equal(row[6], 'm/s²');
    assert.match(row[7], /^[●○]/);
    // the glyph is hidden from screen readers, which read words instead
    const obs = await page.locator('#params tr.param').first().locator('td').last().evaluate((td) => ({ glyph: td.querySelector('.obs').getAttribute('aria-hidden'), words: td.querySelector('.sr-only')?.textContent }));
    assert.deepEqual([obs.glyph, /^(observable|not observable: near its prior|held at its prior)$/.test(obs.words)], ['true', true], JSON.stringify(obs));
    assert.equal(await page.getAttribute('#topview', 'role'), 'img');
    // the headers are in capitals, but σ (a standard deviation) must not become Σ (a sum)
    const heads = await page.locator('#params thead th').allInnerTexts();
    assert.deepEqual(heads.slice(2, 6), ['1σ', 'PRIOR σ', 'TRUE', '|ERR|/σ'], heads.join(' | '));
    const z = (await page.locator('#params tr.param td:nth-child(6)').allInnerTexts()).map(Number);
    console.log(`sample: ${z.filter((v) => v <= 3).length} of 42 estimates within 3σ of the truth`);
    await shot('sample-results.png');
  });

  it('says what to do with a reference alone when no results are shown, and with two recordings at once', async (t) => {
    const ref05 = BROAD_05.replace(/\.imu\.csv$/, '.ref.csv');
    if (!existsSync(BROAD_05) || !existsSync(ref05) || !existsSync(BROAD)) {
      t.skip('BROAD 05 or 14 is absent');
      return;
    }
    // A second page whose workers never receive their job: its sample stays running, with no results.
    const p2 = await s.context.newPage();
    try {
      await p2.addInitScript(() => {
        Worker.prototype.postMessage = () => {};
      });
      await p2.goto(s.url);
      await waitState(p2, ['running'], 30_000);
      const err = async () => ({ title: await p2.innerText('#error-title'), code: await p2.innerText('#error-code'), msg: await p2.innerText('#error-message'), where: await p2.innerText('#error-where') });
      // while the sample runs: its results are to be scored against it when they come
      await p2.setInputFiles('#file-input', ref05);
      await p2.waitForFunction(() => /then scoring it against 05_\S+\.ref\.csv$/.test(document.getElementById('status-title').textContent), null, { timeout: 10_000 });
      assert.match(await p2.innerText('#status-title'), /^Calibrating: sample — /);
      assert.equal(await p2.locator('#error').isVisible(), false);
      // cancelled: nothing on the page to score
      await p2.click('#btn-cancel');
      await waitState(p2, ['idle'], 10_000);
      await p2.setInputFiles('#file-input', ref05);
      await waitState(p2, ['error'], 10_000);
      let e = await err();
      assert.equal(e.title, 'No recording to score against', JSON.stringify(e));
      assert.equal(e.code, 'TOO_FEW_SAMPLES');
      assert.match(e.msg, /^only a reference file was given \(05_\S+\.ref\.csv\): /);
      assert.match(e.msg, /choose the recording itself \(e\.g\. \*\.imu\.csv\) together with it, or calibrate the recording first and then add its reference/);
      // two recordings: the importer's code stays, but nothing points at the Options
      await p2.setInputFiles('#file-input', [BROAD_05, BROAD]);
      await p2.waitForFunction(() => document.getElementById('error-title').textContent === 'Several recordings at once', null, { timeout: 20_000 });
      e = await err();
      assert.equal(e.code, 'INVALID_OPTIONS');
      assert.match(e.msg, /several files hold a complete recording \(05_.*, 14_.*\); import them one at a time: choose one recording \(with its \*\.ref\.csv reference, if any\) per calibration/);
      assert.doesNotMatch(e.where, /Options/);
      assert.equal(await p2.evaluate(() => document.getElementById('options').open), false, 'the Options are not opened for it');
    } finally {
      await p2.close();
    }
  });

  it('shows a clear keyboard focus ring on the Options summary, the file input and the buttons', async () => {
    const ring = () =>
      page.evaluate(() => {
        const a = document.activeElement;
        // the file input is invisible: its drop zone carries the ring
        const e = a.id === 'file-input' ? a.closest('.drop') : a;
        const c = getComputedStyle(e);
        return { id: a.id || a.tagName, style: c.outlineStyle, width: parseFloat(c.outlineWidth), color: c.outlineColor };
      });
    const seen = [];
    await page.focus('#btn-sample');
    for (let i = 0; i < 4; i++) {
      const r = await ring();
      seen.push(r);
      if (r.id === 'SUMMARY') break;
      await page.keyboard.press('Tab');
    }
    assert.deepEqual(seen.map((r) => r.id), ['btn-sample', 'file-input', 'btn-record', 'SUMMARY']);
    for (const r of seen) {
      assert.equal(r.style, 'solid', JSON.stringify(r));
      assert.ok(r.width >= 2, JSON.stringify(r));
      assert.match(r.color, /^rgb\(/, `an opaque colour: ${JSON.stringify(r)}`);
    }
    await page.locator('#options').screenshot({ path: join(ARTIFACTS, 'focus-options.png') });
    await page.evaluate(() => document.activeElement.blur());
  });

  it('colours the path by magnetic weight and switches the plotted sensor', async () => {
    const pressedOf = (attr) => page.locator(`[${attr}]`).evaluateAll((bs) => bs.map((b) => `${b.textContent}=${b.getAttribute('aria-pressed')}`).join(' '));
    assert.equal(await pressedOf('data-color'), 'time=true magnetic weight=false');
    await page.click('[data-color="mag"]');
    assert.equal(await pressedOf('data-color'), 'time=false magnetic weight=true', 'the toggles say which is selected');
    assert.match(await text('#legend'), /disturbed/);
    assert.ok((await page.evaluate(() => globalThis.__imuSelfcal.pathPixels())) > 300);
    await page.click('[data-color="time"]');
    await page.click('[data-sensor="gyr"]');
    assert.match(await text('#plot-signals'), /x calibrated/i);
    await page.click('[data-sensor="norm"]');
    assert.match(await text('#plot-signals'), /\|f\| calibrated/i);
    assert.equal(await pressedOf('data-sensor'), 'accelerometer=false gyroscope=false magnetometer=false magnitudes=true');
    await page.click('[data-sensor="acc"]');
    assert.equal(await pressedOf('data-sensor'), 'accelerometer=true gyroscope=false magnetometer=false magnitudes=false');
  });

  it('zooms the signals and the magnetometer-weight plots together, on one time axis', async () => {
    const x = () => page.evaluate(() => globalThis.__imuSelfcal.plotX());
    const drag = async (sel, a, b) => {
      await page.locator(sel).scrollIntoViewIfNeeded();
      const r = await page.locator(`${sel} .u-over`).boundingBox();
      await page.mouse.move(r.x + a * r.width, r.y + r.height / 2);
      await page.mouse.down();
      await page.mouse.move(r.x + ((a + b) / 2) * r.width, r.y + r.height / 2, { steps: 4 });
      await page.mouse.move(r.x + b * r.width, r.y + r.height / 2, { steps: 4 });
      await page.mouse.up();
    };
    // the same plotting area: a time is at the same x in both (also with the µT axis on the right)
    const aligned = (v, what) => {
      assert.ok(Math.abs(v.sig.left - v.wt.left) < 1 && Math.abs(v.sig.width - v.wt.width) < 1, `${what}: ${JSON.stringify(v)}`);
      assert.deepEqual([v.sig.min, v.sig.max], [v.wt.min, v.wt.max], `${what}: the same time range`);
    };
    const full = await x();
    aligned(full, 'at first');
    await drag('#plot-signals', 0.3, 0.6);
    const z = await x();
    aligned(z, 'zoomed in the signals');
    assert.ok(z.wt.max - z.wt.min < 0.5 * (full.wt.max - full.wt.min), `the weight plot zoomed too: ${JSON.stringify(z)}`);
    // another sensor keeps the zoom, and its second axis does not shift the times
    await page.click('[data-sensor="norm"]');
    const n = await x();
    aligned(n, 'magnitudes');
    assert.ok(n.sig.width < full.sig.width, 'the µT axis takes room on the right');
    assert.deepEqual([n.sig.min, n.sig.max], [z.sig.min, z.sig.max]);
    // zooming the weight plot zooms the signals; a double click resets both
    await drag('#plot-weight', 0.4, 0.6);
    const w = await x();
    aligned(w, 'zoomed in the weight plot');
    assert.ok(w.sig.max - w.sig.min < z.sig.max - z.sig.min);
    const r = await page.locator('#plot-weight .u-over').boundingBox();
    await page.mouse.dblclick(r.x + r.width / 2, r.y + r.height / 2);
    aligned(await x(), 'reset');
    assert.deepEqual([(await x()).sig.min, (await x()).sig.max], [full.sig.min, full.sig.max]);
    await page.click('[data-sensor="acc"]');
    aligned(await x(), 'accelerometer again');
    // zoomed to start inside the first rest (the sample starts at rest), its shading stays in the
    // plotting area in both plots: the pixels tinted by it (faint teal) are counted just inside
    // the area's left edge and in the axis to its left
    await drag('#plot-signals', 0.01, 0.3);
    const v = await x();
    const tint = await page.evaluate((b) => {
      const count = (sel, bb) => {
        const c = document.querySelector(`${sel} canvas`);
        const d = c.getContext('2d').getImageData(0, Math.round(bb.top), Math.round(bb.left) + 3, Math.round(bb.height)).data;
        const w = Math.round(bb.left) + 3;
        let inside = 0;
        let outside = 0;
        for (let i = 0; i < d.length; i += 4) {
          const faintTeal = d[i + 3] > 15 && d[i + 3] < 70 && d[i + 1] > d[i] + 40;
          const col = (i / 4) % w;
          if (faintTeal && col >= Math.round(bb.left) + 1) inside++;
          if (faintTeal && col < Math.round(bb.left) - 1) outside++;
        }
        return { inside, outside, rows: Math.round(bb.height) };
      };
      return { sig: count('#plot-signals', b.sig), wt: count('#plot-weight', b.wt) };
    }, { sig: v.sig.bbox, wt: v.wt.bbox });
    for (const [k, c] of Object.entries(tint)) {
      assert.ok(c.inside > c.rows, `${k}: the rest is shaded at the left edge of the area: ${JSON.stringify(c)}`);
      assert.equal(c.outside, 0, `${k}: the shading spills over the axis: ${JSON.stringify(c)}`);
    }
    await page.locator('#plot-signals').evaluate((e) => e.closest('.card').scrollIntoView());
    await shot('plots-zoomed-rest.png', { fullPage: false });
    const r2 = await page.locator('#plot-signals .u-over').boundingBox();
    await page.mouse.dblclick(r2.x + r2.width / 2, r2.y + r2.height / 2);
  });

  it('downloads the parameters JSON, calibrated CSV, trajectory CSV and GeoJSON', async () => {
    const get = async (kind) => {
      const [dl] = await Promise.all([page.waitForEvent('download'), page.click(`[data-dl="${kind}"]`)]);
      return { name: dl.suggestedFilename(), body: readFileSync(await dl.path(), 'utf8') };
    };
    const params = await get('params');
    assert.match(params.name, /\.calibration\.json$/);
    assert.equal(JSON.parse(params.body).parameters.length, 42);
    const cal = await get('calibrated');
    assert.match(cal.body.split('\n')[0], /^t/);
    assert.equal(cal.body.trim().split('\n').length, 7001 + 1);
    const traj = await get('trajectory');
    assert.equal(traj.body.trim().split('\n').length, 7001 + 1);
    const geo = JSON.parse((await get('geojson')).body);
    assert.equal(geo.type, 'FeatureCollection');
    // without a place it is at 0°, 0°: said at the button, with where to set one
    assert.equal(geo.features[0].properties.origin_arbitrary, true);
    assert.match(await text('#geo-note'), /latitude 0°, longitude 0° — set the place under Options → World Magnetic Model/);
    assert.equal(await page.getAttribute('[data-dl="geojson"]', 'aria-describedby'), 'geo-note');
    calibratedCsv = cal.body;
  });

  it('accepts a file dropped on the page (the calibrated CSV it just wrote)', async () => {
    const before = await runs(page);
    await page.evaluate((csv) => {
      const dt = new DataTransfer();
      dt.items.add(new File([csv], 'sample.calibrated.csv', { type: 'text/csv' }));
      const drop = document.getElementById('drop');
      drop.dispatchEvent(new DragEvent('dragover', { bubbles: true, cancelable: true, dataTransfer: dt }));
      drop.dispatchEvent(new DragEvent('drop', { bubbles: true, cancelable: true, dataTransfer: dt }));
    }, calibratedCsv);
    const st = await waitNewRun(page, before, ['results', 'error'], 60_000);
    assert.equal(st, 'results', `the dropped file failed: ${await text('#error').catch(() => '')}`);
    assert.equal(await text('#res-title'), 'sample.calibrated.csv');
    assert.match(await text('#res-sub'), /^7001 samples/);
    assert.equal(await page.locator('#params tr.param').count(), 42);
    // a CSV without units (the accelerometer in g): the import report writes units as m/s², not m/s^2
    const sim = lib.simulate('torso_walk', { seed: 4, duration: 5 });
    const r = sim.recording;
    const rows = ['t,acc_x,acc_y,acc_z,gyr_x,gyr_y,gyr_z'];
    for (let k = 0; k < r.length; k++) rows.push([r.t[k], ...[0, 1, 2].map((i) => r.acc[3 * k + i] / 9.80665), ...[0, 1, 2].map((i) => r.gyr[3 * k + i])].join(','));
    const again = await runs(page);
    await page.setInputFiles('#file-input', { name: 'g.csv', mimeType: 'text/csv', buffer: Buffer.from(rows.join('\n')) });
    assert.equal(await waitNewRun(page, again, ['results', 'error'], 60_000), 'results', await text('#error').catch(() => ''));
    const report = await text('#res-report');
    assert.match(report, /no unit given for the accelerometer; m\/s² assumed/);
    assert.match(report, /multiplied by 9\.80665 to get m\/s²/);
    assert.doesNotMatch(report, /\^2/);
  });

  it('imports several files at once (a Sensor Logger export: one CSV per sensor + metadata)', async () => {
    const sim = lib.simulate('torso_walk', { seed: 3, duration: 20 });
    const files = sensorLoggerFiles(sim.recording).map((f) => ({ name: f.name, mimeType: 'text/csv', buffer: Buffer.from(f.bytes) }));
    const before = await runs(page);
    await page.setInputFiles('#file-input', files);
    const st = await waitNewRun(page, before, ['results', 'error'], 60_000);
    assert.equal(st, 'results', `Sensor Logger failed: ${await text('#error').catch(() => '')}`);
    assert.match(await text('#res-title'), /^4 files/);
    assert.match(await text('#res-report'), /sensor_logger/);
    assert.match(await text('#res-report'), /android/);
    assert.equal(await page.locator('#params tr.param').count(), 42);
  });

  it('cancels a running calibration and keeps the previous results', async () => {
    // A 20-minute recording, so that the calibration is still running when cancel is clicked
    // (the 70-s sample now finishes in a fraction of a second).
    const long = lib.simulate('torso_walk', { seed: 6, duration: 1190 });
    const before = await runs(page);
    // the bar as the import starts: empty, not the last run's 100 %
    await page.evaluate(() => {
      window.__barAtImport = null;
      const title = document.getElementById('status-title');
      new MutationObserver(() => {
        if (window.__barAtImport === null && /^Reading/.test(title.textContent)) window.__barAtImport = { now: document.getElementById('progress').getAttribute('aria-valuenow'), width: getComputedStyle(document.getElementById('progress-fill')).width };
      }).observe(title, { childList: true, characterData: true, subtree: true });
    });
    assert.equal(await page.getAttribute('#progress', 'aria-valuenow'), '100', 'the last run ended at 100 %');
    // what the live region says meanwhile: the stages, not every progress line
    await page.evaluate(() => {
      window.__live = [];
      window.__lines = 0;
      new MutationObserver(() => window.__live.push(document.getElementById('status-live').textContent)).observe(document.getElementById('status-live'), { childList: true, characterData: true, subtree: true });
      new MutationObserver(() => window.__lines++).observe(document.getElementById('status-line'), { childList: true, characterData: true, subtree: true });
    });
    assert.equal(await page.getAttribute('#status', 'aria-live'), null, 'the status card itself is not a live region');
    await page.setInputFiles('#file-input', { name: 'long.imu.csv', mimeType: 'text/csv', buffer: Buffer.from(lib.toCalibratedCsv(long.recording)) });
    await page.waitForFunction((b) => Number(document.body.dataset.runs || 0) > b && document.body.dataset.state === 'running', before, { timeout: 30_000, polling: 20 });
    // While the worker computes, the page must stay responsive: timers fire on time.
    const gap = await page.evaluate(
      () =>
        new Promise((resolve) => {
          let last = performance.now();
          let worst = 0;
          const end = last + 400;
          const tick = () => {
            const now = performance.now();
            const running = document.body.dataset.state === 'running';
            if (running) worst = Math.max(worst, now - last);
            last = now;
            if (now < end && running) setTimeout(tick, 10);
            else resolve(worst);
          };
          setTimeout(tick, 10);
        }),
    );
    assert.deepEqual(await page.evaluate(() => window.__barAtImport), { now: '0', width: '0px' });
    await shot('calibration-running.png', { fullPage: false });
    console.log(`longest main-thread stall while calibrating a 20-min recording: ${gap.toFixed(0)} ms`);
    assert.ok(gap < 250, `the page stalled for ${gap} ms during the calibration`);
    // the previous results are marked as such while the new ones compute
    assert.match(await page.getAttribute('#results', 'class'), /\bstale\b/);
    assert.match(await text('#res-stale'), /^Previous results: 4 files .*a new calibration is running/);
    // the solver's iterations restart per round: the line names the round, one notation for the cost
    await page.waitForFunction(() => /round \d+, iteration \d+ · cost/.test(document.getElementById('status-line').textContent), null, { timeout: 20_000, polling: 20 });
    assert.match(await text('#status-line'), /^adjusting the 42 parameters · round \d+, iteration \d+ · cost \d\.\d{3}e[+-]\d+ · \d+ % · [\d.]+ s$/);
    await page.click('#btn-cancel');
    await waitState(page, ['results'], 15_000);
    assert.equal(await text('#status-title'), 'Cancelled');
    assert.equal(await page.locator('#error').isVisible(), false);
    // restored and said so; no greyed Cancel button or progress line left over
    await page.waitForTimeout(100); // a progress report queued for the next frame must not come back
    assert.match(await text('#status-line'), /^Cancelled; the results shown are still those of 4 files/);
    assert.equal(await page.locator('#btn-cancel').isVisible(), false);
    assert.equal(await page.locator('#progress').isVisible(), false);
    assert.doesNotMatch(await page.getAttribute('#results', 'class') ?? '', /\bstale\b/);
    assert.match(await text('#res-title'), /^4 files/);
    // the focus (it was on Cancel, now hidden) is on the button that runs the cancelled one again
    assert.equal(await page.evaluate(() => document.activeElement?.id), 'btn-run-again');
    assert.equal(await text('#btn-run-again'), 'Run it again');
    const live = await page.evaluate(() => window.__live);
    const lines = await page.evaluate(() => window.__lines);
    console.log(`while calibrating: ${lines} progress lines, ${live.length} live announcements (${live.join(' | ')})`);
    assert.ok(live.length <= 8 && live.length < lines, `${live.length} announcements for ${lines} lines`);
    assert.ok(live.some((t) => /^adjusting the 42 parameters…$/.test(t)) && /^Cancelled/.test(live[live.length - 1]), live.join(' | '));
    await shot('cancelled.png', { fullPage: false });
  });

  it('marks the loop closure when the recording is declared to end where it started', async () => {
    let before = await runs(page);
    await page.click('#btn-sample');
    assert.equal(await waitNewRun(page, before, ['results', 'error'], 60_000), 'results');
    assert.equal(await page.locator('#opt-changed').isVisible(), false);
    await page.click('#options summary');
    await page.check('#opt-returns');
    try {
      // the results shown used other options: said, with a button that runs them again
      assert.equal(await page.locator('#opt-changed').isVisible(), true, 'changed options are said');
      assert.match(await text('#opt-changed'), /^Options changed — run again to apply them to sample — simulated torso_walk \(seed 1\); the results shown used the previous options\.\s*Run again$/);
      await page.uncheck('#opt-returns');
      assert.equal(await page.locator('#opt-changed').isVisible(), false, 'changed back: nothing to say');
      await page.check('#opt-returns');
      await shot('options-changed.png', { fullPage: false, clip: { x: 0, y: 0, width: 1280, height: 700 } });
      before = await runs(page);
      await page.click('#btn-rerun');
      assert.equal(await waitNewRun(page, before, ['results', 'error'], 60_000), 'results');
      assert.match(await text('#res-title'), /^sample — simulated torso_walk/);
      assert.equal(await page.locator('#opt-changed').isVisible(), false, 'the results now use them');
      assert.match(await text('#summary'), /cupt 1/);
      // the constraints' names in words, this run's only
      assert.match(await text('#summary'), /cupt: the declared loop closure: back where it started/);
      assert.match(await text('#summary'), /rel_mag: the field turns as the gyro says/);
      assert.equal(await page.locator('#res-stale').isVisible(), false, 'new results: no "previous" label');
      assert.match(await text('#legend'), /loop closure/);
      await page.locator('.grid-traj').screenshot({ path: join(ARTIFACTS, 'sample-loop-closure.png') });
      assert.match(await text('#res-sub'), / · 9-DoF · /);
      // the magnetometer switched off: the subtitle does not claim 9 degrees of freedom in use
      await page.uncheck('#opt-mag');
      before = await runs(page);
      await page.click('#btn-rerun');
      assert.equal(await waitNewRun(page, before, ['results', 'error'], 60_000), 'results');
      assert.match(await text('#res-sub'), / · 9-DoF, magnetometer not used · /);
      // no magnetometer: the heading is relative, and the labels do not claim east and north
      assert.match(await text('#top-scale'), /· x, y level; heading 0 at the start, not north$/);
      assert.match(await text('#view3d-caption'), /the heading is 0 at the start \(no magnetometer heading\), not north/);
      assert.match(await text('#legend'), /reference \(.*turned \d+° (anti)?clockwise to the path's start heading, which is relative \(no magnetometer heading\)\)/);
    } finally {
      await page.check('#opt-mag');
      await page.uncheck('#opt-returns');
      await page.click('#options summary');
    }
  });

  it('checks the heading against a declared earth field, and asks for both of its numbers', async () => {
    // the sample's report line gives the simulated place's field
    const report = await text('#res-report');
    const m = report.match(/earth field is ([\d.]+) µT at an inclination of ([\d.]+)°/);
    assert.ok(m, report);
    await page.click('#options summary');
    try {
      await page.fill('#opt-earth-i', m[2]);
      let before = await runs(page);
      await page.click('#btn-sample');
      await waitState(page, ['error'], 15_000);
      assert.equal(await text('#error-code'), 'INVALID_OPTIONS');
      assert.match(await text('#error-message'), /intensity/);
      assert.equal(await text('#error-title'), 'Could not use these options');
      assert.equal(await page.getAttribute('#opt-earth-f', 'aria-invalid'), 'true', 'the missing field is marked');
      // an intensity outside the field's own range: named by its label, not the library's key
      await page.fill('#opt-earth-f', '500');
      assert.equal(await page.getAttribute('#opt-earth-f', 'aria-invalid'), null, 'typing clears the mark');
      await page.click('#btn-sample');
      await page.waitForFunction(() => /500/.test(document.getElementById('error-message').textContent), null, { timeout: 15_000 });
      assert.equal(await text('#error-title'), 'Could not use these options');
      const msg = await text('#error-message');
      assert.match(msg, /intensity \(µT\) must be from 15 to 80 µT, got 500/);
      assert.doesNotMatch(`${msg} ${await text('#error-where')}`, /earth_field|sample —/);
      assert.equal(await page.getAttribute('#opt-earth-f', 'aria-invalid'), 'true');
      assert.equal(await page.getAttribute('#opt-earth-i', 'aria-invalid'), null);
      // what to do: correct the option (another file would fail alike), and no "Run again" bar
      // offering the same failure
      assert.match(await text('#error-hint'), /correct the option under Options, then run again/);
      assert.equal(await page.locator('#opt-changed').isVisible(), false);
      await page.locator('#options').screenshot({ path: join(ARTIFACTS, 'options-invalid.png') });
      await page.fill('#opt-earth-f', m[1]);
      before = await runs(page);
      await page.click('#btn-sample');
      assert.equal(await waitNewRun(page, before, ['results', 'error'], 60_000), 'results');
      const summary = await text('#summary');
      // what was compared with what, the tolerances, and by how much it differs
      const h = summary.match(/absolute \(magnetic north\): the field at t = [\d.]+–[\d.]+ s \(([\d.]+) µT, inclination ([\d.]+)°\) is within 20 % and 2° of the declared earth field \(([\d.]+) µT, inclination ([\d.]+)°\): it differs by (\d+) % and ([\d.]+)°/);
      assert.ok(h, summary);
      assert.equal(Number(h[3]), Number(Number(m[1]).toFixed(1)));
      assert.equal(Number(h[4]), Number(Number(m[2]).toFixed(1)));
      assert.ok(Math.abs(Number(h[5]) - (100 * Math.abs(h[1] - h[3])) / h[3]) <= 1, h[0]);
      assert.ok(Number(h[6]) <= 2 && Math.abs(Number(h[6]) - Math.abs(h[2] - h[4])) <= 0.11, h[0]);
      // 10° steeper than the place's: no rest sees it, the heading is local and the page says so
      await page.fill('#opt-earth-i', String(Number(m[2]) + 10));
      before = await runs(page);
      await page.click('#btn-sample');
      assert.equal(await waitNewRun(page, before, ['results', 'error'], 60_000), 'results');
      const local = await text('#summary');
      assert.match(local, /local: the field at t = .* is not the earth's/, local);
      assert.match(local, /FIELD_NOT_EARTH/);
      // the World Magnetic Model, computed in the page: a date it does not cover is named …
      await page.fill('#opt-lat', '52.512');
      await page.fill('#opt-lon', '13.327');
      await page.fill('#opt-date', '2031-01-01');
      await page.click('#btn-wmm');
      assert.match(await text('#wmm-out'), /Could not compute the field: .*2029-12-31/);
      // … one it covers fills the field in (TU Berlin, mid-2021: 49.8 µT, 68.0°, 4.4° E)
      await page.fill('#opt-date', '2021-06-01');
      await page.click('#btn-wmm');
      assert.match(await text('#wmm-out'), /49\.84 ± 0\.1\d µT, inclination 67\.98 ± 0\.21°, declination 4\.44° E/);
      assert.equal(await page.inputValue('#opt-earth-f'), '49.8');
      assert.equal(await page.inputValue('#opt-earth-i'), '68.0');
      await shot('options-earth-field.png', { fullPage: false, clip: await page.locator('#options').boundingBox() });
      // the looked-up place is where the user recorded, not the simulated sample's place: the
      // sample is calibrated without that field (no false FIELD_NOT_EARTH), and says so
      before = await runs(page);
      await page.click('#btn-sample');
      assert.equal(await waitNewRun(page, before, ['results', 'error'], 60_000), 'results');
      assert.doesNotMatch(await text('#summary'), /FIELD_NOT_EARTH/);
      assert.match(await text('#res-earth'), /^The earth field under Options \(49\.8 µT, 68\.0°, the World Magnetic Model at 52\.512°, 13\.327° on 2021-06-01\) is for your recordings: the sample is simulated at its own place and was calibrated without it\.$/);
      assert.match(await text('#options summary'), /earth field 49\.8 µT, 68\.0°/, 'the closed Options say which field is set');
      // the GeoJSON is placed there; the sample's heading is absolute (unchecked), so turned by −D
      const [dl] = await Promise.all([page.waitForEvent('download'), page.click('[data-dl="geojson"]')]);
      const props = JSON.parse(readFileSync(await dl.path(), 'utf8')).features[0].properties;
      assert.deepEqual([props.origin.lat_deg, props.origin.lon_deg], [52.512, 13.327]);
      assert.ok(Math.abs(props.origin.heading_deg + 4.44) < 0.01, JSON.stringify(props.origin));
      assert.match(await text('#geo-note'), /^GeoJSON: placed at 52\.512°, 13\.327°/);
      assert.equal(props.heading, 'absolute');
      assert.equal(props.origin_arbitrary, false);
      // the sample keeps its own (standard) gravity; the place's applies to the user's recordings
      assert.match(await text('#summary'), /gravity\s+9\.80665 m\/s²/);
      assert.match(await text('#wmm-out'), /normal gravity 9\.812\d m\/s²/);
      // the sample's report offers the simulated place's field: "Use it" fills it in and runs again
      before = await runs(page);
      await page.click('#res-report button:has-text("Use it")');
      assert.equal(await waitNewRun(page, before, ['results', 'error'], 60_000), 'results');
      assert.deepEqual([await page.inputValue('#opt-earth-f'), await page.inputValue('#opt-earth-i')], [m[1], m[2]]);
      assert.match(await text('#summary'), /absolute \(magnetic north\)/);
      assert.match(await text('#res-report'), /the heading was checked against it/);
      assert.equal(await page.locator('#res-report button').count(), 0, 'in use: no button');
      assert.equal(await page.locator('#opt-changed').isVisible(), false);
      // the field in use is said beside the results, with one click to clear it
      assert.match(await text('#res-earth'), /^The heading was checked against the earth field set under Options: [\d.]+ µT, inclination [\d.]+° \(the sample's simulated place, for the sample only\)\. Clear it and run again$/);
      // checked: north without a hedge; unchecked (after the clear): "unchecked"
      assert.match(await text('#top-scale'), /x east, y north \(magnetic\)$/);
      before = await runs(page);
      await page.click('#btn-earth-clear');
      assert.equal(await waitNewRun(page, before, ['results', 'error'], 60_000), 'results');
      assert.match(await text('#top-scale'), /x east, y north \(magnetic, unchecked\)$/);
      assert.match(await text('#view3d-caption'), /magnetic north, if the field the heading was taken from is the earth's/);
      assert.deepEqual([await page.inputValue('#opt-earth-f'), await page.inputValue('#opt-earth-i')], ['', '']);
      assert.equal(await page.locator('#res-earth').isVisible(), false);
      assert.equal(await page.locator('#res-report button:has-text("Use it")').count(), 1);
    } finally {
      for (const id of ['#opt-earth-f', '#opt-earth-i', '#opt-lat', '#opt-lon']) await page.fill(id, '');
      await page.click('#options summary');
    }
  });

  it('shows a readable error for a malformed file, and then the sample still runs', async () => {
    const bad = 't_s,acc_x_mps2,acc_y_mps2,acc_z_mps2,gyr_x_radps,gyr_y_radps,gyr_z_radps\n0.00,0.1,0.0,9.8,0,0,0\n0.01,0.1,zero,9.8,0,0,0\n';
    await page.setInputFiles('#file-input', { name: 'broken.csv', mimeType: 'text/csv', buffer: Buffer.from(bad) });
    await waitState(page, ['error'], 15_000);
    const code = await text('#error-code');
    const msg = await text('#error-message');
    const where = await text('#error-where');
    console.log(`malformed file: ${code}: ${msg} [${where}]`);
    assert.match(code, /^[A-Z_]+$/);
    assert.notEqual(code, 'INTERNAL');
    assert.ok(msg.length > 10, msg);
    assert.match(`${msg} ${where}`, /line 3/);
    assert.match(`${msg} ${where}`, /broken\.csv/);
    await shot('error-state.png', { fullPage: false });
    await page.click('#btn-sample');
    await waitState(page, ['results'], 60_000);
    assert.equal(await page.locator('#error').isVisible(), false);
    assert.equal(await page.locator('#params tr.param').count(), 42);
  });

  it('lets the user choose the columns of a CSV whose names say nothing, then calibrates it', { timeout: 90_000 }, async () => {
    // A spreadsheet export in German: semicolons, decimal commas, g and deg/s in the names.
    const sim = lib.simulate('torso_walk', { seed: 4, duration: 15 });
    const r = sim.recording;
    const f = (v) => v.toFixed(6).replace('.', ',');
    const rows = ['Zeit (s);Beschl. X (g);Beschl. Y (g);Beschl. Z (g);Drehrate X (deg/s);Drehrate Y (deg/s);Drehrate Z (deg/s);Magnetfeld X (uT);Magnetfeld Y (uT);Magnetfeld Z (uT)'];
    for (let k = 0; k < r.length; k++) {
      const a = [0, 1, 2].map((i) => f(r.acc[3 * k + i] / 9.80665));
      const g = [0, 1, 2].map((i) => f((r.gyr[3 * k + i] * 180) / Math.PI));
      const m = [0, 1, 2].map((i) => f(r.mag[3 * k + i]));
      rows.push([f(r.t[k]), ...a, ...g, ...m].join(';'));
    }
    await page.setInputFiles('#file-input', { name: 'messung.csv', mimeType: 'text/csv', buffer: Buffer.from(rows.join('\n') + '\n') });
    // the chooser is the remedy: a calm line above it, not a red error card
    await waitState(page, ['columns'], 15_000);
    assert.equal(await page.locator('#columns').isVisible(), true);
    assert.equal(await page.locator('#error').isVisible(), false, 'no error card above the chooser');
    assert.equal(await text('#columns-info'), 'The columns of messung.csv were not recognised: choose them below.');
    assert.match(await text('#columns-title'), /messung\.csv/);
    // the preview shows the file's own first rows, and nothing is chosen that was not recognised
    assert.equal(await page.locator('#columns-preview tbody tr').count(), 5);
    assert.match(await text('#columns-preview thead'), /2: Beschl\. X \(g\)/);
    assert.equal(await page.inputValue('#col-t'), '');
    // importing with columns missing says which
    await page.click('#columns-import');
    assert.equal(await text('#columns-msg'), "Choose a column for the time, the accelerometer's x, y and z and the gyroscope's x, y and z.");
    // each dropdown is named by its group and its own label, not a bare "x" or "unit"
    for (const name of ['time column', 'accelerometer x', 'gyroscope z', 'magnetometer (optional) y', 'accelerometer unit', 'time unit'])
      assert.equal(await page.getByRole('combobox', { name, exact: true }).count(), 1, name);
    const pick = { t: 0, acc_x: 1, acc_y: 2, acc_z: 3, gyr_x: 4, gyr_y: 5, gyr_z: 6, mag_x: 7, mag_y: 8, mag_z: 9 };
    // one column for two quantities is refused, in the chooser's words
    for (const [role, i] of Object.entries({ ...pick, acc_y: 1 })) await page.selectOption(`#col-${role}`, String(i));
    await page.click('#columns-import');
    assert.equal(await text('#columns-msg'), "The accelerometer's x and y are both column 2: choose a column of its own for each.");
    assert.equal(await page.locator('#columns').isVisible(), true);
    for (const [role, i] of Object.entries(pick)) await page.selectOption(`#col-${role}`, String(i));
    assert.equal(await text('#columns-msg'), '', 'a new choice clears the message');
    await page.locator('#columns').screenshot({ path: join(ARTIFACTS, 'columns-chooser.png') });
    const before = await runs(page);
    await page.click('#columns-import');
    await waitNewRun(page, before, ['running', 'results', 'error'], 30_000);
    const st = await waitState(page, ['results', 'error'], 60_000);
    assert.equal(st, 'results', `the chosen columns failed: ${await text('#error').catch(() => '')}`);
    assert.equal(await page.locator('#columns').isVisible(), false);
    assert.match(await text('#res-title'), /messung\.csv/);
    assert.match(await text('#res-sub'), new RegExp(`${r.length} samples`));
    // the import report says which column became what (the units are read from the names)
    assert.match(await text('#res-report'), /acc_x=Beschl\. X \(g\)/);
    assert.match(await text('#res-report'), /^Format generic_csv, with the columns you chose\./);
    assert.doesNotMatch(await text('#res-report'), /as requested/);
    assert.equal(await page.locator('#params tr.param').count(), 42);
  });

  it("titles an importer's INVALID_OPTIONS as the recording's, not the page's Options", async () => {
    const j = JSON.stringify({ t: [0, 0.01, 0.02], acc: [[0, 0, 9.8], [0, 0, 9.8], [0, 0, 9.8]], gyr: [[0, 0, 0], [0, 0, 0], [0, 0, 0]], acc_unit: 'furlongs' });
    await page.setInputFiles('#file-input', { name: 'x.json', mimeType: 'application/json', buffer: Buffer.from(j) });
    assert.equal(await waitState(page, ['error'], 15_000), 'error');
    assert.equal(await text('#error-code'), 'INVALID_OPTIONS');
    assert.equal(await text('#error-title'), 'Could not use this recording');
    assert.match(await text('#error-message'), /unknown unit 'furlongs' in acc_unit/);
    assert.equal(await text('#error-hint'), 'The page is still working: try another file, or run the sample.');
  });

  it('offers no column chooser for a file with too few columns to be a recording: the error says why', async () => {
    await page.setInputFiles('#file-input', { name: 'notes.csv', mimeType: 'text/csv', buffer: Buffer.from('foo,bar,baz\n1,2,3\n4,5,6\n') });
    assert.equal(await waitState(page, ['error', 'columns'], 15_000), 'error');
    assert.equal(await page.locator('#columns').isVisible(), false);
    assert.equal(await text('#error-code'), 'MISSING_COLUMN');
    assert.match(await text('#error-message'), /the file has 3 columns \(foo, bar, baz\), and a recording needs at least seven/);
    assert.equal(await text('#error-hint'), 'The page is still working: try another file, or run the sample.');
  });

  it('closes a column chooser when another input is given (a reference file alone, the recorder)', async () => {
    const sim = lib.simulate('torso_walk', { seed: 5, duration: 5 });
    const rows = lib.toCalibratedCsv(sim.recording).trim().split('\n');
    rows[0] = rows[0].split(',').map((_, i) => String.fromCharCode(97 + i)).join(',');
    const anon = { name: 'anon.csv', mimeType: 'text/csv', buffer: Buffer.from(rows.join('\n') + '\n') };
    await page.setInputFiles('#file-input', anon);
    await page.locator('#columns').waitFor({ state: 'visible', timeout: 10_000 });
    // (scored against the results shown, messung.csv's, whose times it covers only in part:
    // the page asks before it scores them, the results stay as they were, no error card)
    await page.setInputFiles('#file-input', { name: 'walk.ref.csv', mimeType: 'text/csv', buffer: Buffer.from(sim.refCsv) });
    await page.locator('#ref-ask').waitFor({ state: 'visible', timeout: 10_000 });
    assert.equal(await page.evaluate(() => document.body.dataset.state), 'results');
    assert.equal(await page.locator('#error').isVisible(), false);
    assert.equal(await text('#ref-ask-title'), 'walk.ref.csv is probably not the reference of messung.csv', 'not "Could not use this recording"');
    assert.match(await text('#ref-ask-text'), /^The reference spans 15\.0 s .* the recording \d+\.\d s .*only the common part is scored/);
    assert.match(await text('#res-title'), /messung\.csv/);
    assert.equal(await page.locator('#columns').isVisible(), false, 'the chooser of anon.csv stays open under the new message');
    await page.click('#ref-ask-keep');
    // the next test starts the recorder with the chooser open
    await page.setInputFiles('#file-input', anon);
    await page.locator('#columns').waitFor({ state: 'visible', timeout: 10_000 });
  });

  it('says clearly that there are no motion sensors to record from', async () => {
    // every text the sample counts show meanwhile: none (a desktop's one empty devicemotion event
    // is no sample to count)
    await page.evaluate(() => {
      window.__counts = [];
      new MutationObserver(() => window.__counts.push(document.getElementById('rec-counts').textContent)).observe(document.getElementById('rec-counts'), { childList: true, characterData: true, subtree: true });
    });
    await page.click('#btn-record');
    assert.equal(await page.locator('#columns').isVisible(), false, 'recording is a new input: the chooser closes');
    await page.waitForFunction(() => document.getElementById('rec-msg').classList.contains('bad'), null, { timeout: 15_000 });
    assert.match(await text('#rec-msg'), /No motion sensors/);
    assert.deepEqual((await page.evaluate(() => window.__counts)).filter((t) => t !== ''), [], 'no counts shown before real samples');
    assert.equal(await page.locator('#btn-record').isEnabled(), true);
    // nothing was recorded: no sample counts, no running time, the card idle again
    assert.equal(await text('#rec-counts'), '');
    assert.equal(await text('#rec-timer'), '0:00.0');
    assert.doesNotMatch(await page.getAttribute('#src-record', 'class'), /active/);
    assert.equal(await text('#btn-record'), 'Start recording');
  });

  it('says that nothing was recorded when stopped before the sensors delivered a reading (no error, nothing to save)', async () => {
    await page.click('#btn-record');
    // until real readings arrive the page waits: it does not claim to record
    await page.waitForFunction(() => /^Waiting for the motion sensors/.test(document.getElementById('rec-msg').textContent), null, { timeout: 10_000 });
    assert.equal(await text('#btn-record'), 'Stop');
    assert.equal(await text('#rec-timer'), '0:00.0');
    const before = await runs(page);
    await page.click('#btn-record');
    assert.equal(await text('#rec-msg'), 'Stopped before the motion sensors delivered any reading: nothing was recorded.');
    assert.doesNotMatch(await page.getAttribute('#rec-msg', 'class') ?? '', /\bbad\b/, 'not an error');
    assert.equal(await page.locator('#error').isVisible(), false, 'no red error card');
    assert.equal(await page.locator('#btn-rec-save').isVisible(), false, 'nothing to save');
    assert.equal(await runs(page), before, 'nothing calibrated');
    assert.notEqual(await page.evaluate(() => document.body.dataset.state), 'error');
    assert.equal(await text('#btn-record'), 'Start recording');
    await page.locator('#src-record').screenshot({ path: join(ARTIFACTS, 'record-stopped-early.png') });
  });

  it('records this device (fake Generic Sensors fed with a simulation), calibrates it, and saves the recording', { timeout: 90_000 }, async () => {
    // a recording made as the ONE_POSE advice says: rests on three other faces first
    const sim = lib.simulate('phone_check', { seed: 6, duration: 2, extraRestPoses: 3 });
    const r = sim.recording;
    const data = { t: Array.from(r.t), acc: Array.from(r.acc), gyr: Array.from(r.gyr), mag: Array.from(r.mag) };
    // Sensors that replay the simulation 20× faster than real time, with its timestamps.
    await page.evaluate((d) => {
      const make = (kind) =>
        class extends EventTarget {
          start() {
            this.k = 0;
            this.timer = setInterval(() => {
              for (let j = 0; j < 20 && this.k < d.t.length; j++, this.k++) {
                this.timestamp = 1000 + 1000 * d.t[this.k];
                [this.x, this.y, this.z] = d[kind].slice(3 * this.k, 3 * this.k + 3);
                this.dispatchEvent(new Event('reading'));
              }
            }, 10);
          }
          stop() {
            clearInterval(this.timer);
          }
        };
      Object.assign(window, { Accelerometer: make('acc'), Gyroscope: make('gyr'), Magnetometer: make('mag') });
      navigator.permissions.query = async () => ({ state: 'granted' });
    }, data);
    // every sensor (each on its own timer) has delivered the whole simulation: stopping earlier
    // could cut the last sample of one of them
    const allDelivered = (n) => {
      const m = /accelerometer (\d+) · gyroscope (\d+) · magnetometer (\d+)/.exec(document.getElementById('rec-counts').textContent);
      return Boolean(m) && m.slice(1).every((c) => Number(c) >= n);
    };
    assert.equal(await page.locator('#btn-rec-save').isVisible(), false, 'nothing to save before a recording');
    await page.click('#btn-record');
    await page.waitForFunction(() => /^Recording/.test(document.getElementById('rec-msg').textContent), null, { timeout: 10_000 });
    assert.equal(await text('#rec-msg'), 'Recording from the motion sensors (the Generic Sensor API)…');
    await page.waitForFunction(allDelivered, r.length, { timeout: 20_000 });
    const before = await runs(page);
    await page.click('#btn-record'); // stop and calibrate
    await waitNewRun(page, before, ['running', 'results', 'error'], 30_000);
    const st = await waitState(page, ['results', 'error'], 60_000);
    assert.equal(st, 'results', `the recording failed: ${await text('#error').catch(() => '')}`);
    assert.match(await text('#res-title'), /this device \(generic-sensor/);
    assert.equal(await page.locator('#res-tip').isVisible(), false, 'no advice for a recording with rests on several faces');
    assert.match(await text('#rec-msg'), new RegExp(`Recorded .*, ${r.length} samples\\.`));
    // the recording itself can be saved: the simulation's samples, in the generic CSV
    const [dl] = await Promise.all([page.waitForEvent('download'), page.click('#btn-rec-save')]);
    assert.match(dl.suggestedFilename(), /^recording_.*\.csv$/);
    const saved = lib.importFiles([{ name: 'saved.csv', bytes: readFileSync(await dl.path()) }]).recording;
    assert.equal(saved.length, r.length);
    assert.equal(saved.hasMag, true);
    let worst = 0;
    for (let i = 0; i < r.acc.length; i++) worst = Math.max(worst, Math.abs(saved.acc[i] - r.acc[i]), Math.abs(saved.gyr[i] - r.gyr[i]), Math.abs(saved.mag[i] - r.mag[i]));
    assert.ok(worst < 1e-9, `saved samples differ by ${worst}`);

    // A capture that is not a valid recording (a timestamp goes back): an error, and the
    // capture itself is still saved, as the importer's JSON streams.
    await page.evaluate(() => {
      const Acc = window.Accelerometer;
      window.Accelerometer = class extends Acc {
        dispatchEvent(ev) {
          if (this.k === 300) this.timestamp -= 50; // 50 ms back, once
          return super.dispatchEvent(ev);
        }
      };
    });
    await page.click('#btn-record');
    await page.waitForFunction(allDelivered, r.length, { timeout: 20_000 });
    await page.click('#btn-record');
    await waitState(page, ['error'], 15_000);
    assert.match(await text('#error-code'), /NON_MONOTONIC_TIME|PARSE/);
    assert.equal(await page.locator('#btn-rec-save').isVisible(), true);
    assert.match(await text('#rec-msg'), /not a valid recording .*save it/);
    assert.equal(await text('#btn-rec-save'), 'Save the capture (JSON)');
    const [dl2] = await Promise.all([page.waitForEvent('download'), page.click('#btn-rec-save')]);
    assert.match(dl2.suggestedFilename(), /^recording_.*\.capture\.json$/);
    const cap = JSON.parse(readFileSync(await dl2.path(), 'utf8'));
    assert.equal(cap.time_unit, 'ms');
    assert.deepEqual([cap.acc.t.length, cap.gyr.t.length, cap.mag.t.length], [r.length, r.length, r.length]);
    assert.equal(cap.acc.t[300], cap.acc.t[299] - 40, 'the glitch is kept as it was recorded');
    assert.equal(cap.gyr.z[123], r.gyr[3 * 123 + 2]);
  });

  it('calibrates an uploaded BROAD recording (with its reference) and shows 42 parameters', { timeout: 150_000 }, async (t) => {
    if (!existsSync(BROAD)) {
      t.skip(`${BROAD} is absent`);
      return;
    }
    const files = existsSync(BROAD_REF) ? [BROAD, BROAD_REF] : [BROAD];
    const t0 = Date.now();
    const before = await runs(page);
    await page.setInputFiles('#file-input', files);
    await waitNewRun(page, before, ['running', 'results', 'error'], 30_000);
    const st = await waitState(page, ['results', 'error'], 140_000);
    assert.equal(st, 'results', `BROAD failed: ${await text('#error').catch(() => '')}`);
    console.log(`BROAD upload → results: ${((Date.now() - t0) / 1000).toFixed(1)} s`);
    assert.match(await text('#res-title'), /14_undisturbed_slow_translation_with_breaks_B/);
    assert.equal(await page.locator('#params tr.param').count(), 42);
    assert.ok((await page.evaluate(() => globalThis.__imuSelfcal.pathPixels())) > 100);
    if (files.length === 2) {
      assert.equal(await page.locator('#metrics-card').isVisible(), true);
      assert.deepEqual(await page.locator('#metrics thead th').allInnerTexts().then((h) => h.map((x) => x.toLowerCase())), ['metric', 'raw', 'trivial', 'calibrated', 'vs raw', 'vs trivial']);
      // the note under the table names every row where the calibrated figure loses, from the table's own figures
      const rows = await page.locator('#metrics tbody tr:not(.dim)').evaluateAll((trs) => trs.map((tr) => [...tr.cells].map((c) => c.textContent)));
      // (losing: calibrated higher by more than 5 % (material) once rounded, "+x %" in the vs-raw (4) or vs-trivial (5) column)
      const losing = (col) => rows.filter((r) => Number(/^\+(\d+) %$/.exec(r[col + 3])?.[1] ?? 0) > 5).map((r) => r[0].replace(/ \([^()]*\)$/, ''));
      const note = await page.locator('#metrics-worse').innerText().catch(() => '');
      const want = [];
      if (losing(1).length) want.push(`worse than raw on: ${losing(1).join(', ')}`);
      if (losing(2).length) want.push(`worse than the trivial baseline on: ${losing(2).join(', ')}`);
      if (want.length) assert.ok(note.startsWith(`The calibrated figures are ${want.join('; ')}.`), `${note} | ${want.join('; ')}`);
      else assert.equal(await page.locator('#metrics-worse').isVisible(), false);
      await vsCellsAgree();
      // the navigation's own orientation: only the calibrated column has one
      const nav = rows.find((r) => /^navigation orientation RMSE/.test(r[0]));
      assert.ok(nav, rows.map((r) => r[0]).join(' | '));
      assert.deepEqual([nav[1], nav[2]], ['—', '—']);
      assert.ok(Number(nav[3]) > 0 && Number(nav[3]) < 5, nav.join(' | '));
      assert.equal(await page.locator('#metrics-refnote').isVisible(), false, "the recording's own reference: no doubt about it");
      assert.match(await text('#metrics-how'), /vs the reference\./);
      assert.match(await text('#metrics-legend'), /orientation of the reference/);
      // the trajectory's caveat gives the table's position error @ 10 s, and the reference is visible on top
      const pos = rows.find((r) => /^position error after 10 s/.test(r[0]));
      assert.match(await text('#traj-caveat'), new RegExp(`^Positions from an IMU alone drift between rests.* off by ${pos[3].replace('.', '\\.')} m after 10 s`));
      const refPx = await page.evaluate(() => globalThis.__imuSelfcal.refPixels());
      assert.ok(refPx > 100, `only ${refPx} pixels of the reference are visible in the top view`);
      assert.match(await text('#legend'), /reference/);
      // beside the drawing, in words: how far the reference went, how far the path is from it
      assert.match(await text('#traj-ref'), /^The reference: the device was never more than [\d.]+ m from where it started\. The drawn path reaches [\d.]+ m from its start and ends [\d.]+ m from the reference's end point \(at worst [\d.]+ m from it\)\./);
      // no earth field declared: north is the field's, unchecked
      assert.match(await text('#top-scale'), /x east, y north \(magnetic, unchecked\)$/);
    }
    await shot('broad-results.png');
  });

  it("does not carry the sample's earth field (Use it) to an uploaded recording, and says so (BROAD 05)", { timeout: 90_000 }, async (t) => {
    if (!existsSync(BROAD_05)) {
      t.skip(`${BROAD_05} is absent`);
      return;
    }
    let before = await runs(page);
    await page.click('#btn-sample');
    assert.equal(await waitNewRun(page, before, ['results', 'error'], 60_000), 'results');
    before = await runs(page);
    await page.click('#res-report button:has-text("Use it")');
    assert.equal(await waitNewRun(page, before, ['results', 'error'], 60_000), 'results');
    const field = [await page.inputValue('#opt-earth-f'), await page.inputValue('#opt-earth-i')];
    assert.ok(field.every((v) => v !== ''), JSON.stringify(field));
    assert.match(await text('#options summary'), new RegExp(`earth field ${field[0]} µT, ${field[1]}° \\(the sample's\\)`));
    before = await runs(page);
    await page.setInputFiles('#file-input', BROAD_05);
    assert.equal(await waitNewRun(page, before, ['results', 'error'], 60_000), 'results', await text('#error').catch(() => ''));
    // no false warning: the simulated place's field was not applied to BROAD 05, and the page says so
    assert.doesNotMatch(await text('#summary'), /FIELD_NOT_EARTH/);
    assert.equal(await page.locator('#res-warn-list li:has-text("FIELD_NOT_EARTH")').count(), 0);
    assert.deepEqual([await page.inputValue('#opt-earth-f'), await page.inputValue('#opt-earth-i')], ['', '']);
    assert.equal(await page.locator('#res-earth').isVisible(), true);
    assert.match(await text('#res-earth'), new RegExp(`^The earth field the sample set under Options \\(${field[0]} µT, ${field[1]}°: the simulated place's\\) was cleared: it is not where 05_\\S+\\.imu\\.csv was recorded\\.`));
    assert.doesNotMatch(await text('#options summary'), /earth field/);
    await page.locator('.result-head').screenshot({ path: join(ARTIFACTS, 'broad05-earth-cleared.png') });
    // a field the user typed does apply, and is said beside the results with a one-click clear
    await page.click('#options summary');
    try {
      await page.fill('#opt-earth-f', field[0]);
      await page.fill('#opt-earth-i', field[1]);
      before = await runs(page);
      await page.click('#btn-rerun');
      assert.equal(await waitNewRun(page, before, ['results', 'error'], 60_000), 'results');
      assert.match(await text('#res-earth'), /^The heading was checked against the earth field set under Options: .*\(typed in under Options\)\. If it is not where this was recorded, its warnings are false\./);
      assert.match(await text('#summary'), /FIELD_NOT_EARTH/, 'the typed field is not BROAD 05\'s place');
      before = await runs(page);
      await page.click('#btn-earth-clear');
      assert.equal(await waitNewRun(page, before, ['results', 'error'], 60_000), 'results');
      assert.doesNotMatch(await text('#summary'), /FIELD_NOT_EARTH/);
      assert.equal(await page.locator('#res-earth').isVisible(), false);
    } finally {
      await page.fill('#opt-earth-f', '');
      await page.fill('#opt-earth-i', '');
      await page.click('#options summary');
    }
  });

  it("asks before another recording's reference replaces the sample's scoring; a mismatched pair is calibrated, its reference's problem said apart", { timeout: 120_000 }, async (t) => {
    const ref05 = BROAD_05.replace(/\.imu\.csv$/, '.ref.csv');
    const ref31 = BROAD_MAGNET.replace(/\.imu\.csv$/, '.ref.csv');
    if (!existsSync(BROAD_05) || !existsSync(ref05) || !existsSync(ref31)) {
      t.skip('BROAD 05 or 31 is absent');
      return;
    }
    let before = await runs(page);
    await page.click('#btn-sample');
    assert.equal(await waitNewRun(page, before, ['results', 'error'], 60_000), 'results');
    const table = await text('#metrics');
    before = await runs(page);
    await page.setInputFiles('#file-input', ref05);
    await page.locator('#ref-ask').waitFor({ state: 'visible', timeout: 20_000 });
    assert.match(await text('#ref-ask-title'), /^05_\S+\.ref\.csv is probably not the reference of sample — simulated torso_walk/);
    assert.match(await text('#ref-ask-text'), /^The reference spans 207\.2 s .* the recording 70\.0 s .*The results keep their scoring against the simulation's truth unless you choose otherwise\.$/);
    assert.equal(await text('#metrics'), table, "the sample's scoring stays while asking");
    assert.match(await text('#metrics-ref'), /^\(scored against the simulation's truth/);
    assert.equal(await page.evaluate(() => document.body.dataset.state), 'results');
    await page.locator('#ref-ask').screenshot({ path: join(ARTIFACTS, 'reference-ask.png') });
    await page.click('#ref-ask-keep');
    assert.equal(await page.locator('#ref-ask').isVisible(), false);
    assert.equal(await text('#metrics'), table);
    assert.equal(await runs(page), before, 'no calibration');
    // a pair that does not belong together: the recording is calibrated and shown unscored;
    // the page asks about the reference, as for one added later
    before = await runs(page);
    await page.setInputFiles('#file-input', [BROAD_05, ref31]);
    assert.equal(await waitNewRun(page, before, ['results', 'error'], 60_000), 'results', await text('#error').catch(() => ''));
    assert.equal(await page.locator('#error').isVisible(), false, 'not "Could not use this recording"');
    assert.match(await text('#res-title'), /05_undisturbed_slow_rotation_with_breaks_B/);
    assert.equal(await page.locator('#params tr.param').count(), 42);
    await page.locator('#ref-ask').waitFor({ state: 'visible', timeout: 10_000 });
    assert.equal(await text('#ref-ask-title'), '31_disturbed_stationary_magnet_D.ref.csv is probably not the reference of 05_undisturbed_slow_rotation_with_breaks_B.imu.csv');
    assert.match(await text('#ref-ask-text'), /The results stay unscored unless you choose otherwise\.$/);
    assert.equal(await page.locator('#metrics-card').isVisible(), false);
    assert.equal(await page.locator('#traj-ref').isVisible(), false, 'no reference drawn or compared');
    assert.ok((await page.evaluate(() => globalThis.__imuSelfcal.pathPixels())) > 100);
    await shot('reference-mismatched-pair.png', { fullPage: false });
    // scored anyway when the user says so
    await page.click('#ref-ask-use');
    assert.equal(await page.locator('#metrics-card').isVisible(), true);
    assert.match(await text('#metrics-refnote'), /This reference may belong to another recording/);
    // the next input without a reference question: the card goes
    before = await runs(page);
    await page.click('#btn-sample');
    assert.equal(await waitNewRun(page, before, ['results', 'error'], 60_000), 'results');
    assert.equal(await page.locator('#ref-ask').isVisible(), false);
    assert.equal(await page.locator('#ref-problem').isVisible(), false);
    // a reference with no time in common cannot score anything: said apart, nothing changes
    const table2 = await text('#metrics');
    const far = lib.simulate('torso_walk', { seed: 5, duration: 5 }).refCsv.trim().split('\n')
      .map((l, i) => (i === 0 ? l : l.replace(/^[^,]*/, (t0) => String(Number(t0) + 1000))))
      .join('\n') + '\n';
    await page.setInputFiles('#file-input', { name: 'far.ref.csv', mimeType: 'text/csv', buffer: Buffer.from(far) });
    await page.locator('#ref-problem').waitFor({ state: 'visible', timeout: 10_000 });
    assert.equal(await text('#ref-problem-code'), 'LENGTH_MISMATCH');
    assert.match(await text('#ref-problem-message'), /have no time in common/);
    assert.match(await text('#ref-problem-hint'), /^Nothing changed: the results shown and their scoring against/);
    assert.equal(await text('#metrics'), table2);
  });

  it('scores the results shown against a reference added afterwards (BROAD 05), without calibrating again', { timeout: 90_000 }, async (t) => {
    const ref05 = BROAD_05.replace(/\.imu\.csv$/, '.ref.csv');
    if (!existsSync(BROAD_05) || !existsSync(ref05)) {
      t.skip(`${BROAD_05} or its reference is absent`);
      return;
    }
    let before = await runs(page);
    await page.setInputFiles('#file-input', BROAD_05);
    assert.equal(await waitNewRun(page, before, ['results', 'error'], 60_000), 'results', await text('#error').catch(() => ''));
    assert.equal(await page.locator('#metrics-card').isVisible(), false, 'no reference yet: no table');
    const refPx0 = await page.evaluate(() => globalThis.__imuSelfcal.refPixels());
    const [dl] = await Promise.all([page.waitForEvent('download'), page.click('[data-dl="calibrated"]')]);
    const calibrated = lib.importFiles([{ name: 'c.csv', bytes: readFileSync(await dl.path()) }]).recording;
    before = await runs(page);
    await page.setInputFiles('#file-input', ref05);
    await page.locator('#metrics-card').waitFor({ state: 'visible', timeout: 20_000 });
    assert.equal(await runs(page), before, 'no new calibration');
    assert.equal(await page.evaluate(() => document.body.dataset.state), 'results');
    assert.equal(await page.locator('#error').isVisible(), false);
    assert.equal(await text('#status-title'), 'Reference 05_undisturbed_slow_rotation_with_breaks_B.ref.csv added to 05_undisturbed_slow_rotation_with_breaks_B.imu.csv');
    assert.match(await text('#status-line'), /without calibrating again/);
    assert.match(await text('#metrics-ref'), /^\(scored against 05_undisturbed_slow_rotation_with_breaks_B\.ref\.csv/);
    // the table's figures are this reference's: raw from the file, calibrated from the page's own CSV
    const refCsv = readFileSync(ref05, 'utf8');
    const raw = lib.evaluate(lib.importFiles([{ name: '05.imu.csv', bytes: readFileSync(BROAD_05) }]).recording, refCsv, { name: 'reference' });
    const cal = lib.evaluate(calibrated, refCsv, { name: 'reference' });
    const rows = await page.locator('#metrics tbody tr').evaluateAll((trs) => trs.map((tr) => [...tr.cells].map((c) => c.textContent)));
    const row = (label) => rows.find((r) => r[0].startsWith(label)) ?? assert.fail(`no row ${label}: ${JSON.stringify(rows)}`);
    const close = (cell, v) => Math.abs(Number(cell) - v) <= 0.006 * Math.abs(v) + 1e-9;
    for (const [label, k] of [['velocity error after 10 s', 'velocity_10s_mps'], ['orientation RMSE', 'orientation_rmse_deg'], ['position error after 10 s', 'position_10s_m']]) {
      assert.ok(close(row(label)[1], raw[k]), `${label} raw: ${row(label)[1]} vs ${raw[k]}`);
      assert.ok(close(row(label)[3], cal[k]), `${label} calibrated: ${row(label)[3]} vs ${cal[k]}`);
    }
    assert.equal(row('10-s windows scored')[1], String(raw.windows));
    // the reference is drawn too
    assert.match(await text('#legend'), /reference/);
    await shot('broad05-reference-added.png', { fullPage: false });
    // (BROAD 05 turns in place: its reference moves 0.3 m, a few pixels at the path's scale)
    const refPx = await page.evaluate(() => globalThis.__imuSelfcal.refPixels());
    assert.ok(refPx > 0 && refPx0 === 0, `${refPx0} → ${refPx} reference pixels`);
    // … so the page says in words that the metres of path drawn are drift
    const words = await text('#traj-ref');
    const reach = Number(/never more than ([\d.]+) m/.exec(words)?.[1]);
    const end = Number(/ends ([\d.]+) m from the reference's end point/.exec(words)?.[1]);
    assert.ok(reach < 1 && end > 3, words);
    assert.match(words, /Most of the drawn motion is integration drift, not movement of the device\.$/);
    assert.match(await page.getAttribute('#traj-ref', 'class'), /\bdrift\b/);
  });

  it('lists the warnings of BROAD 31 (a magnet: the magnetometer not calibrated) apart from the tip', { timeout: 90_000 }, async (t) => {
    const ref = BROAD_MAGNET.replace(/\.imu\.csv$/, '.ref.csv');
    if (!existsSync(BROAD_MAGNET) || !existsSync(ref)) {
      t.skip(`${BROAD_MAGNET} or its reference is absent`);
      return;
    }
    const before = await runs(page);
    await page.setInputFiles('#file-input', [BROAD_MAGNET, ref]);
    assert.equal(await waitNewRun(page, before, ['results', 'error'], 60_000), 'results', await text('#error').catch(() => ''));
    const items = await page.locator('#res-warn-list li').allInnerTexts();
    assert.match(items[0] ?? '', /^The magnetometer was not calibrated \(disturbed field\) MAG_INCONSISTENT\n.*keeps its prior (values \(uncalibrated|\(uncalibrated\) values)/s, items.join(' | '));
    assert.match(await page.locator('#res-warn-list li').first().getAttribute('class'), /serious/);
    // the library's option names are said as the form's labels
    assert.match(items[0], /untick Options → “Use the magnetometer”/);
    assert.doesNotMatch(items.join(' '), /use_magnetometer|options\.prior|options\.instability/);
    assert.ok(!items.some((i) => /ONE_POSE/.test(i)), 'ONE_POSE is the tip, not a list item');
    assert.match(await text('#res-tip'), /^To calibrate better: every rest in this recording is in one pose.*Start the next recording by resting/);
    await page.locator('.result-head').screenshot({ path: join(ARTIFACTS, 'broad31-warnings.png') });
    // another recording's reference (BROAD 05's, 207 s, for this 174-s recording) given with
    // it: the results are shown unscored and the page asks; scored anyway, on the common part,
    // a warning above the table says that it may be the wrong one
    const ref05 = BROAD_05.replace(/\.imu\.csv$/, '.ref.csv');
    if (existsSync(ref05)) {
      const again = await runs(page);
      await page.setInputFiles('#file-input', [BROAD_MAGNET, ref05]);
      assert.equal(await waitNewRun(page, again, ['results', 'error'], 60_000), 'results', await text('#error').catch(() => ''));
      await page.locator('#ref-ask').waitFor({ state: 'visible', timeout: 20_000 });
      assert.equal(await page.locator('#metrics-card').isVisible(), false, 'unscored while asking');
      await page.click('#ref-ask-use');
      assert.match(await text('#metrics-refnote'), /^This reference may belong to another recording: the reference spans 207\.2 s \(0\.0–207\.2 s\) and the recording 174\.4 s .*if this is not the recording's own reference, the figures mean nothing\.$/);
      const order = await page.evaluate(() => document.getElementById('metrics-refnote').compareDocumentPosition(document.getElementById('metrics')) & Node.DOCUMENT_POSITION_FOLLOWING);
      assert.ok(order, 'the warning comes before the table');
      assert.doesNotMatch(await text('#metrics-worse').catch(() => ''), /reference spans/, 'apart from the worse-than note');
      // its figures barely change: changes that round to 0 % are "0 %", in neither colour
      const cells = await vsCellsAgree();
      assert.ok(cells.includes('0 %'), cells.join(' '));
      await page.locator('#metrics-card').screenshot({ path: join(ARTIFACTS, 'broad31-wrong-reference.png') });
    }
    // BROAD 14's reference added alone (no new calibration) gets the same warning; its path
    // moves, so the dark theme's test after this one sees it in the top view
    if (existsSync(BROAD_REF)) {
      const again = await runs(page);
      const table = await text('#metrics');
      await page.setInputFiles('#file-input', BROAD_REF);
      // not replacing the scoring shown without a word: asked first, and kept when the answer is no
      await page.locator('#ref-ask').waitFor({ state: 'visible', timeout: 20_000 });
      assert.match(await text('#ref-ask-title'), /^14_undisturbed_slow_translation_with_breaks_B\.ref\.csv is probably not the reference of 31_/);
      assert.match(await text('#ref-ask-text'), /^The reference spans 193\.9 s .*The results keep their scoring against 05_\S+\.ref\.csv unless you choose otherwise\.$/);
      assert.equal(await page.evaluate(() => document.activeElement?.id), 'ref-ask-keep');
      assert.equal(await text('#metrics'), table, 'the scoring shown is unchanged while asking');
      await page.click('#ref-ask-keep');
      assert.equal(await page.locator('#ref-ask').isVisible(), false);
      assert.equal(await text('#metrics'), table);
      await page.setInputFiles('#file-input', BROAD_REF);
      await page.locator('#ref-ask').waitFor({ state: 'visible', timeout: 20_000 });
      await page.click('#ref-ask-use');
      await page.waitForFunction(() => /^Reference 14_/.test(document.getElementById('status-title').textContent), null, { timeout: 20_000 });
      assert.equal(await runs(page), again);
      assert.match(await text('#metrics-refnote'), /^This reference may belong to another recording: the reference spans 193\.9 s \(0\.0–193\.9 s\) and the recording 174\.4 s /);
    }
  });

  it('has a readable dark theme: dark background, light text with a contrast of at least 4.5', async () => {
    await page.emulateMedia({ colorScheme: 'dark' });
    try {
      await page.waitForTimeout(200); // the canvases and plots redraw in the new colours
      const c = await page.evaluate(() => {
        const rgb = (s) => (s.match(/[\d.]+/g) ?? []).slice(0, 3).map(Number);
        const lum = ([r, g, b]) => {
          const f = (v) => ((v /= 255) <= 0.03928 ? v / 12.92 : ((v + 0.055) / 1.055) ** 2.4);
          return 0.2126 * f(r) + 0.7152 * f(g) + 0.0722 * f(b);
        };
        const ratio = (a, b) => (Math.max(lum(a), lum(b)) + 0.05) / (Math.min(lum(a), lum(b)) + 0.05);
        // the background an element is drawn on: its own or the nearest opaque one around it
        const bgOf = (e) => {
          for (; e; e = e.parentElement) {
            const b = getComputedStyle(e).backgroundColor;
            if (!/rgba\(.*, 0\)$/.test(b) && b !== 'transparent') return rgb(b);
          }
          return [255, 255, 255];
        };
        const pairs = {};
        for (const sel of ['body', '.tagline', '#res-title', '#res-sub', '.import-report li', '.caveat', '#metrics td', '#metrics th', '#metrics-worse', '#params td', '#summary dt', '.warnings li.serious', '.seg button.on', 'button.primary', '.step', '.plot .u-legend', '#top-scale']) {
          const e = document.querySelector(sel);
          if (e) pairs[sel] = ratio(rgb(getComputedStyle(e).color), bgOf(e));
        }
        const cv = document.getElementById('topview');
        const px = Array.from(cv.getContext('2d').getImageData(2, 2, 1, 1).data.slice(0, 3));
        return { bg: lum(bgOf(document.body)), ink: lum(rgb(getComputedStyle(document.body).color)), pairs, topBg: lum(px), refPx: globalThis.__imuSelfcal.refPixels() };
      });
      console.log(`dark theme contrasts: ${Object.entries(c.pairs).map(([k, v]) => `${k} ${v.toFixed(1)}`).join(', ')}`);
      assert.ok(c.bg < 0.05, `the body's background is dark: luminance ${c.bg}`);
      assert.ok(c.ink > 0.6, `the main text is light: luminance ${c.ink}`);
      assert.ok(Object.keys(c.pairs).length >= 15, Object.keys(c.pairs).join(', '));
      for (const [sel, r] of Object.entries(c.pairs)) assert.ok(r >= 4.5, `${sel}: contrast ${r.toFixed(2)} < 4.5`);
      // the top view is dark too, and its reference (white there) still shows
      assert.ok(c.topBg < 0.05, `top view background luminance ${c.topBg}`);
      // (the reference in view is the BROAD one the test before loads: without the BROAD files
      // beside the clone there is none to see)
      if (existsSync(BROAD_REF)) assert.ok(c.refPx > 100, `${c.refPx} reference pixels in the dark top view`);
      assert.match(await text('#legend'), /white from above/);
      // the keyboard focus ring on a selected toggle (light blue in the dark theme) contrasts with it
      await page.focus('[data-sensor="gyr"]');
      await page.keyboard.press('Shift+Tab');
      const fr = await page.evaluate(() => {
        const rgb = (s) => (s.match(/[\d.]+/g) ?? []).slice(0, 3).map(Number);
        const lum = ([r, g, b]) => {
          const f = (v) => ((v /= 255) <= 0.03928 ? v / 12.92 : ((v + 0.055) / 1.055) ** 2.4);
          return 0.2126 * f(r) + 0.7152 * f(g) + 0.0722 * f(b);
        };
        const a = document.activeElement;
        const c = getComputedStyle(a);
        const [o, bg] = [rgb(c.outlineColor), rgb(c.backgroundColor)];
        return { sensor: a.dataset.sensor, visible: a.matches(':focus-visible'), style: c.outlineStyle, ratio: (Math.max(lum(o), lum(bg)) + 0.05) / (Math.min(lum(o), lum(bg)) + 0.05) };
      });
      assert.equal(fr.sensor, 'acc');
      assert.ok(fr.visible && fr.style === 'solid', JSON.stringify(fr));
      assert.ok(fr.ratio >= 3, `the ring on the selected toggle: contrast ${fr.ratio.toFixed(2)} < 3`);
      await page.locator('#plot-signals').evaluate((e) => e.closest('.card').scrollIntoView());
      await shot('dark-seg-focus.png', { fullPage: false });
      await page.evaluate(() => document.activeElement.blur());
      await shot('dark-results.png');
    } finally {
      await page.emulateMedia({ colorScheme: 'light' });
    }
    await page.waitForTimeout(200);
    assert.ok((await page.evaluate(() => globalThis.__imuSelfcal.refPixels())) > 100, 'the light top view again');
  });

  it('the signal plots can be zoomed and panned by keyboard, both following', async () => {
    const sig = page.locator('#plot-signals');
    assert.equal(await sig.getAttribute('tabindex'), '0');
    assert.match(await sig.getAttribute('aria-label'), /arrows pan, \+ and − zoom/);
    await sig.focus();
    const x = () => page.evaluate(() => globalThis.__imuSelfcal.plotX());
    await page.keyboard.press('0'); // (an earlier test may have left it zoomed)
    const all = await x();
    await page.keyboard.press('+');
    const zoomed = await x();
    const span = (p) => p.max - p.min;
    assert.ok(span(zoomed.sig) < 0.85 * span(all.sig), `${JSON.stringify(all.sig)} → ${JSON.stringify(zoomed.sig)}`);
    assert.deepEqual([zoomed.wt.min, zoomed.wt.max], [zoomed.sig.min, zoomed.sig.max], 'the weight plot follows');
    await page.keyboard.press('ArrowRight');
    const panned = await x();
    assert.ok(panned.sig.min > zoomed.sig.min && Math.abs(span(panned.sig) - span(zoomed.sig)) < 1e-9 * span(all.sig));
    await page.keyboard.press('-');
    await page.keyboard.press('0');
    const back = await x();
    assert.ok(Math.abs(span(back.sig) - span(all.sig)) < 1e-9 * span(all.sig) + 1e-9, `${JSON.stringify(back.sig)}`);
  });

  it('the 3-D view can be operated by keyboard: it takes focus, + zooms, Shift + arrow orbits', async () => {
    const canvas = page.locator('#view3d canvas');
    assert.equal(await canvas.getAttribute('tabindex'), '0');
    assert.match(await canvas.getAttribute('aria-label'), /Shift and arrows orbit/);
    await canvas.focus();
    const before = await page.evaluate(() => globalThis.__imuSelfcal.camera());
    await page.keyboard.press('+');
    const zoomed = await page.evaluate(() => globalThis.__imuSelfcal.camera());
    assert.ok(zoomed.distance < before.distance * 0.9, `${JSON.stringify(before)} → ${JSON.stringify(zoomed)}`);
    await page.keyboard.press('Shift+ArrowLeft');
    const turned = await page.evaluate(() => globalThis.__imuSelfcal.camera());
    const deg = (Math.abs(turned.azimuth - zoomed.azimuth) * 180) / Math.PI;
    assert.ok(deg > 8 && deg < 12, `Shift + arrow turned ${deg.toFixed(2)}°: ${JSON.stringify(zoomed)} → ${JSON.stringify(turned)}`);
    // on a touch screen a vertical swipe scrolls the page (the view does not trap it)
    assert.equal(await canvas.evaluate((c) => getComputedStyle(c).touchAction), 'pan-y');
    assert.equal(await page.locator('#view3d').evaluate((c) => getComputedStyle(c).touchAction), 'pan-y');
    await page.keyboard.press('-');
    const back = await page.evaluate(() => globalThis.__imuSelfcal.camera());
    assert.ok(Math.abs(back.distance - before.distance) < 1e-6 * before.distance, `${JSON.stringify(before)} → ${JSON.stringify(back)}`);
  });

  it('says when the data do not fit the model (BROAD 05 with its gyro scaled by 1.5), and shows the importer correcting swapped gyro columns', { timeout: 150_000 }, async (t) => {
    if (!existsSync(BROAD_05)) {
      t.skip(`${BROAD_05} is absent`);
      return;
    }
    const lines = readFileSync(BROAD_05, 'utf8').split('\n');
    const edit = (f) => lines.map((l, i) => (i === 0 || l === '' ? l : f(l.split(',')).join(','))).join('\n');
    // the gyro's x and y columns swapped (a column-mapping mistake, which used to calibrate
    // without a word, 88.6°): beyond doubt for the importer's check, corrected and said so
    const swapped = edit((c) => { [c[4], c[5]] = [c[5], c[4]]; return c; });
    let before = await runs(page);
    await page.setInputFiles('#file-input', { name: 'swapped.imu.csv', mimeType: 'text/csv', buffer: Buffer.from(swapped) });
    assert.equal(await waitNewRun(page, before, ['results', 'error'], 60_000), 'results', await text('#error').catch(() => ''));
    const report = (await page.locator('.import-report li').allInnerTexts()).join(' | ');
    assert.match(report, /axes taken as \(y, x, z\).*The gyroscope was corrected accordingly/, report);
    // a gyro scale no consumer IMU has (× 1.5): nothing the importer can fix, the calibration
    // says the data do not fit
    const scaled = edit((c) => { for (const k of [4, 5, 6]) c[k] = String(Number(c[k]) * 1.5); return c; });
    before = await runs(page);
    await page.setInputFiles('#file-input', { name: 'scaled.imu.csv', mimeType: 'text/csv', buffer: Buffer.from(scaled) });
    assert.equal(await waitNewRun(page, before, ['results', 'error'], 60_000), 'results', await text('#error').catch(() => ''));
    const items = await page.locator('#res-warn-list li').allInnerTexts();
    const conflict = items.find((i) => /PRIOR_CONFLICT/.test(i));
    assert.match(conflict ?? '', /^The data do not fit the sensor model PRIOR_CONFLICT\n.*s_g.*Check the axes/s, items.join(' | '));
    assert.equal(items[0], conflict, 'it is the first, most serious warning');
  });

  it('fits a phone screen (390×844) without horizontal scrolling', async () => {
    await page.setViewportSize({ width: 390, height: 844 });
    await page.waitForTimeout(300); // resize observers redraw the views
    const w = await page.evaluate(() => document.documentElement.scrollWidth);
    assert.ok(w <= 391, `the page is ${w} px wide at 390 px`);
    await page.evaluate(() => window.scrollTo(0, 0));
    // no dropping on a phone: the zone says what it does; the sample and the formats are described
    assert.equal(await text('#drop-main'), 'Choose files');
    assert.match(await text('#src-sample'), /A simulated 70-s walk whose true sensor errors and path are known/);
    assert.equal(await page.locator('#formats').isVisible(), true);
    await page.click('#formats summary');
    assert.match(await text('#formats'), /Generic CSV .*Sensor Logger .*phyphox, JSON.*\*\.ref\.csv/s);
    await shot('phone-390x844-formats.png', { fullPage: false });
    await page.click('#formats summary');
    await shot('phone-390x844.png', { fullPage: false });
    await page.evaluate(() => document.getElementById('results').scrollIntoView());
    await shot('phone-390x844-results.png', { fullPage: false });
    await page.evaluate(() => document.getElementById('metrics-card').scrollIntoView());
    await shot('phone-390x844-tables.png', { fullPage: false });
    // a table wider than the phone says that it scrolls sideways (its caption), one that fits does not
    const wraps = await page.evaluate(() =>
      [...document.querySelectorAll('#results .table-wrap')].filter((w) => w.offsetParent).map((w) => ({
        table: w.querySelector('table').id,
        overflows: w.scrollWidth > w.clientWidth + 1,
        hint: getComputedStyle(w.previousElementSibling).display !== 'none' && w.previousElementSibling.textContent,
        // a tab stop named "… (scrolls sideways)" only where it does
        stop: w.hasAttribute('tabindex') && w.tabIndex === 0 && w.getAttribute('role') === 'region' && /scrolls sideways/.test(w.getAttribute('aria-label')),
        bare: !w.hasAttribute('tabindex') && !w.hasAttribute('aria-label'),
      })),
    );
    assert.ok(wraps.some((w) => w.table === 'params' && w.overflows), JSON.stringify(wraps));
    for (const w of wraps) assert.equal(w.hint, w.overflows ? 'scroll →' : false, JSON.stringify(w));
    for (const w of wraps) assert.ok(w.overflows ? w.stop : w.bare, JSON.stringify(w));
    await page.locator('#params').evaluate((t) => t.closest('.card').scrollIntoView());
    await shot('phone-390x844-params.png', { fullPage: false });
    await shot('phone-390x844-full.png');
    await page.setViewportSize({ width: 1280, height: 900 });
    assert.equal(await text('#drop-main'), 'Drop files here or choose');
    assert.equal(await page.locator('#formats').isVisible(), false, 'the formats are in the drop zone on a desktop');
  });

  it('lays out a fresh page on a phone: the toggles on one line, no empty gap in the recorder card', async () => {
    const p2 = await s.context.newPage();
    try {
      await p2.setViewportSize({ width: 390, height: 844 });
      await p2.goto(s.url);
      assert.equal(await waitState(p2, ['results', 'error'], 60_000), 'results');
      for (const attr of ['data-sensor', 'data-color']) {
        const bs = await p2.locator(`[${attr}]`).evaluateAll((l) => l.map((b) => ({ text: b.textContent, top: b.getBoundingClientRect().top, clipped: b.scrollWidth > b.clientWidth + 1 })));
        assert.equal(new Set(bs.map((b) => Math.round(b.top))).size, 1, `${attr}: the buttons on one line: ${JSON.stringify(bs)}`);
        assert.ok(bs.every((b) => !b.clipped), `${attr}: no label cut: ${JSON.stringify(bs)}`);
        const fit = await p2.locator(`[${attr}]`).first().evaluate((b) => {
          const seg = b.parentElement;
          const card = seg.closest('.card').getBoundingClientRect();
          return { overflow: seg.scrollWidth - seg.clientWidth, right: seg.getBoundingClientRect().right, cardRight: card.right };
        });
        assert.ok(fit.overflow <= 1 && fit.right <= fit.cardRight, `${attr}: the group fits in its card: ${JSON.stringify(fit)}`);
      }
      // under the recorder's button: the card's padding only (its empty count and message lines take no room)
      const gap = await p2.evaluate(() => document.getElementById('src-record').getBoundingClientRect().bottom - document.querySelector('#src-record .rec-row').getBoundingClientRect().bottom);
      assert.ok(gap <= 16, `${gap} px under the recorder's button`);
      await p2.screenshot({ path: join(ARTIFACTS, 'phone-fresh-sources.png') });
      await p2.evaluate(() => document.getElementById('plot-signals').closest('.card').scrollIntoView());
      await p2.screenshot({ path: join(ARTIFACTS, 'phone-fresh-signals.png') });
    } finally {
      await p2.close();
    }
  });

  it('works offline once loaded (service worker), sample included', async () => {
    await page.waitForFunction(() => !document.getElementById('offline').hidden, null, { timeout: 20_000 });
    await s.context.setOffline(true);
    try {
      await page.reload();
      const st = await waitState(page, ['results', 'error'], 60_000);
      assert.equal(st, 'results', `offline: ${await text('#error').catch(() => '')}`);
      assert.equal(await page.locator('#params tr.param').count(), 42);
    } finally {
      await s.context.setOffline(false);
    }
  });

  it('made no request to another origin and logged no console error during the whole session', () => {
    console.log(`requests: ${s.requests.length} in total, ${s.foreign.length} to other origins`);
    assert.deepEqual(s.foreign, []);
    assert.ok(s.requests.length > 10);
    assert.deepEqual(s.consoleErrors, []);
  });
});
