// Bus frames as the relay forwards them: topic (UTF-8), NUL, one msgpack map (docs/wire-format.md).

import { decode } from "./msgpack.js";

const utf8 = new TextDecoder();

/** {topic, kind, name, fields} of one frame (an ArrayBuffer). */
export function parse(buffer) {
  const bytes = new Uint8Array(buffer);
  const end = bytes.indexOf(0);
  if (end <= 0) throw new Error("bus frame without a topic");
  const topic = utf8.decode(bytes.subarray(0, end));
  const slash = topic.indexOf("/");
  return { topic, kind: topic.slice(0, slash), name: topic.slice(slash + 1), fields: decode(bytes.subarray(end + 1)) };
}

/** A bin field of little-endian float64 as a Float64Array (copied, so aligned). */
export function float64s(bin) {
  return new Float64Array(bin.slice().buffer);
}

/** A bin field of little-endian float32 as a Float32Array (copied). */
export function float32s(bin) {
  return new Float32Array(bin.slice().buffer);
}

/** A bin field of little-endian uint32 as a Uint32Array (copied). */
export function uint32s(bin) {
  return new Uint32Array(bin.slice().buffer);
}
