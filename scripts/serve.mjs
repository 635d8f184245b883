#!/usr/bin/env node
// A tiny dependency-free static file server for the web page (www/), for localhost only.
//
//   node scripts/serve.mjs [--port N] [--host H] [--root DIR]
//
// It serves GET/HEAD of files under the root, with the page's Content-Security-Policy as a
// header too (so that the worker, which has no <meta>, gets it), and COOP/COEP so that the page
// is cross-origin isolated (SharedArrayBuffer → cooperative cancellation of the calibration).
// It is not a production server: no caching logic, no ranges, no compression.

import { createServer } from 'node:http';
import { createReadStream, statSync } from 'node:fs';
import { resolve, join, extname, sep } from 'node:path';
import { fileURLToPath } from 'node:url';

/** The policy of the page: everything from this origin; wasm compilation allowed; no inline script. */
export const CSP = [
  "default-src 'self'",
  "script-src 'self' 'wasm-unsafe-eval'",
  "worker-src 'self'",
  "connect-src 'self'",
  "img-src 'self' data: blob:",
  "style-src 'self'",
  "font-src 'self'",
  "object-src 'none'",
  "base-uri 'none'",
  "form-action 'none'",
  "frame-ancestors 'none'",
].join('; ');

const TYPES = {
  '.html': 'text/html; charset=utf-8',
  '.js': 'text/javascript; charset=utf-8',
  '.mjs': 'text/javascript; charset=utf-8',
  '.css': 'text/css; charset=utf-8',
  '.json': 'application/json; charset=utf-8',
  '.webmanifest': 'application/manifest+json; charset=utf-8',
  '.wasm': 'application/wasm',
  '.svg': 'image/svg+xml',
  '.png': 'image/png',
  '.ico': 'image/x-icon',
  '.csv': 'text/csv; charset=utf-8',
  '.txt': 'text/plain; charset=utf-8',
  '.map': 'application/json; charset=utf-8',
};

/**
 * Start serving `root`. Resolves to `{server, url, close()}` once listening. `port` 0 picks a
 * free port. `quiet` silences the request log.
 */
export function startServer({ root, port = 8080, host = '127.0.0.1', quiet = true } = {}) {
  const base = resolve(root ?? fileURLToPath(new URL('../www/', import.meta.url)));
  const server = createServer((req, res) => {
    const headers = {
      'Content-Security-Policy': CSP,
      'Cross-Origin-Opener-Policy': 'same-origin',
      'Cross-Origin-Embedder-Policy': 'require-corp',
      'Cross-Origin-Resource-Policy': 'same-origin',
      'X-Content-Type-Options': 'nosniff',
      'Referrer-Policy': 'no-referrer',
      'Cache-Control': 'no-cache',
    };
    const done = (status, body, type = 'text/plain; charset=utf-8') => {
      res.writeHead(status, { ...headers, 'Content-Type': type });
      res.end(req.method === 'HEAD' ? undefined : body);
      if (!quiet) console.log(`${status} ${req.method} ${req.url}`);
    };
    if (req.method !== 'GET' && req.method !== 'HEAD') return done(405, 'method not allowed\n');
    let pathname;
    try {
      pathname = decodeURIComponent(new URL(req.url, 'http://localhost').pathname);
    } catch {
      return done(400, 'bad request\n');
    }
    if (pathname.includes('\0')) return done(400, 'bad request\n');
    let file = resolve(join(base, pathname));
    // Never leave the root (../ or an encoded equivalent).
    if (file !== base && !file.startsWith(base + sep)) return done(403, 'forbidden\n');
    let st;
    try {
      st = statSync(file);
      if (st.isDirectory()) {
        file = join(file, 'index.html');
        st = statSync(file);
      }
    } catch {
      return done(404, `not found: ${pathname}\n`);
    }
    if (!st.isFile()) return done(404, `not found: ${pathname}\n`);
    res.writeHead(200, {
      ...headers,
      'Content-Type': TYPES[extname(file).toLowerCase()] ?? 'application/octet-stream',
      'Content-Length': st.size,
    });
    if (!quiet) console.log(`200 ${req.method} ${req.url}`);
    if (req.method === 'HEAD') return res.end();
    createReadStream(file).on('error', () => res.destroy()).pipe(res);
  });
  return new Promise((ok, fail) => {
    server.once('error', fail);
    server.listen(port, host, () => {
      const a = server.address();
      const h = a.family === 'IPv6' ? `[${a.address}]` : a.address;
      ok({ server, url: `http://${h}:${a.port}/`, close: () => new Promise((r) => server.close(() => r())) });
    });
  });
}

if (process.argv[1] && resolve(process.argv[1]) === fileURLToPath(import.meta.url)) {
  const args = process.argv.slice(2);
  const opt = (name, dflt) => {
    const i = args.indexOf(`--${name}`);
    return i >= 0 && i + 1 < args.length ? args[i + 1] : dflt;
  };
  const explicit = args.includes('--port') || process.env.PORT !== undefined;
  const port = Number(opt('port', process.env.PORT ?? 8080));
  if (!Number.isInteger(port) || port < 0 || port > 65535) {
    console.error(`serve: bad --port ${opt('port')}`);
    process.exit(2);
  }
  const serve = (p) => startServer({ root: opt('root'), port: p, host: opt('host', '127.0.0.1'), quiet: !args.includes('--verbose') });
  // The default port may be taken: then any free one (a port asked for is not replaced).
  serve(port)
    .catch((e) => (e.code === 'EADDRINUSE' && !explicit ? serve(0) : Promise.reject(e)))
    .then(({ url }) => console.log(`imu-selfcal web page: ${url}  (Ctrl-C to stop; everything runs in your browser)`))
    .catch((e) => {
      console.error(`serve: ${e.code === 'EADDRINUSE' ? `port ${port} is in use (try --port 0)` : e.message}`);
      process.exit(1);
    });
}
