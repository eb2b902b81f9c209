// A second, independent facial-expression check for padface renders
// (issue 14, eighth round): @vladmandic/face-api's SSD MobileNet v1 face
// detector, 68-point landmarks and faceExpressionNet (a different network,
// trained on different data than @vladmandic/human's emotion model, and
// fed the colour face crop, not a 64x64 grey one). The weights ship in the
// npm package's model/ folder; tfjs runs on the wasm backend, whose binary
// also ships in its package: nothing is downloaded at run time.
// Prints the same lines as classify.js, with face-api's labels renamed to
// human's (fearful -> fear, disgusted -> disgust, surprised -> surprise):
//   <file>\t<top emotion>\t<score>\t<all seven scores as emotion=score,...>
// or "<file>\tnoface" when no face is found. Input: PNG files.
// Usage: node classify-faceapi.js IMAGE.png [...]
'use strict';
const fs = require('fs');
const path = require('path');
const { readRgbTensorOrReport } = require('./png_rgb');
const tf = require('@tensorflow/tfjs');
const wasm = require('@tensorflow/tfjs-backend-wasm');
const faceapi = require(path.join(__dirname, 'node_modules', '@vladmandic', 'face-api', 'dist', 'face-api.node-wasm.js'));

const modelDir = path.join(__dirname, 'node_modules', '@vladmandic', 'face-api', 'model');
const wasmDir = path.join(__dirname, 'node_modules', '@tensorflow', 'tfjs-backend-wasm', 'dist') + path.sep;
const rename = { fearful: 'fear', disgusted: 'disgust', surprised: 'surprise' };

async function main() {
  const files = process.argv.slice(2);
  if (files.length === 0) {
    console.error('usage: node classify-faceapi.js IMAGE.png [...]');
    process.exit(2);
  }
  wasm.setWasmPaths(wasmDir);
  await tf.setBackend('wasm');
  await tf.ready();
  await faceapi.nets.ssdMobilenetv1.loadFromDisk(modelDir);
  await faceapi.nets.faceLandmark68Net.loadFromDisk(modelDir);
  await faceapi.nets.faceExpressionNet.loadFromDisk(modelDir);
  const options = new faceapi.SsdMobilenetv1Options({ minConfidence: 0.2, maxResults: 1 });
  let bad = 0;
  for (const f of files) {
    const t = readRgbTensorOrReport(tf, f);
    if (!t) {
      bad++;
      continue;
    }
    const face = await faceapi.detectSingleFace(t, options).withFaceLandmarks().withFaceExpressions();
    tf.dispose(t);
    if (!face || !face.expressions) {
      console.log(`${f}\tnoface`);
      continue;
    }
    const em = Object.entries(face.expressions)
      .map(([k, v]) => ({ emotion: rename[k] || k, score: v }))
      .sort((a, b) => b.score - a.score);
    const all = em.map((e) => `${e.emotion}=${e.score.toFixed(2)}`).join(',');
    console.log(`${f}\t${em[0].emotion}\t${em[0].score.toFixed(2)}\t${all}`);
  }
  process.exit(bad ? 1 : 0);
}
main().catch((e) => { console.error(`classify-faceapi.js: ${e.stack || e}`); process.exit(1); });
