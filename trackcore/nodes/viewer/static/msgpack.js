// MessagePack decoding (the subset the bus uses: no extension types).
// Maps become plain objects, bin becomes a Uint8Array view into the message.

const utf8 = new TextDecoder("utf-8", { fatal: true });

class Reader {
  constructor(bytes) {
    this.bytes = bytes;
    this.view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
    this.at = 0;
  }

  take(count) {
    const start = this.at;
    this.at += count;
    if (this.at > this.bytes.length) throw new RangeError("msgpack: truncated");
    return start;
  }

  uint(size) {
    const at = this.take(size);
    const v = this.view;
    if (size === 1) return v.getUint8(at);
    if (size === 2) return v.getUint16(at);
    if (size === 4) return v.getUint32(at);
    return v.getUint32(at) * 2 ** 32 + v.getUint32(at + 4);
  }

  int(size) {
    const at = this.take(size);
    const v = this.view;
    if (size === 1) return v.getInt8(at);
    if (size === 2) return v.getInt16(at);
    if (size === 4) return v.getInt32(at);
    return v.getInt32(at) * 2 ** 32 + v.getUint32(at + 4);
  }

  str(length) {
    const at = this.take(length);
    return utf8.decode(this.bytes.subarray(at, at + length));
  }

  bin(length) {
    const at = this.take(length);
    return this.bytes.subarray(at, at + length);
  }

  array(length) {
    const out = new Array(length);
    for (let i = 0; i < length; i++) out[i] = this.value();
    return out;
  }

  map(length) {
    const out = {};
    for (let i = 0; i < length; i++) {
      const key = this.value();
      Object.defineProperty(out, String(key), { value: this.value(), enumerable: true, writable: true });
    }
    return out;
  }

  value() {
    const b = this.uint(1);
    if (b < 0x80) return b;
    if (b < 0x90) return this.map(b & 0x0f);
    if (b < 0xa0) return this.array(b & 0x0f);
    if (b < 0xc0) return this.str(b & 0x1f);
    if (b >= 0xe0) return b - 0x100;
    switch (b) {
      case 0xc0: return null;
      case 0xc2: return false;
      case 0xc3: return true;
      case 0xc4: return this.bin(this.uint(1));
      case 0xc5: return this.bin(this.uint(2));
      case 0xc6: return this.bin(this.uint(4));
      case 0xca: return this.view.getFloat32(this.take(4));
      case 0xcb: return this.view.getFloat64(this.take(8));
      case 0xcc: return this.uint(1);
      case 0xcd: return this.uint(2);
      case 0xce: return this.uint(4);
      case 0xcf: return this.uint(8);
      case 0xd0: return this.int(1);
      case 0xd1: return this.int(2);
      case 0xd2: return this.int(4);
      case 0xd3: return this.int(8);
      case 0xd9: return this.str(this.uint(1));
      case 0xda: return this.str(this.uint(2));
      case 0xdb: return this.str(this.uint(4));
      case 0xdc: return this.array(this.uint(2));
      case 0xdd: return this.array(this.uint(4));
      case 0xde: return this.map(this.uint(2));
      case 0xdf: return this.map(this.uint(4));
      default: throw new TypeError(`msgpack: unsupported type byte 0x${b.toString(16)}`);
    }
  }
}

/** The value encoded in `bytes` (a Uint8Array). */
export function decode(bytes) {
  return new Reader(bytes).value();
}
