// `imu-selfcal/wasm` is the package's WebAssembly module, pkg/imu_selfcal_bg.wasm. Imported
// through a bundler's file loader (esbuild `--loader:.wasm=file`, webpack `asset/resource`,
// Vite `?url`), its default export is the URL of the emitted file, relative to the bundle:
//
//   import wasmUrl from 'imu-selfcal/wasm';
//   await init(new URL(wasmUrl, import.meta.url));
//
// (Node cannot import a .wasm file as such a URL: there, read the file and pass its bytes, or
// call `init()` without arguments.)

/** The URL (or path) of the emitted `imu_selfcal_bg.wasm`, as the bundler's file loader gives it. */
declare const wasmUrl: string;
export default wasmUrl;
