// Driving input: the on-screen joystick (pointer and touch), the keyboard (WASD / arrows) and
// the Gamepad API, merged into one intent {x: right, y: forward} in [-1, 1], or null when idle.
export class DriveInput {
  constructor(joystick, knob) {
    this.pointer = null;
    this.keys = new Set();
    const radius = () => joystick.clientWidth / 2;
    const move = (event) => {
      const rect = joystick.getBoundingClientRect();
      const dx = event.clientX - (rect.left + rect.width / 2);
      const dy = event.clientY - (rect.top + rect.height / 2);
      const r = radius();
      const length = Math.min(1, Math.hypot(dx, dy) / r);
      const angle = Math.atan2(dy, dx);
      this.pointer = { x: length * Math.cos(angle), y: -length * Math.sin(angle) };
      knob.style.transform = `translate(${this.pointer.x * r * 0.6}px, ${-this.pointer.y * r * 0.6}px)`;
    };
    joystick.addEventListener("pointerdown", (event) => {
      joystick.setPointerCapture(event.pointerId);
      move(event);
    });
    joystick.addEventListener("pointermove", (event) => {
      if (this.pointer) move(event);
    });
    const release = () => {
      this.pointer = null;
      knob.style.transform = "";
    };
    joystick.addEventListener("pointerup", release);
    joystick.addEventListener("pointercancel", release);
    const keyOf = (event) =>
      ({ KeyW: "up", ArrowUp: "up", KeyS: "down", ArrowDown: "down", KeyA: "left", ArrowLeft: "left", KeyD: "right", ArrowRight: "right" })[
        event.code
      ];
    window.addEventListener("keydown", (event) => {
      if (event.target.tagName === "INPUT") return;
      const key = keyOf(event);
      if (key) this.keys.add(key);
    });
    window.addEventListener("keyup", (event) => {
      const key = keyOf(event);
      if (key) this.keys.delete(key);
    });
  }

  intent() {
    if (this.pointer && Math.hypot(this.pointer.x, this.pointer.y) > 0.15) return this.pointer;
    if (this.keys.size > 0) {
      const x = (this.keys.has("right") ? 1 : 0) - (this.keys.has("left") ? 1 : 0);
      const y = (this.keys.has("up") ? 1 : 0) - (this.keys.has("down") ? 1 : 0);
      if (x !== 0 || y !== 0) return { x, y };
    }
    for (const pad of navigator.getGamepads ? navigator.getGamepads() : []) {
      if (!pad) continue;
      const x = pad.axes[0] ?? 0;
      const y = -(pad.axes[1] ?? 0);
      if (Math.hypot(x, y) > 0.2) return { x, y };
    }
    return null;
  }
}
