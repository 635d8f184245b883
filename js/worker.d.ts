// The worker entry (js/worker.js) has no exports: it is started by calibrateInWorker.
export {};
