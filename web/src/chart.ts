// A live energy chart on a 2D canvas: the last `capacity` frames of each term.

const COLOURS: Record<string, string> = {
  kinetic: "#e4572e",
  dissipated: "#8d8d8d",
  injected: "#17bebb",
  balance: "#f5f5f5",
};
const SPARE = ["#76b041", "#ffc914", "#a06cd5", "#2e86de", "#ff6fb5", "#c2b280"];

export class EnergyChart {
  private data: number[][] = [];
  private names: string[] = [];
  constructor(
    private canvas: HTMLCanvasElement,
    private legend: HTMLElement,
    private capacity = 600,
  ) {}

  colour(name: string, k: number): string {
    return COLOURS[name] ?? SPARE[k % SPARE.length];
  }

  reset(names: string[]): void {
    this.names = names;
    this.data = names.map(() => []);
    this.legend.innerHTML = "";
    names.forEach((n, k) => {
      const s = document.createElement("span");
      s.innerHTML = `<i style="background:${this.colour(n, k)}"></i>${n}`;
      this.legend.appendChild(s);
    });
  }

  push(values: Float32Array): void {
    for (let k = 0; k < this.data.length && k < values.length; k++) {
      const d = this.data[k];
      d.push(values[k]);
      if (d.length > this.capacity) d.shift();
    }
  }

  draw(): void {
    const c = this.canvas.getContext("2d");
    if (!c) return;
    const { width: w, height: h } = this.canvas;
    c.clearRect(0, 0, w, h);
    c.fillStyle = "rgba(0,0,0,0.35)";
    c.fillRect(0, 0, w, h);
    let lo = Infinity;
    let hi = -Infinity;
    for (const d of this.data) for (const v of d) if (Number.isFinite(v)) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
    if (!Number.isFinite(lo)) return;
    if (hi - lo < 1e-9) { hi += 0.5; lo -= 0.5; }
    const pad = 0.08 * (hi - lo);
    lo -= pad; hi += pad;
    const y = (v: number) => h - 14 - ((v - lo) / (hi - lo)) * (h - 22);
    c.strokeStyle = "rgba(255,255,255,0.15)";
    c.beginPath();
    c.moveTo(0, y(0)); c.lineTo(w, y(0));
    c.stroke();
    this.data.forEach((d, k) => {
      c.strokeStyle = this.colour(this.names[k], k);
      c.lineWidth = this.names[k] === "balance" ? 2 : 1.25;
      c.beginPath();
      d.forEach((v, i) => {
        const x = (i / (this.capacity - 1)) * w;
        if (i === 0) c.moveTo(x, y(v)); else c.lineTo(x, y(v));
      });
      c.stroke();
    });
    c.fillStyle = "#ccc";
    c.font = "10px sans-serif";
    c.fillText(`${fmt(hi)} J`, 4, 10);
    c.fillText(`${fmt(lo)} J`, 4, h - 3);
  }
}

function fmt(v: number): string {
  const a = Math.abs(v);
  return a !== 0 && (a < 1e-2 || a >= 1e4) ? v.toExponential(2) : v.toFixed(3);
}
