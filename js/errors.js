// The library's error objects: an Error with a stable string `code` (and, where known, file,
// line, column, sample). Shared by the façade and the worker client.

export function codedError(code, message, extra) {
  const e = new Error(message);
  e.name = 'ImuSelfcalError';
  e.code = code;
  if (extra) Object.assign(e, extra);
  return e;
}
