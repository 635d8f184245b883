// The library's error objects: an Error with a stable string `code` (and, where known, file,
// line, column, sample). Shared by the façade and the worker client.

export function codedError(code, message, extra) {
  const e = new Error(message);
  e.name = 'ImuSelfcalError';
  e.code = code;
  if (extra) Object.assign(e, extra);
  return e;
}

/**
 * What a value is, for messages about an argument of the wrong kind: "the number 5", "a string
 * ('abc')", "null", "an array of 3", "a Uint8Array", "an object {a, b}".
 */
export function kindOf(v) {
  if (v === null) return 'null';
  if (v === undefined) return 'undefined';
  switch (typeof v) {
    case 'number':
    case 'bigint':
      return `the number ${String(v)}`;
    case 'boolean':
      return String(v);
    case 'string':
      return `a string ('${v.length > 24 ? `${v.slice(0, 24)}…` : v}')`;
    case 'function':
      return 'a function';
    case 'symbol':
      return 'a symbol';
    default:
      break;
  }
  if (Array.isArray(v)) return `an array of ${v.length}`;
  const ctor = Object.getPrototypeOf(v)?.constructor?.name;
  if (ctor && ctor !== 'Object') return `${/^[AEIO]/.test(ctor) ? 'an' : 'a'} ${ctor}`; // a Uint8Array, an ArrayBuffer
  const keys = Object.keys(v);
  return keys.length ? `an object {${keys.slice(0, 6).join(', ')}${keys.length > 6 ? ', …' : ''}}` : 'an empty object';
}
