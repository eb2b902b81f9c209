// The RGB pixels of a PNG as an int32 HxWx3 tensor of `tf` (the caller's
// tfjs), for the classifiers (classify.js, classify-faceapi.js). Throws with
// the file named when it cannot be read as a PNG.
const fs = require('fs');
const { PNG } = require('pngjs');

function readRgbTensor(tf, file) {
  let png;
  try {
    png = PNG.sync.read(fs.readFileSync(file));
  } catch (e) {
    throw new Error(`${file}: cannot read as PNG: ${e.message}`);
  }
  const rgb = new Int32Array(png.width * png.height * 3);
  for (let i = 0, j = 0; i < png.data.length; i += 4) {
    rgb[j++] = png.data[i]; rgb[j++] = png.data[i + 1]; rgb[j++] = png.data[i + 2];
  }
  return tf.tensor3d(rgb, [png.height, png.width, 3], 'int32');
}

// The same, or null after writing why to stderr (the caller counts it).
function readRgbTensorOrReport(tf, file) {
  try {
    return readRgbTensor(tf, file);
  } catch (e) {
    console.error(e.message);
    return null;
  }
}

module.exports = { readRgbTensorOrReport };
