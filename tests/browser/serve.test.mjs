// The localhost static server of the web page (scripts/serve.mjs): types, policy headers, and
// that nothing outside the served folder can be read. No browser needed.

import { describe, it, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { mkdtempSync, writeFileSync, mkdirSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { request } from 'node:http';
import { startServer, CSP } from '../../scripts/serve.mjs';

// Raw GET (fetch would normalise `..` away before sending).
function get(url, path, method = 'GET') {
  const u = new URL(url);
  return new Promise((ok, fail) => {
    const r = request({ host: u.hostname, port: u.port, path, method }, (res) => {
      let body = '';
      res.setEncoding('utf8');
      res.on('data', (c) => (body += c));
      res.on('end', () => ok({ status: res.statusCode, headers: res.headers, body }));
    });
    r.on('error', fail);
    r.end();
  });
}

describe('scripts/serve.mjs', () => {
  let dir;
  let srv;
  before(async () => {
    dir = mkdtempSync(join(tmpdir(), 'imu-serve-'));
    mkdirSync(join(dir, 'www/sub'), { recursive: true });
    writeFileSync(join(dir, 'www/index.html'), '<!doctype html><title>x</title>');
    writeFileSync(join(dir, 'www/sub/a.wasm'), Buffer.from([0, 97, 115, 109]));
    writeFileSync(join(dir, 'www/app.js'), 'export {};');
    writeFileSync(join(dir, 'secret.txt'), 'outside the root');
    srv = await startServer({ root: join(dir, 'www'), port: 0 });
  });
  after(async () => {
    await srv?.close();
    rmSync(dir, { recursive: true, force: true });
  });

  it('serves index.html for / with the policy headers', async () => {
    const r = await get(srv.url, '/');
    assert.equal(r.status, 200);
    assert.match(r.headers['content-type'], /^text\/html/);
    assert.equal(r.headers['content-security-policy'], CSP);
    assert.match(CSP, /connect-src 'self'/);
    assert.match(CSP, /script-src 'self' 'wasm-unsafe-eval'/);
    assert.doesNotMatch(CSP, /unsafe-inline/);
    assert.equal(r.headers['cross-origin-embedder-policy'], 'require-corp');
    assert.equal(r.headers['cross-origin-opener-policy'], 'same-origin');
  });

  it('gives wasm and modules their types (compileStreaming and module scripts need them)', async () => {
    assert.equal((await get(srv.url, '/sub/a.wasm')).headers['content-type'], 'application/wasm');
    assert.match((await get(srv.url, '/app.js')).headers['content-type'], /^text\/javascript/);
  });

  it('never serves a file outside its root', async () => {
    for (const p of ['/../secret.txt', '/%2e%2e/secret.txt', '/sub/..%2f..%2fsecret.txt', '/..%5csecret.txt']) {
      const r = await get(srv.url, p);
      assert.ok([403, 404].includes(r.status), `${p} → ${r.status}`);
      assert.doesNotMatch(r.body, /outside the root/);
    }
  });

  it('answers 404 for a missing file and 405 for a write', async () => {
    assert.equal((await get(srv.url, '/nope.js')).status, 404);
    assert.equal((await get(srv.url, '/', 'POST')).status, 405);
  });
});
