// Independent facial-expression check for padface renders (issue 14).
// Runs @vladmandic/human's bundled face detector and emotion model (the
// model files ship inside the npm package; nothing is downloaded at run
// time) on the tfjs wasm backend in node, and prints one line per image:
//   <file>\t<top emotion>\t<score>\t<all seven scores as emotion=score,...>
// or "<file>\tnoface" when no face is found. Input: PNG files (convert other
// formats first; scripts/classify-renders.sh does).
// Usage: node classify.js IMAGE.png [...]
// With CLASSIFY_CROPS=DIR it also writes, per image, the 64x64 grayscale crop
// the emotion model is fed (DIR/<name>.crop.png), to see what it judges.
'use strict';
const fs = require('fs');
const path = require('path');
const { PNG } = require('pngjs');
const { readRgbTensorOrReport } = require('./png_rgb');
const tf = require('@tensorflow/tfjs-core');
require('@tensorflow/tfjs-converter');
const wasm = require('@tensorflow/tfjs-backend-wasm');

const pkg = path.join(__dirname, 'node_modules', '@vladmandic', 'human');
const wasmDir = path.join(__dirname, 'node_modules', '@tensorflow', 'tfjs-backend-wasm');
// The package's "exports" map names this build without "./", so load it by path.
const H = require(path.join(pkg, 'dist', 'human.node-wasm.js'));

// tfjs's wasm build has no file:// loader in node: read model.json and its
// weight files from the package's models/ folder.
function fileHandler(url) {
  if (typeof url !== 'string' || !url.startsWith('file://')) return null;
  const file = url.slice('file://'.length);
  return {
    load: async () => {
      const json = JSON.parse(fs.readFileSync(file, 'utf8'));
      const specs = [];
      const bufs = [];
      for (const group of json.weightsManifest) {
        specs.push(...group.weights);
        for (const p of group.paths) bufs.push(fs.readFileSync(path.join(path.dirname(file), p)));
      }
      const all = Buffer.concat(bufs);
      return {
        modelTopology: json.modelTopology, format: json.format, generatedBy: json.generatedBy,
        convertedBy: json.convertedBy, weightSpecs: specs,
        weightData: all.buffer.slice(all.byteOffset, all.byteOffset + all.byteLength),
      };
    },
  };
}

// The emotion model's input: the face crop resized to 64x64, grey by the
// same rgb weights human uses (src/gear/emotion.ts).
function writeCrop(tensor, file) {
  const size = 64;
  // human's tensor belongs to its own bundled tfjs: copy it over.
  const shape = tensor.shape.length === 3 ? [1, ...tensor.shape] : tensor.shape;
  const data = tensor.dataSync();
  tensor.dispose();
  const t = tf.tidy(() => {
    const r = tf.image.resizeBilinear(tf.tensor4d(data, shape), [size, size], false);
    return tf.reshape(tf.sum(tf.mul(r, tf.tensor1d([0.2989, 0.587, 0.114])), 3), [size * size]);
  });
  const v = t.dataSync();
  tf.dispose(t);
  const scale = Math.max(...v) > 1.5 ? 1 : 255;
  const png = new PNG({ width: size, height: size });
  for (let i = 0; i < size * size; i++) {
    const g = Math.max(0, Math.min(255, Math.round(v[i] * scale)));
    png.data[4 * i] = png.data[4 * i + 1] = png.data[4 * i + 2] = g;
    png.data[4 * i + 3] = 255;
  }
  const out = path.join(process.env.CLASSIFY_CROPS, path.basename(file).replace(/\.png$/, '') + '.crop.png');
  fs.writeFileSync(out, PNG.sync.write(png));
}

async function main() {
  tf.io.registerLoadRouter(fileHandler);
  const files = process.argv.slice(2);
  if (files.length === 0) {
    console.error('usage: node classify.js IMAGE.png [...]');
    process.exit(2);
  }
  wasm.setWasmPaths(path.join(wasmDir, 'dist') + path.sep);
  const human = new H.Human({
    backend: 'wasm',
    wasmPath: path.join(wasmDir, 'dist') + path.sep,
    modelBasePath: 'file://' + path.join(pkg, 'models') + path.sep,
    debug: false,
    // Still images, each on its own: no result caching between inputs.
    cacheSensitivity: 0,
    body: { enabled: false }, hand: { enabled: false }, object: { enabled: false },
    gesture: { enabled: false }, segmentation: { enabled: false },
    face: {
      enabled: true,
      detector: { return: !!process.env.CLASSIFY_CROPS, rotation: false, maxDetected: 1, minConfidence: 0.2, skipFrames: 0, skipTime: 0 },
      mesh: { enabled: true, skipFrames: 0, skipTime: 0 }, iris: { enabled: false }, description: { enabled: false },
      antispoof: { enabled: false }, liveness: { enabled: false },
      emotion: { enabled: true, minConfidence: 0.0, skipFrames: 0, skipTime: 0 },
    },
  });
  await human.load();
  let bad = 0;
  for (const f of files) {
    const t = readRgbTensorOrReport(tf, f);
    if (!t) {
      bad++;
      continue;
    }
    const res = await human.detect(t);
    tf.dispose(t);
    const face = res.face && res.face[0];
    if (process.env.CLASSIFY_CROPS && face && face.tensor) writeCrop(face.tensor, f);
    if (!face || !face.emotion || face.emotion.length === 0) {
      console.log(`${f}\tnoface`);
      continue;
    }
    const em = face.emotion.slice().sort((a, b) => b.score - a.score);
    const all = em.map((e) => `${e.emotion}=${e.score.toFixed(2)}`).join(',');
    console.log(`${f}\t${em[0].emotion}\t${em[0].score.toFixed(2)}\t${all}`);
  }
  process.exit(bad ? 1 : 0);
}
main().catch((e) => { console.error(`classify.js: ${e.stack || e}`); process.exit(1); });
