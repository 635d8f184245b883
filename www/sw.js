// Service worker: keeps a copy of the page's own files so that it works offline once loaded.
// Network first (a rebuilt page is never served stale while online), the cache when offline.
// gen/manifest.json (written by scripts/build-www.mjs) lists the files and a content hash.

const PREFIX = 'imu-selfcal-';

self.addEventListener('install', (ev) => {
  ev.waitUntil(
    (async () => {
      const m = await (await fetch('gen/manifest.json', { cache: 'no-cache' })).json();
      const cache = await caches.open(PREFIX + m.version);
      await cache.addAll(m.files);
      await self.skipWaiting();
    })(),
  );
});

self.addEventListener('activate', (ev) => {
  ev.waitUntil(
    (async () => {
      // Keep only the newest copy (caches.keys() is in creation order).
      const mine = (await caches.keys()).filter((k) => k.startsWith(PREFIX));
      await Promise.all(mine.slice(0, -1).map((k) => caches.delete(k)));
      await self.clients.claim();
    })(),
  );
});

self.addEventListener('fetch', (ev) => {
  const req = ev.request;
  if (req.method !== 'GET' || new URL(req.url).origin !== self.location.origin) return;
  ev.respondWith(
    (async () => {
      try {
        return await fetch(req);
      } catch (e) {
        const hit = await caches.match(req, { ignoreSearch: true });
        if (hit) return hit;
        throw e;
      }
    })(),
  );
});
