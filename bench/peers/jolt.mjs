// The stiff cloth of bench/stiff_cloth.toml in Jolt Physics (the jolt-physics npm package,
// its WebAssembly build), run by bench/peers/jolt.py:
//
//     node bench/peers/jolt.mjs SPEC.json
//
// SPEC.json (written by jolt.py) names the loader (the single- or multithreaded build), the
// cloth as binary files jolt.py wrote from the toml (f32 positions, f32 inverse masses, i32
// edge ends, f32 compliances, i32 triangles), the settings and where to write the final
// positions (f32, n*n*3). It prints one JSON object on stdout: the timing and what was built.
//
// The cloth is one soft body (SoftBodySharedSettings): one vertex per particle (inverse mass 0
// at the pins) and either the toml's edges with their compliances ("edges") or the triangles
// of the grid and Jolt's own CreateConstraints ("CreateConstraints": Jolt picks the edges,
// shear and distance-bend constraints from the faces). Jolt's soft-body solver is XPBD with
// substeps: SoftBodyCreationSettings.mNumIterations substeps per physics step, each one
// integrating then applying every constraint once. No collisions (no other body, vertex
// radius 0), no damping, no sleeping. With spec.tethers: long-range attachments (LRA) from
// every free vertex to its nearest pin, at most its initial distance away.

import { readFileSync, writeFileSync } from "node:fs";
import { pathToFileURL } from "node:url";

const spec = JSON.parse(readFileSync(process.argv[2], "utf8"));

function out(obj) {
  process.stdout.write(JSON.stringify(obj) + "\n");
}

function f32(path) {
  const b = readFileSync(path);
  return new Float32Array(b.buffer, b.byteOffset, b.byteLength / 4);
}

function i32(path) {
  const b = readFileSync(path);
  return new Int32Array(b.buffer, b.byteOffset, b.byteLength / 4);
}

async function main() {
  const mod = await import(pathToFileURL(spec.loader).href);
  const Jolt = await mod.default();
  const n = spec.n;
  const count = n * n;
  const x0 = f32(spec.positions);
  const w = f32(spec.inverse_masses);
  const ends = i32(spec.edges);
  const comp = f32(spec.compliances);
  const faces = i32(spec.faces);

  const LAYER_NON_MOVING = 0;
  const LAYER_MOVING = 1;

  function world() {
    const settings = new Jolt.JoltSettings();
    if (spec.threads > 1) settings.mMaxWorkerThreads = spec.threads - 1; // the caller works too
    const objectFilter = new Jolt.ObjectLayerPairFilterTable(2);
    objectFilter.EnableCollision(LAYER_NON_MOVING, LAYER_MOVING);
    objectFilter.EnableCollision(LAYER_MOVING, LAYER_MOVING);
    const bp = new Jolt.BroadPhaseLayerInterfaceTable(2, 2);
    bp.MapObjectToBroadPhaseLayer(LAYER_NON_MOVING, new Jolt.BroadPhaseLayer(0));
    bp.MapObjectToBroadPhaseLayer(LAYER_MOVING, new Jolt.BroadPhaseLayer(1));
    settings.mObjectLayerPairFilter = objectFilter;
    settings.mBroadPhaseLayerInterface = bp;
    settings.mObjectVsBroadPhaseLayerFilter = new Jolt.ObjectVsBroadPhaseLayerFilterTable(
      settings.mBroadPhaseLayerInterface, 2, settings.mObjectLayerPairFilter, 2);
    const jolt = new Jolt.JoltInterface(settings);
    Jolt.destroy(settings);
    const system = jolt.GetPhysicsSystem();
    system.SetGravity(new Jolt.Vec3(spec.gravity[0], spec.gravity[1], spec.gravity[2]));

    const shared = new Jolt.SoftBodySharedSettings();
    const v = new Jolt.SoftBodySharedSettingsVertex();
    const pos = new Jolt.Float3(0, 0, 0);
    for (let p = 0; p < count; p++) {
      pos.x = x0[3 * p];
      pos.y = x0[3 * p + 1];
      pos.z = x0[3 * p + 2];
      v.mPosition = pos; // copied into the vertex
      v.mInvMass = w[p];
      shared.mVertices.push_back(v); // copied into the array
    }
    Jolt.destroy(pos);
    Jolt.destroy(v);
    let built;
    if (spec.constraints === "CreateConstraints") {
      for (let f = 0; f < faces.length; f += 3) {
        const face = new Jolt.SoftBodySharedSettingsFace(faces[f], faces[f + 1], faces[f + 2], 0);
        shared.AddFace(face);
        Jolt.destroy(face);
      }
      const attr = new Jolt.SoftBodySharedSettingsVertexAttributes();
      attr.mCompliance = spec.create.compliance;
      attr.mShearCompliance = spec.create.shear_compliance;
      attr.mBendCompliance = spec.create.bend_compliance;
      attr.mLRAType = Jolt.SoftBodySharedSettings_ELRAType_None;
      shared.CreateConstraints(attr, 1, Jolt.SoftBodySharedSettings_EBendType_Distance, 1.0e-3);
      Jolt.destroy(attr);
      built = "CreateConstraints (faces, EBendType_Distance)";
    } else {
      for (let e = 0; e < comp.length; e++) {
        const edge = new Jolt.SoftBodySharedSettingsEdge(ends[2 * e], ends[2 * e + 1], comp[e]);
        shared.mEdgeConstraints.push_back(edge);
        Jolt.destroy(edge);
      }
      shared.CalculateEdgeLengths();
      built = "mEdgeConstraints from the toml";
    }
    if (spec.tethers) {
      // long-range attachments (Jolt's tethers): |x_free - x_pin| <= its initial distance
      const pairs = i32(spec.tethers.pairs);
      const dist = f32(spec.tethers.distances);
      for (let t = 0; t < dist.length; t++) {
        const lra = new Jolt.SoftBodySharedSettingsLRA(pairs[2 * t], pairs[2 * t + 1], dist[t]);
        shared.mLRAConstraints.push_back(lra);
        Jolt.destroy(lra);
      }
      built += ` + ${shared.mLRAConstraints.size()} LRA tethers`;
    }
    // what Jolt holds: edge constraints by compliance, dihedral bends, LRA
    const byCompliance = {};
    const edges = shared.mEdgeConstraints;
    for (let e = 0; e < edges.size(); e++) {
      const c = edges.at(e).mCompliance;
      byCompliance[c] = (byCompliance[c] || 0) + 1;
    }
    const dihedral = shared.mDihedralBendConstraints.size();
    shared.Optimize(); // Jolt's parallel constraint groups
    const body = new Jolt.SoftBodyCreationSettings(shared, new Jolt.RVec3(0, 0, 0),
      Jolt.Quat.prototype.sIdentity(), LAYER_MOVING);
    body.mNumIterations = spec.substeps;
    body.mLinearDamping = 0.0;
    body.mGravityFactor = 1.0;
    body.mVertexRadius = 0.0;
    body.mAllowSleeping = false;
    body.mPressure = 0.0;
    body.mUpdatePosition = false;
    const bi = system.GetBodyInterface();
    const b = bi.CreateSoftBody(body);
    bi.AddBody(b.GetID(), Jolt.EActivation_Activate);
    Jolt.destroy(body);
    return { jolt, system, body: b, built, byCompliance, dihedral, edgeCount: edges.size() };
  }

  const dt = 1.0 / spec.fps;
  const frame = (W) => W.jolt.Step(dt, spec.collision_steps);

  // warm-up on a separate world (compiles the WebAssembly hot paths, first-touch memory)
  let warm = world();
  const paces = [];
  let skip = null;
  for (let f = 0; f < spec.warmup_frames; f++) {
    const t0 = performance.now();
    frame(warm);
    const s = (performance.now() - t0) / 1e3;
    paces.push(s);
    if (s * spec.frames > 2 * spec.budget_s) break; // far over: no need to warm up longer
  }
  const pace = paces.length ? Math.min(...paces) : 0;
  if (pace * spec.frames > spec.budget_s) skip = pace;
  Jolt.destroy(warm.jolt);
  warm = null;

  const info = { jolt_version: spec.version, pace_s: pace };
  if (skip !== null) {
    out({ ...info, skipped: true });
    return;
  }
  const W = world();
  const t0 = performance.now();
  for (let f = 0; f < spec.frames; f++) frame(W);
  const seconds = (performance.now() - t0) / 1e3;

  const mp = Jolt.castObject(W.body.GetMotionProperties(), Jolt.SoftBodyMotionProperties);
  const verts = mp.GetVertices();
  const com = W.body.GetCenterOfMassPosition();
  const cx = com.GetX(), cy = com.GetY(), cz = com.GetZ();
  const xf = new Float32Array(3 * count);
  for (let p = 0; p < count; p++) {
    const q = verts.at(p).mPosition;
    xf[3 * p] = q.GetX() + cx;
    xf[3 * p + 1] = q.GetY() + cy;
    xf[3 * p + 2] = q.GetZ() + cz;
  }
  writeFileSync(spec.out, Buffer.from(xf.buffer));
  out({
    ...info, seconds, frames: spec.frames, vertices: verts.size(), edge_constraints: W.edgeCount,
    by_compliance: W.byCompliance, dihedral: W.dihedral, built: W.built,
    iterations_per_step: mp.GetNumIterations(),
  });
}

main().then(
  () => process.exit(0), // the multithreaded build's workers would keep Node alive
  (e) => {
    out({ error: `${e && e.name ? e.name + ": " : ""}${e && e.message ? e.message : e}` });
    process.exit(1);
  },
);
