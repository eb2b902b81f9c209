// The left/right mirror image of a PNG (issue 14, eleventh round): the
// classifiers are not mirror-invariant (the same face flipped gets another
// verdict for 16 of 60 JAFFE photos with human, 21 of 60 with face-api), so
// scripts/classify-renders.sh (CLASSIFY_MIRROR=1) also asks them about each
// render's mirror, to tell the classifier's handedness from the face's.
// Usage: node mirror.js IN.png OUT.png
'use strict';
const fs = require('fs');
const { PNG } = require('pngjs');

const [, , input, output] = process.argv;
if (!input || !output) {
  console.error('usage: node mirror.js IN.png OUT.png');
  process.exit(2);
}
let src;
try {
  src = PNG.sync.read(fs.readFileSync(input));
} catch (e) {
  console.error(`mirror: ${input}: cannot read as PNG: ${e.message}`);
  process.exit(1);
}
const dst = new PNG({ width: src.width, height: src.height });
for (let y = 0; y < src.height; y++) {
  for (let x = 0; x < src.width; x++) {
    const i = (y * src.width + x) * 4, j = (y * src.width + (src.width - 1 - x)) * 4;
    for (let c = 0; c < 4; c++) dst.data[j + c] = src.data[i + c];
  }
}
fs.writeFileSync(output, PNG.sync.write(dst));
