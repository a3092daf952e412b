// The 3D view: surfaces from the model's triangles (shaded), springs as lines coloured by
// strain, particles as instanced spheres of their radius, colliders, an orbit camera.

import * as THREE from "three";
import { OrbitControls } from "three/addons/controls/OrbitControls.js";
import type { ColliderInfo, Topology } from "./protocol";

const CLOTH = new THREE.Color("#3f8efc");
const PIN = new THREE.Color("#ffb000");

export class View {
  readonly renderer: THREE.WebGLRenderer;
  readonly scene = new THREE.Scene();
  readonly camera = new THREE.PerspectiveCamera(45, 1, 0.01, 1e6);
  readonly controls: OrbitControls;
  private surface: THREE.Mesh | null = null;
  private springs: THREE.LineSegments | null = null;
  private particles: THREE.InstancedMesh | null = null;
  private colliders: THREE.Object3D[] = [];
  private colliderBase: THREE.Vector3[] = [];
  private moving: number[] = [];
  private topo: Topology | null = null;
  private framed = false;
  private floor: THREE.Object3D | null = null;
  showSprings = false;
  showParticles = false;
  positions: Float32Array = new Float32Array();

  constructor(private canvas: HTMLCanvasElement) {
    this.renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(Math.min(window.devicePixelRatio, 2));
    this.scene.background = new THREE.Color("#1d2330");
    this.scene.add(new THREE.HemisphereLight("#dfe9ff", "#3a3026", 1.1));
    const sun = new THREE.DirectionalLight("#ffffff", 2.2);
    sun.position.set(3, 6, 4);
    this.scene.add(sun);
    const back = new THREE.DirectionalLight("#9fb8ff", 0.6);
    back.position.set(-4, 2, -5);
    this.scene.add(back);
    this.controls = new OrbitControls(this.camera, canvas);
    this.controls.enableDamping = true;
    this.resize();
    window.addEventListener("resize", () => this.resize());
  }

  resize(): void {
    const w = this.canvas.clientWidth || window.innerWidth;
    const h = this.canvas.clientHeight || window.innerHeight;
    this.renderer.setSize(w, h, false);
    this.camera.aspect = w / h;
    // The panel covers the left: centre the picture in what is left of the window.
    const shift = w > 900 ? 165 : 0;
    this.camera.setViewOffset(w, h, -shift, 0, w, h);
    this.camera.updateProjectionMatrix();
  }

  /** A new model: rebuilds the meshes; `reframe` points the camera at it again. */
  setTopology(t: Topology, reframe: boolean): void {
    const sameModel = this.topo !== null && this.topo.n === t.n;
    this.topo = t;
    for (const o of [this.surface, this.springs, this.particles]) {
      if (o) {
        this.scene.remove(o);
        o.geometry.dispose();
      }
    }
    this.surface = null;
    this.springs = null;
    this.particles = null;
    const n = t.n;
    if (t.triangles.length > 0) {
      const g = new THREE.BufferGeometry();
      g.setAttribute("position", new THREE.BufferAttribute(new Float32Array(3 * n), 3));
      g.setIndex(new THREE.BufferAttribute(new Uint32Array(t.triangles), 1));
      const m = new THREE.MeshStandardMaterial({
        color: CLOTH,
        side: THREE.DoubleSide,
        roughness: 0.75,
        metalness: 0.05,
        flatShading: false,
      });
      this.surface = new THREE.Mesh(g, m);
      this.scene.add(this.surface);
    }
    const s = t.restLengths.length;
    if (s > 0) {
      const g = new THREE.BufferGeometry();
      g.setAttribute("position", new THREE.BufferAttribute(new Float32Array(6 * s), 3));
      g.setAttribute("color", new THREE.BufferAttribute(new Float32Array(6 * s), 3));
      this.springs = new THREE.LineSegments(g, new THREE.LineBasicMaterial({ vertexColors: true }));
      this.scene.add(this.springs);
    }
    const sphere = new THREE.SphereGeometry(1, n > 5000 ? 6 : 12, n > 5000 ? 4 : 8);
    const pm = new THREE.MeshStandardMaterial({ roughness: 0.5 });
    this.particles = new THREE.InstancedMesh(sphere, pm, Math.max(n, 1));
    this.particles.count = n;
    for (let i = 0; i < n; i++) {
      this.particles.setColorAt(i, t.pinned[i] ? PIN : new THREE.Color("#e8e8e8"));
    }
    this.scene.add(this.particles);
    // Lone particles are only seen as spheres; a surface hides its own.
    this.showParticles = t.triangles.length === 0;
    this.showSprings = t.triangles.length === 0;
    if (!sameModel || reframe) this.framed = false;
  }

  setColliders(list: ColliderInfo[], moving: number[]): void {
    for (const o of this.colliders) this.scene.remove(o);
    if (this.floor) this.scene.remove(this.floor);
    this.floor = null;
    if (!list.some((c) => c.type === "plane")) {
      // No ground in the scene: a faint grid at y = 0 for scale (1 m squares).
      this.floor = new THREE.GridHelper(20, 20, "#4a5468", "#343c4c");
      this.scene.add(this.floor);
    }
    this.colliders = [];
    this.colliderBase = [];
    this.moving = moving;
    const mat = new THREE.MeshStandardMaterial({ color: "#8a93a6", roughness: 0.9, transparent: true, opacity: 0.85 });
    for (const c of list) {
      let o: THREE.Object3D;
      if (c.type === "plane") {
        const size = 40;
        const g = new THREE.PlaneGeometry(size, size);
        const mesh = new THREE.Mesh(g, new THREE.MeshStandardMaterial({ color: "#39414f", roughness: 1, side: THREE.DoubleSide }));
        const grid = new THREE.GridHelper(size, 80, "#56607a", "#465066");
        grid.rotateX(Math.PI / 2);
        grid.position.z = 0.002;
        mesh.add(grid);
        const nrm = new THREE.Vector3(...(c.normal as [number, number, number]));
        mesh.quaternion.setFromUnitVectors(new THREE.Vector3(0, 0, 1), nrm);
        mesh.position.set(...(c.point as [number, number, number]));
        o = mesh;
      } else if (c.type === "sphere") {
        o = new THREE.Mesh(new THREE.SphereGeometry(c.radius, 48, 24), mat);
        o.position.set(...(c.center as [number, number, number]));
      } else if (c.type === "box") {
        const he = c.half_extents as number[];
        o = new THREE.Mesh(new THREE.BoxGeometry(2 * he[0], 2 * he[1], 2 * he[2]), mat);
        const r = c.rotation as number[][];
        // Columns are the box's axes.
        const m = new THREE.Matrix4().set(
          r[0][0], r[1][0], r[2][0], 0,
          r[0][1], r[1][1], r[2][1], 0,
          r[0][2], r[1][2], r[2][2], 0,
          0, 0, 0, 1,
        );
        o.quaternion.setFromRotationMatrix(m);
        o.position.set(...(c.center as [number, number, number]));
      } else {
        const a = new THREE.Vector3(...(c.a as [number, number, number]));
        const b = new THREE.Vector3(...(c.b as [number, number, number]));
        const len = a.distanceTo(b);
        o = new THREE.Mesh(new THREE.CapsuleGeometry(c.radius, len, 8, 24), mat);
        o.position.copy(a).add(b).multiplyScalar(0.5);
        if (len > 0) o.quaternion.setFromUnitVectors(new THREE.Vector3(0, 1, 0), b.clone().sub(a).normalize());
      }
      o.name = c.name;
      this.scene.add(o);
      this.colliders.push(o);
      this.colliderBase.push(o.position.clone());
    }
  }

  update(positions: Float32Array, colliderOffsets: Float32Array): void {
    const t = this.topo;
    if (!t || positions.length !== 3 * t.n) return;
    this.positions = positions;
    if (this.surface) {
      const attr = this.surface.geometry.getAttribute("position") as THREE.BufferAttribute;
      (attr.array as Float32Array).set(positions);
      attr.needsUpdate = true;
      this.surface.geometry.computeVertexNormals();
      this.surface.geometry.computeBoundingSphere();
    }
    if (this.springs) {
      this.springs.visible = this.showSprings;
      if (this.showSprings) this.updateSprings(t, positions);
    }
    if (this.particles) {
      this.particles.visible = this.showParticles || !this.surface;
      if (this.particles.visible) {
        const m = new THREE.Matrix4();
        for (let i = 0; i < t.n; i++) {
          const r = Math.max(t.radii[i], 1e-4);
          m.makeScale(r, r, r).setPosition(positions[3 * i], positions[3 * i + 1], positions[3 * i + 2]);
          this.particles.setMatrixAt(i, m);
        }
        this.particles.instanceMatrix.needsUpdate = true;
        if (this.particles.instanceColor) this.particles.instanceColor.needsUpdate = true;
        this.particles.computeBoundingSphere();
      }
    }
    this.moving.forEach((c, k) => {
      const o = this.colliders[c];
      if (o) o.position.copy(this.colliderBase[c]).add(new THREE.Vector3(colliderOffsets[3 * k], colliderOffsets[3 * k + 1], colliderOffsets[3 * k + 2]));
    });
    if (!this.framed) this.frameCamera(positions);
  }

  private updateSprings(t: Topology, x: Float32Array): void {
    const g = this.springs!.geometry;
    const pos = g.getAttribute("position").array as Float32Array;
    const col = g.getAttribute("color").array as Float32Array;
    const c = new THREE.Color();
    for (let s = 0; s < t.restLengths.length; s++) {
      const a = 3 * t.springs[2 * s];
      const b = 3 * t.springs[2 * s + 1];
      const dx = x[a] - x[b], dy = x[a + 1] - x[b + 1], dz = x[a + 2] - x[b + 2];
      const len = Math.sqrt(dx * dx + dy * dy + dz * dz);
      const strain = (len - t.restLengths[s]) / Math.max(t.restLengths[s], 1e-9);
      // Blue compressed, white at rest, red stretched; full colour at 5 % strain.
      const u = Math.max(-1, Math.min(1, strain / 0.05));
      if (u >= 0) c.setRGB(1, 1 - u, 1 - u); else c.setRGB(1 + u, 1 + u, 1);
      for (let k = 0; k < 3; k++) {
        pos[6 * s + k] = x[a + k];
        pos[6 * s + 3 + k] = x[b + k];
      }
      col.set([c.r, c.g, c.b, c.r, c.g, c.b], 6 * s);
    }
    g.getAttribute("position").needsUpdate = true;
    g.getAttribute("color").needsUpdate = true;
    g.computeBoundingSphere();
  }

  /** Points the camera at the particles: from above for a flat spread of lone particles
   * (a galaxy), from the front and a little above otherwise. */
  frameCamera(x: Float32Array): void {
    const box = new THREE.Box3();
    const p = new THREE.Vector3();
    for (let i = 0; i < x.length; i += 3) {
      p.set(x[i], x[i + 1], x[i + 2]);
      if (Number.isFinite(p.x + p.y + p.z)) box.expandByPoint(p);
    }
    if (box.isEmpty()) return;
    const centre = box.getCenter(new THREE.Vector3());
    const size = box.getSize(new THREE.Vector3());
    const r = Math.max(size.length() / 2, 0.5);
    const flat = !this.surface && size.y < 0.2 * Math.max(size.x, size.z);
    const dir = flat ? new THREE.Vector3(0, 1, 0.02) : new THREE.Vector3(0.45, 0.3, 1);
    dir.normalize();
    const dist = (flat ? 1.8 : 3.4) * r;
    // A surface pinned at the top hangs below where it starts: look a little lower.
    if (!flat && this.surface) centre.y -= 0.45 * r;
    this.camera.position.copy(centre).addScaledVector(dir, dist);
    this.camera.near = dist / 1000;
    this.camera.far = dist * 1000;
    this.camera.updateProjectionMatrix();
    this.controls.target.copy(centre);
    this.controls.update();
    this.framed = true;
  }

  /** The particle nearest the pointer on screen, within `px` pixels. */
  pick(clientX: number, clientY: number, px = 14): number | null {
    const rect = this.canvas.getBoundingClientRect();
    const x = this.positions;
    const v = new THREE.Vector3();
    let best: number | null = null;
    let bestD = px * px;
    for (let i = 0; i < x.length / 3; i++) {
      v.set(x[3 * i], x[3 * i + 1], x[3 * i + 2]).project(this.camera);
      if (v.z < -1 || v.z > 1) continue;
      const sx = rect.left + ((v.x + 1) / 2) * rect.width;
      const sy = rect.top + ((1 - v.y) / 2) * rect.height;
      const d = (sx - clientX) ** 2 + (sy - clientY) ** 2;
      if (d < bestD) {
        bestD = d;
        best = i;
      }
    }
    return best;
  }

  /** The point under the pointer on the plane through `through` facing the camera. */
  pointOnPlane(clientX: number, clientY: number, through: THREE.Vector3): THREE.Vector3 | null {
    const rect = this.canvas.getBoundingClientRect();
    const ndc = new THREE.Vector2(((clientX - rect.left) / rect.width) * 2 - 1, -((clientY - rect.top) / rect.height) * 2 + 1);
    const ray = new THREE.Raycaster();
    ray.setFromCamera(ndc, this.camera);
    const normal = this.camera.getWorldDirection(new THREE.Vector3());
    const plane = new THREE.Plane().setFromNormalAndCoplanarPoint(normal, through);
    return ray.ray.intersectPlane(plane, new THREE.Vector3());
  }

  /** The point under the pointer on a surface or collider, else at the depth of the
   * orbit target. */
  pointUnder(clientX: number, clientY: number): THREE.Vector3 | null {
    const rect = this.canvas.getBoundingClientRect();
    const ndc = new THREE.Vector2(((clientX - rect.left) / rect.width) * 2 - 1, -((clientY - rect.top) / rect.height) * 2 + 1);
    const ray = new THREE.Raycaster();
    ray.setFromCamera(ndc, this.camera);
    const targets = [...this.colliders];
    if (this.surface) targets.push(this.surface);
    const hit = ray.intersectObjects(targets, false)[0];
    if (hit) return hit.point;
    return this.pointOnPlane(clientX, clientY, this.controls.target);
  }

  render(): void {
    this.controls.update();
    this.renderer.render(this.scene, this.camera);
  }
}
