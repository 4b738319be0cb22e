// The heads-up display: connection, latency, received kB/s against the budget, render fps,
// map version / cells / polygons / points, and a sparkline of the server's stage timings.
const $ = (id) => document.getElementById(id);

export class Hud {
  constructor() {
    this.history = []; // median ms of the mapper stage, one per Stats message
    this.lastBytes = 0;
    this.lastTime = performance.now();
  }

  update({ connection, map, fps }) {
    $("hud-connection").textContent = connection.state;
    $("hud-connection").className = `state ${connection.state}`;
    $("hud-latency").textContent = connection.latencyMs === null ? "-" : String(connection.latencyMs);
    const now = performance.now();
    if (now - this.lastTime >= 1000) {
      const rate = (connection.bytesReceived - this.lastBytes) / ((now - this.lastTime) / 1000);
      $("hud-rate").textContent = (rate / 1000).toFixed(1);
      this.lastBytes = connection.bytesReceived;
      this.lastTime = now;
    }
    $("hud-fps").textContent = fps.toFixed(0);
    $("hud-version").textContent = String(map.version);
    $("hud-cells").textContent = String(map.cellCount);
    $("hud-polygons").textContent = String(map.polygonCount);
    $("hud-points").textContent = String(map.pointCount);
  }

  stats(stats) {
    const stages = stats.stages.map((s) => `${s.stage} ${s.medianMs.toFixed(1)}`).join(" · ");
    $("hud-stages").textContent =
      `server ${stats.frameRateHz.toFixed(1)} frames/s` + (stages ? ` · ${stages} ms` : "");
    const total = stats.stages.reduce((sum, s) => sum + s.medianMs, 0);
    this.history.push(total);
    if (this.history.length > 60) this.history.shift();
    const canvas = $("sparkline");
    const g = canvas.getContext("2d");
    g.clearRect(0, 0, canvas.width, canvas.height);
    const max = Math.max(1, ...this.history);
    g.strokeStyle = "#7fd0ff";
    g.beginPath();
    this.history.forEach((v, i) => {
      const x = (i / 59) * canvas.width;
      const y = canvas.height - (v / max) * (canvas.height - 2) - 1;
      if (i === 0) g.moveTo(x, y);
      else g.lineTo(x, y);
    });
    g.stroke();
  }
}
