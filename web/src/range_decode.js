// The adaptive binary range decoder and integer models of server/protocol/range_coder.h, and
// the named-cells code of server/protocol/lattice_cells.h, bit for bit: what the lattice
// polygon and point decoders share.

export const LABEL_COUNT = 7;
export const MAX_LATTICE = 2 ** 31;

export const array = (n, make) => Array.from({ length: n }, make);

// Probabilities of a 0 bit in 1/2048 and saturating counts of `size` models.
export function models(size) {
  return { p: new Uint16Array(size).fill(1024), n: new Uint8Array(size) };
}

export class RangeDecoder {
  constructor(bytes) {
    this.bytes = bytes;
    this.next = 0;
    this.range = 0xffffffff;
    this.code = 0;
    this.overrun = false;
    for (let i = 0; i < 5; ++i) this.code = (this.code * 256 + this.byte()) >>> 0;
  }

  byte() {
    if (this.next < this.bytes.length) return this.bytes[this.next++];
    this.overrun = true;
    return 0;
  }

  bit(m, i) {
    const p = m.p[i];
    const bound = (this.range >>> 11) * p;
    let bit;
    if (this.code < bound) {
      this.range = bound;
      bit = 0;
    } else {
      this.code -= bound;
      this.range -= bound;
      bit = 1;
    }
    const shift = Math.min(5, 32 - Math.clz32(m.n[i] + 1));
    m.p[i] = bit === 0 ? p + ((2048 - p) >> shift) : p - (p >> shift);
    if (m.n[i] < 15) m.n[i] += 1;
    while (this.range < 0x1000000) {
      this.range = this.range * 256;
      this.code = (this.code * 256 + this.byte()) >>> 0;
    }
    return bit;
  }
}

// Adaptive Exp-Golomb (range_coder.h UnsignedModel); null past 32 bits.
export class UnsignedModel {
  constructor() {
    this.length = models(33);
    this.mantissa = models(33 * 32);
  }

  decode(rc) {
    let length = 0;
    while (length < 32 && rc.bit(this.length, length) === 1) ++length;
    let shifted = 1;
    for (let i = length - 1; i >= 0; --i) shifted = shifted * 2 + rc.bit(this.mantissa, length * 32 + i);
    return shifted - 1 > 0xffffffff ? null : shifted - 1;
  }
}

export class SignedModel {
  constructor() {
    this.flags = models(2); // 0: non-zero, 1: negative
    this.magnitude = new UnsignedModel();
  }

  decode(rc) {
    if (rc.bit(this.flags, 0) === 0) return 0;
    const negative = rc.bit(this.flags, 1) === 1;
    const magnitude = this.magnitude.decode(rc);
    if (magnitude === null) return null;
    return negative ? -(magnitude + 1) : magnitude + 1;
  }
}

export class SymbolModel {
  constructor(bits) {
    this.bits = bits;
    this.tree = models(1 << bits);
  }

  decode(rc) {
    let node = 1;
    for (let i = 0; i < this.bits; ++i) node = 2 * node + rc.bit(this.tree, node);
    return node - (1 << this.bits);
  }
}

// One 0/1 per cell of an n^3 block, in cell-mask order.
export function decodeNamedCells(rc, n) {
  const m = models(8);
  const total = n * n * n;
  const named = new Uint8Array(total);
  for (let i = 0; i < total; ++i) {
    const x = i % n;
    const y = Math.floor(i / n) % n;
    const z = Math.floor(i / (n * n));
    const context = (x > 0 && named[i - 1]) | ((y > 0 && named[i - n]) << 1) | ((z > 0 && named[i - n * n]) << 2);
    named[i] = rc.bit(m, context);
  }
  return named;
}

// The key [x, y, z] of cell i (in cell-mask order) of an n^3 block.
export function cellAtMaskIndex(block, n, i) {
  return [block.x * n + (i % n), block.y * n + (Math.floor(i / n) % n), block.z * n + Math.floor(i / (n * n))];
}
