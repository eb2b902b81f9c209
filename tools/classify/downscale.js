// Area-average downscaling of a PNG (issue 14, seventh round): a render made
// at N times the size and averaged down is what the scene looks like at the
// smaller size without that rasterization's aliasing, so a verdict that
// holds on it does not hang on which pixels one render happened to hit.
// Usage: node downscale.js IN.png OUT.png WIDTH HEIGHT
'use strict';
const fs = require('fs');
const { PNG } = require('pngjs');

const [, , input, output, ws, hs] = process.argv;
const w = Number(ws), h = Number(hs);
if (!input || !output || !(w > 0) || !(h > 0)) {
  console.error('usage: node downscale.js IN.png OUT.png WIDTH HEIGHT');
  process.exit(2);
}
const src = PNG.sync.read(fs.readFileSync(input));
if (w > src.width || h > src.height) {
  console.error(`downscale: ${input} is ${src.width}x${src.height}, smaller than ${w}x${h}`);
  process.exit(1);
}
const sx = src.width / w, sy = src.height / h;
const dst = new PNG({ width: w, height: h });
for (let y = 0; y < h; y++) {
  const y0 = y * sy, y1 = (y + 1) * sy;
  for (let x = 0; x < w; x++) {
    const x0 = x * sx, x1 = (x + 1) * sx;
    let r = 0, g = 0, b = 0, area = 0;
    // Each source pixel weighted by the part of it the target pixel covers.
    for (let yy = Math.floor(y0); yy < Math.min(src.height, Math.ceil(y1)); yy++) {
      const wy = Math.min(y1, yy + 1) - Math.max(y0, yy);
      for (let xx = Math.floor(x0); xx < Math.min(src.width, Math.ceil(x1)); xx++) {
        const a = wy * (Math.min(x1, xx + 1) - Math.max(x0, xx));
        const i = 4 * (yy * src.width + xx);
        r += a * src.data[i];
        g += a * src.data[i + 1];
        b += a * src.data[i + 2];
        area += a;
      }
    }
    const o = 4 * (y * w + x);
    dst.data[o] = Math.round(r / area);
    dst.data[o + 1] = Math.round(g / area);
    dst.data[o + 2] = Math.round(b / area);
    dst.data[o + 3] = 255;
  }
}
fs.writeFileSync(output, PNG.sync.write(dst));
