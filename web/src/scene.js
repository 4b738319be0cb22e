// The three.js view: map chunks (polygons as meshes in the label colours, points in their
// own colours), the robot and its trail, the plan coloured by gait with a tooltip per
// segment, and the orbit / follow-robot / top-down cameras. World frame W: z up, metres.
import * as THREE from "three";
import { OrbitControls } from "three/examples/jsm/controls/OrbitControls.js";
import { GAIT_COLORS, GAIT_NAMES, LABEL_NAMES, labelColor } from "./protocol.js";

export class MapView {
  constructor(canvas) {
    this.renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(Math.min(window.devicePixelRatio, 2));
    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(0x1b1f24);
    this.camera = new THREE.PerspectiveCamera(60, 1, 0.05, 500);
    this.camera.up.set(0, 0, 1);
    this.camera.position.set(-4, -6, 5);
    this.controls = new OrbitControls(this.camera, canvas);
    this.controls.target.set(1, 0, 0);
    this.cameraMode = "orbit";
    this.scene.add(new THREE.HemisphereLight(0xffffff, 0x404040, 2.2));
    const sun = new THREE.DirectionalLight(0xffffff, 1.2);
    sun.position.set(3, -2, 8);
    this.scene.add(sun);
    const grid = new THREE.GridHelper(40, 40, 0x3a4048, 0x2a3038);
    grid.rotation.x = Math.PI / 2;
    this.scene.add(grid);

    this.chunks = new Map(); // id -> Object3D
    this.mapGroup = new THREE.Group();
    this.scene.add(this.mapGroup);
    this.meshMaterial = new THREE.MeshLambertMaterial({ vertexColors: true, side: THREE.DoubleSide });
    this.pointMaterial = new THREE.PointsMaterial({ size: 0.025, vertexColors: true });

    this.robot = new THREE.Mesh(
      new THREE.BoxGeometry(0.55, 0.4, 0.3),
      new THREE.MeshLambertMaterial({ color: 0xff7a18 }),
    );
    this.robot.visible = false;
    this.scene.add(this.robot);
    this.trailPoints = [];
    this.trail = new THREE.Line(new THREE.BufferGeometry(), new THREE.LineBasicMaterial({ color: 0xffb070 }));
    this.scene.add(this.trail);
    this.path = new THREE.Group();
    this.scene.add(this.path);
    this.raycaster = new THREE.Raycaster();
    this.raycaster.params.Line.threshold = 0.08;
    this.resize();
    window.addEventListener("resize", () => this.resize());
  }

  resize() {
    const { clientWidth: w, clientHeight: h } = this.renderer.domElement;
    this.renderer.setSize(w, h, false);
    this.camera.aspect = w / Math.max(h, 1);
    this.camera.updateProjectionMatrix();
  }

  addChunk(id, g) {
    const geometry = new THREE.BufferGeometry();
    geometry.setAttribute("position", new THREE.BufferAttribute(g.positions, 3));
    const colors = new Uint8Array(g.labels.length * 3);
    for (let i = 0; i < g.labels.length; ++i) {
      const c = g.colors ? [g.colors[3 * i], g.colors[3 * i + 1], g.colors[3 * i + 2]] : labelColor(g.labels[i]);
      colors.set(c, 3 * i);
    }
    geometry.setAttribute("color", new THREE.BufferAttribute(colors, 3, true));
    let object;
    if (g.mesh) {
      geometry.setIndex(new THREE.BufferAttribute(g.index, 1));
      geometry.computeVertexNormals();
      object = new THREE.Mesh(geometry, this.meshMaterial);
    } else {
      object = new THREE.Points(geometry, this.pointMaterial);
    }
    this.chunks.set(id, object);
    this.mapGroup.add(object);
  }

  removeChunk(id) {
    const object = this.chunks.get(id);
    if (!object) return;
    this.mapGroup.remove(object);
    object.geometry.dispose();
    this.chunks.delete(id);
  }

  // T_W_B: translation {x, y, z}, rotation {w, x, y, z}.
  setRobot(pose) {
    const t = pose.translation ?? { x: 0, y: 0, z: 0 };
    const q = pose.rotation ?? { w: 1, x: 0, y: 0, z: 0 };
    if (!this.robot.visible) this.controls.target.set(t.x + 1.5, t.y, t.z);  // frame the start
    this.robot.visible = true;
    this.robot.position.set(t.x, t.y, t.z + 0.15);
    this.robot.quaternion.set(q.x, q.y, q.z, q.w);
    const last = this.trailPoints[this.trailPoints.length - 1];
    if (!last || last.distanceTo(this.robot.position) > 0.05) {
      this.trailPoints.push(this.robot.position.clone());
      if (this.trailPoints.length > 2000) this.trailPoints.shift();
      this.trail.geometry.dispose();
      this.trail.geometry = new THREE.BufferGeometry().setFromPoints(this.trailPoints);
    }
  }

  setPlan(plan) {
    for (const child of [...this.path.children]) {
      child.geometry.dispose();
      this.path.remove(child);
    }
    for (const segment of plan.segments) {
      const points = segment.waypoints.map((w) => new THREE.Vector3(w.x, w.y, w.z + 0.05));
      if (points.length < 2) continue;
      const line = new THREE.Line(
        new THREE.BufferGeometry().setFromPoints(points),
        new THREE.LineBasicMaterial({ color: GAIT_COLORS[segment.gait] ?? 0xffffff, linewidth: 3 }),
      );
      line.userData.tooltip =
        `${GAIT_NAMES[segment.gait] ?? "gait"} on ${LABEL_NAMES[segment.terrain] ?? "terrain"}, ` +
        `cost ${segment.cost.toFixed(2)}`;
      this.path.add(line);
    }
  }

  setCameraMode(mode) {
    this.cameraMode = mode;
    this.controls.enabled = mode === "orbit";
  }

  ndc(clientX, clientY) {
    const rect = this.renderer.domElement.getBoundingClientRect();
    return new THREE.Vector2(((clientX - rect.left) / rect.width) * 2 - 1, -((clientY - rect.top) / rect.height) * 2 + 1);
  }

  // The map point under the pointer, or null.
  pick(clientX, clientY) {
    this.raycaster.setFromCamera(this.ndc(clientX, clientY), this.camera);
    const hit = this.raycaster.intersectObjects(this.mapGroup.children.filter((o) => o.isMesh), false)[0];
    return hit ? hit.point : null;
  }

  // The tooltip of the plan segment under the pointer, or null.
  segmentAt(clientX, clientY) {
    this.raycaster.setFromCamera(this.ndc(clientX, clientY), this.camera);
    const hit = this.raycaster.intersectObjects(this.path.children, false)[0];
    return hit ? hit.object.userData.tooltip : null;
  }

  render() {
    const r = this.robot.position;
    if (this.cameraMode === "follow" && this.robot.visible) {
      const heading = new THREE.Euler().setFromQuaternion(this.robot.quaternion, "ZYX").z;
      this.camera.position.set(r.x - 3 * Math.cos(heading), r.y - 3 * Math.sin(heading), r.z + 2.2);
      this.camera.lookAt(r.x + Math.cos(heading), r.y + Math.sin(heading), r.z);
    } else if (this.cameraMode === "top") {
      const c = this.robot.visible ? r : new THREE.Vector3(0, 0, 0);
      this.camera.position.set(c.x, c.y - 0.001, c.z + 12);
      this.camera.lookAt(c.x, c.y, c.z);
    } else {
      this.controls.update();
    }
    this.renderer.render(this.scene, this.camera);
  }
}
