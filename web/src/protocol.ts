// The binary messages of sprung serve (docs/serve.md): a 40-byte little-endian header,
// then the body of a state frame (kind 1) or a topology message (kind 2).

export const MAGIC = 0x46525053;
export const KIND_FRAME = 1;
export const KIND_TOPOLOGY = 2;
export const FLAGS = { paused: 1, unstable: 2, wind: 4, dragging: 8, f64: 16 };

export interface Header {
  kind: number;
  frame: number;
  flags: number;
  t: number;
  n: number;
  a: number;
  b: number;
  c: number;
}

export interface Frame {
  header: Header;
  positions: Float32Array;
  energies: Float32Array;
  colliderOffsets: Float32Array;
}

export interface Topology {
  n: number;
  springs: Uint32Array;
  restLengths: Float32Array;
  triangles: Uint32Array;
  radii: Float32Array;
  pinned: Uint8Array;
}

export function readHeader(buf: ArrayBuffer): Header | null {
  if (buf.byteLength < 40) return null;
  const v = new DataView(buf);
  if (v.getUint32(0, true) !== MAGIC || v.getUint16(4, true) !== 1) return null;
  return {
    kind: v.getUint16(6, true),
    frame: v.getUint32(8, true),
    flags: v.getUint32(12, true),
    t: v.getFloat64(16, true),
    n: v.getUint32(24, true),
    a: v.getUint32(28, true),
    b: v.getUint32(32, true),
    c: v.getUint32(36, true),
  };
}

export function readFrame(buf: ArrayBuffer, h: Header): Frame {
  let o = 40;
  const positions = new Float32Array(buf, o, 3 * h.n);
  o += 12 * h.n;
  const energies = new Float32Array(buf, o, h.a);
  o += 4 * h.a;
  const colliderOffsets = new Float32Array(buf, o, 3 * h.b);
  return { header: h, positions, energies, colliderOffsets };
}

export function readTopology(buf: ArrayBuffer, h: Header): Topology {
  let o = 40;
  const springs = new Uint32Array(buf, o, 2 * h.a);
  o += 8 * h.a;
  const restLengths = new Float32Array(buf, o, h.a);
  o += 4 * h.a;
  const triangles = new Uint32Array(buf, o, 3 * h.b);
  o += 12 * h.b;
  const radii = new Float32Array(buf, o, h.n);
  o += 4 * h.n;
  const pinned = new Uint8Array(buf, o, h.n);
  return { n: h.n, springs, restLengths, triangles, radii, pinned };
}

export interface ColliderInfo {
  type: "plane" | "sphere" | "box" | "capsule";
  name: string;
  point?: number[];
  normal?: number[];
  center?: number[];
  radius?: number;
  half_extents?: number[];
  rotation?: number[][];
  a?: number[];
  b?: number[];
}

export interface SceneInfo {
  type: "scene";
  name: string;
  file: string;
  scenes: string[];
  integrators: string[];
  settings: { integrator: string; dt: number; precision: string; wind: boolean };
  particles: number;
  springs: number;
  energy_terms: string[];
  colliders: ColliderInfo[];
  moving_colliders: number[];
  steps_per_frame: number;
  frame_rate: number;
}
