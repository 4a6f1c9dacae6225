// The 3D view: three.js with orbit controls. ENU (x east, y north, z up) maps to
// three's y-up frame as (x, z, -y). Drawn on demand (after a change or a camera move).

import * as THREE from "three";
import { OrbitControls } from "three/examples/jsm/controls/OrbitControls.js";
import { sourceColor } from "./colors";
import type { Obstacle, Plan, Threat, Vec } from "./types";

/** True when the browser can give a WebGL context (checked without three.js, which logs
 *  an error when it cannot). */
export function webglAvailable(): boolean {
  try {
    const c = document.createElement("canvas");
    return !!(c.getContext("webgl2") || c.getContext("webgl"));
  } catch {
    return false;
  }
}

const v3 = (p: Vec, dim: number) => new THREE.Vector3(p[0], dim === 3 ? (p[2] ?? 0) : 0, -p[1]);

export class View3D {
  private readonly renderer: THREE.WebGLRenderer;
  private readonly scene = new THREE.Scene();
  private readonly camera: THREE.PerspectiveCamera;
  private readonly controls: OrbitControls;
  private readonly world = new THREE.Group();
  private framed = "";
  private pending = false;

  constructor(private readonly el: HTMLElement) {
    this.renderer = new THREE.WebGLRenderer({ antialias: true });
    this.renderer.setPixelRatio(Math.min(2, window.devicePixelRatio || 1));
    this.renderer.setClearColor(0xf4f6f8);
    el.appendChild(this.renderer.domElement);
    this.camera = new THREE.PerspectiveCamera(50, 1, 0.1, 1e6);
    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.controls.addEventListener("change", () => this.draw());
    this.scene.add(new THREE.AmbientLight(0xffffff, 0.7));
    const sun = new THREE.DirectionalLight(0xffffff, 0.9);
    sun.position.set(1, 2, 1.5);
    this.scene.add(sun);
    this.scene.add(this.world);
    new ResizeObserver(() => this.resize()).observe(el);
    this.resize();
  }

  private resize(): void {
    const w = Math.max(1, this.el.clientWidth), h = Math.max(1, this.el.clientHeight);
    this.renderer.setSize(w, h, false);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    this.draw();
  }

  draw(): void {
    if (this.pending) return;
    this.pending = true;
    requestAnimationFrame(() => {
      this.pending = false;
      this.renderer.render(this.scene, this.camera);
    });
  }

  render(bounds: Vec[], dim: number, obstacles: Obstacle[], threats: Threat[], plan: Plan | null, start: Vec, goal: Vec): void {
    this.world.clear();
    const [[x0, x1], [y0, y1]] = bounds;
    const [z0, z1] = dim === 3 && bounds[2] ? bounds[2] : [0, 0];
    const span = Math.max(x1 - x0, y1 - y0, z1 - z0, 1);
    const cx = (x0 + x1) / 2, cy = (y0 + y1) / 2;

    const grid = new THREE.GridHelper(span, 10, 0x8899aa, 0xc8d0d8);
    grid.position.set(cx, z0, -cy);
    this.world.add(grid);
    const box = new THREE.Box3(new THREE.Vector3(x0, z0, -y1), new THREE.Vector3(x1, Math.max(z1, z0 + 1e-3), -y0));
    this.world.add(new THREE.Box3Helper(box, new THREE.Color(0x3d4852)));

    const solid = new THREE.MeshLambertMaterial({ color: 0x5d6d7e, transparent: true, opacity: 0.75 });
    const nofly = new THREE.MeshLambertMaterial({ color: 0xc0392b, transparent: true, opacity: 0.35, side: THREE.DoubleSide });
    const airspace = new THREE.MeshLambertMaterial({ color: 0x8e44ad, transparent: true, opacity: 0.22, side: THREE.DoubleSide, depthWrite: false });
    const top = dim === 3 ? z1 : span / 20;
    for (const o of obstacles) {
      const mesh = this.obstacleMesh(o, dim, top, o.kind === "slab" ? airspace : o.kind === "polygon" ? nofly : solid);
      if (mesh) this.world.add(mesh);
    }
    for (const t of threats) {
      const m = new THREE.Mesh(
        new THREE.SphereGeometry(t.radius, 24, 12, 0, Math.PI * 2, 0, dim === 3 ? Math.PI / 2 : Math.PI / 2),
        new THREE.MeshBasicMaterial({ color: t.kind === "sam" ? 0xc0392b : 0xe67e22, wireframe: true, transparent: true, opacity: 0.35 }),
      );
      m.position.copy(v3(t.center, dim));
      this.world.add(m);
    }
    if (plan && plan.path.length > 1) {
      const pos: number[] = [], col: number[] = [];
      const c = new THREE.Color();
      plan.path.forEach((p, i) => {
        const v = v3(p, dim);
        pos.push(v.x, v.y, v.z);
        c.set(sourceColor(plan.source[i] ?? ""));
        col.push(c.r, c.g, c.b);
      });
      const g = new THREE.BufferGeometry();
      g.setAttribute("position", new THREE.Float32BufferAttribute(pos, 3));
      g.setAttribute("color", new THREE.Float32BufferAttribute(col, 3));
      this.world.add(new THREE.Line(g, new THREE.LineBasicMaterial({ vertexColors: true })));
    }
    const dot = (p: Vec, color: number) => {
      const m = new THREE.Mesh(new THREE.SphereGeometry(span / 80, 16, 8), new THREE.MeshBasicMaterial({ color }));
      m.position.copy(v3(p, dim));
      this.world.add(m);
    };
    dot(start, 0x1a9e4b);
    dot(goal, 0xc0392b);

    const key = JSON.stringify(bounds);
    if (key !== this.framed) {
      this.framed = key;
      this.controls.target.set(cx, z0 + 0.3 * (z1 - z0), -cy);
      this.camera.position.set(cx - 0.8 * span, z0 + 1.1 * span, -cy + 1.4 * span);
      this.camera.near = span / 1000;
      this.camera.far = span * 100;
      this.camera.updateProjectionMatrix();
      this.controls.update();
    }
    this.draw();
  }

  private obstacleMesh(o: Obstacle, dim: number, top: number, mat: THREE.Material): THREE.Object3D | null {
    const c = o.center ? v3(o.center, dim) : null;
    const r = o.radius ?? 0;
    switch (o.kind) {
      case "sphere":
      case "hemisphere": {
        const hemi = o.kind === "hemisphere";
        const m = new THREE.Mesh(new THREE.SphereGeometry(r, 32, 16, 0, Math.PI * 2, 0, hemi ? Math.PI / 2 : Math.PI), mat);
        if (c) m.position.copy(c);
        return m;
      }
      case "circle":
      case "cylinder": {
        const base = dim === 3 && o.center && o.center.length > 2 ? o.center[2] : 0;
        const h = o.height ?? Math.max(top - base, 1e-3);
        const m = new THREE.Mesh(new THREE.CylinderGeometry(r, r, h, 40), mat);
        if (c) m.position.set(c.x, base + h / 2, c.z);
        return m;
      }
      case "box": {
        if (!o.min || !o.max) return null;
        const lo = v3(o.min, dim), hi = v3(o.max, dim);
        const hz = dim === 3 ? hi.y - lo.y : top;
        const m = new THREE.Mesh(new THREE.BoxGeometry(hi.x - lo.x, hz, Math.abs(hi.z - lo.z)), mat);
        m.position.set((lo.x + hi.x) / 2, (dim === 3 ? lo.y : 0) + hz / 2, (lo.z + hi.z) / 2);
        return m;
      }
      case "polygon": {
        if (!o.vertices || o.vertices.length < 3) return null;
        const shape = new THREE.Shape(o.vertices.map((v) => new THREE.Vector2(v[0], v[1])));
        const h = o.height ?? top;
        const g = new THREE.ExtrudeGeometry(shape, { depth: h, bevelEnabled: false });
        g.rotateX(-Math.PI / 2); // shape plane (x, y) -> ground (x, -z); depth -> up
        return new THREE.Mesh(g, mat);
      }
      case "slab": {
        // An airspace: its polygon less its holes, from its floor to its ceiling (in a 2D
        // world, its footprint to the view's top).
        if (!o.vertices || o.vertices.length < 3) return null;
        const shape = new THREE.Shape(o.vertices.map((v) => new THREE.Vector2(v[0], v[1])));
        for (const h of o.holes ?? []) shape.holes.push(new THREE.Path(h.map((v) => new THREE.Vector2(v[0], v[1]))));
        const floor = dim === 3 ? (o.floor ?? 0) : 0;
        const ceiling = dim === 3 ? (o.ceiling ?? top) : top;
        const g = new THREE.ExtrudeGeometry(shape, { depth: Math.max(ceiling - floor, 1e-3), bevelEnabled: false });
        g.rotateX(-Math.PI / 2);
        g.translate(0, floor, 0);
        return new THREE.Mesh(g, mat);
      }
      default:
        return null;
    }
  }
}
