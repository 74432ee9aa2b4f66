// The transfer-function editor: opacity points drawn over the volume's histogram (log counts),
// dragged, added by a click and removed by a double click; colours from the scene or a preset.

// Colour maps as a few stops over [0, 1] (r, g, b in [0, 1]), spread over the data's range.
export const PRESETS = {
  'cool-to-warm': [[0, 0.23, 0.3, 0.75], [0.5, 0.87, 0.87, 0.87], [1, 0.71, 0.02, 0.15]],
  viridis: [[0, 0.27, 0.0, 0.33], [0.25, 0.23, 0.32, 0.55], [0.5, 0.13, 0.57, 0.55], [0.75, 0.37, 0.79, 0.38],
            [1, 0.99, 0.91, 0.14]],
  grayscale: [[0, 0, 0, 0], [1, 1, 1, 1]],
  'black-body': [[0, 0, 0, 0], [0.39, 0.9, 0.0, 0.0], [0.58, 0.9, 0.9, 0.0], [0.84, 1, 1, 1], [1, 1, 1, 1]],
  inferno: [[0, 0.0, 0.0, 0.02], [0.25, 0.34, 0.06, 0.43], [0.5, 0.73, 0.21, 0.33], [0.75, 0.98, 0.55, 0.04],
            [1, 0.99, 1.0, 0.64]],
};

const RADIUS = 5;

export class TransferFunctionEditor {
  constructor(canvas, onChange) {
    this.canvas = canvas;
    this.onChange = onChange;
    this.range = [0, 1];
    this.counts = [];
    this.opacity = [];  // [value, alpha], sorted by value
    this.color = [];    // [value, r, g, b]
    this.dragging = -1;
    canvas.addEventListener('pointerdown', (e) => this.down(e));
    canvas.addEventListener('pointermove', (e) => this.move(e));
    canvas.addEventListener('pointerup', () => this.up());
    canvas.addEventListener('dblclick', (e) => this.remove(e));
  }

  set(tf, range, histogram) {
    this.range = range[1] > range[0] ? range : [range[0], range[0] + 1];
    if (histogram) this.counts = histogram.counts;
    this.opacity = tf.opacity.map((p) => [...p]);
    this.color = tf.color.map((p) => [...p]);
    this.draw();
  }

  usePreset(name) {
    const [lo, hi] = this.range;
    this.color = PRESETS[name].map(([t, r, g, b]) => [lo + t * (hi - lo), r, g, b]);
    this.draw();
    this.onChange(this.value());
  }

  value() { return {color: this.color.map((p) => [...p]), opacity: this.opacity.map((p) => [...p])}; }

  toCanvas([value, alpha]) {
    const [lo, hi] = this.range;
    return [(value - lo) / (hi - lo) * this.canvas.width, (1 - alpha) * this.canvas.height];
  }

  fromEvent(e) {
    const box = this.canvas.getBoundingClientRect();
    const x = (e.clientX - box.left) / box.width, y = (e.clientY - box.top) / box.height;
    const [lo, hi] = this.range;
    return [lo + Math.min(1, Math.max(0, x)) * (hi - lo), Math.min(1, Math.max(0, 1 - y))];
  }

  nearest(e) {
    const box = this.canvas.getBoundingClientRect();
    const scale = this.canvas.width / box.width;
    const x = (e.clientX - box.left) * scale, y = (e.clientY - box.top) * scale;
    let best = -1, bestDistance = 3 * RADIUS;
    this.opacity.forEach((p, i) => {
      const [px, py] = this.toCanvas(p);
      const d = Math.hypot(px - x, py - y);
      if (d < bestDistance) [best, bestDistance] = [i, d];
    });
    return best;
  }

  down(e) {
    this.dragging = this.nearest(e);
    if (this.dragging < 0) {
      this.opacity.push(this.fromEvent(e));
      this.opacity.sort((a, b) => a[0] - b[0]);
      this.dragging = this.nearest(e);
      this.onChange(this.value());
    }
    this.canvas.setPointerCapture(e.pointerId);
    this.draw();
  }

  move(e) {
    if (this.dragging < 0) return;
    const [value, alpha] = this.fromEvent(e);
    const i = this.dragging;
    // The ends keep their values; inner points stay between their neighbours.
    const lo = i === 0 ? this.opacity[0][0] : this.opacity[i - 1][0];
    const hi = i === this.opacity.length - 1 ? this.opacity[i][0] : this.opacity[i + 1][0];
    const keepValue = i === 0 || i === this.opacity.length - 1;
    this.opacity[i] = [keepValue ? this.opacity[i][0] : Math.min(hi, Math.max(lo, value)), alpha];
    this.draw();
    this.onChange(this.value());
  }

  up() { this.dragging = -1; }

  remove(e) {
    const i = this.nearest(e);
    if (i <= 0 || i >= this.opacity.length - 1) return;
    this.opacity.splice(i, 1);
    this.draw();
    this.onChange(this.value());
  }

  colourAt(value) {
    const c = this.color;
    if (!c.length) return [1, 1, 1];
    if (value <= c[0][0]) return c[0].slice(1);
    for (let i = 1; i < c.length; ++i)
      if (value <= c[i][0]) {
        const t = (value - c[i - 1][0]) / Math.max(1e-12, c[i][0] - c[i - 1][0]);
        return [1, 2, 3].map((k) => c[i - 1][k] + t * (c[i][k] - c[i - 1][k]));
      }
    return c[c.length - 1].slice(1);
  }

  draw() {
    const g = this.canvas.getContext('2d');
    const {width, height} = this.canvas;
    g.clearRect(0, 0, width, height);
    const [lo, hi] = this.range;
    for (let x = 0; x < width; ++x) {
      const [r, gr, b] = this.colourAt(lo + (x + 0.5) / width * (hi - lo));
      g.fillStyle = `rgb(${r * 255},${gr * 255},${b * 255})`;
      g.fillRect(x, height - 6, 1, 6);
    }
    if (this.counts.length) {
      const logMax = Math.log1p(Math.max(...this.counts));
      g.fillStyle = 'rgba(160, 170, 190, 0.35)';
      const w = width / this.counts.length;
      this.counts.forEach((n, i) => {
        const h = logMax > 0 ? Math.log1p(n) / logMax * (height - 6) : 0;
        g.fillRect(i * w, height - 6 - h, Math.max(1, w), h);
      });
    }
    g.strokeStyle = '#fff';
    g.beginPath();
    this.opacity.forEach((p, i) => {
      const [x, y] = this.toCanvas(p);
      if (i === 0) g.moveTo(x, y); else g.lineTo(x, y);
    });
    g.stroke();
    for (const p of this.opacity) {
      const [x, y] = this.toCanvas(p);
      g.fillStyle = '#fff';
      g.beginPath();
      g.arc(x, y, RADIUS, 0, 2 * Math.PI);
      g.fill();
    }
  }
}
