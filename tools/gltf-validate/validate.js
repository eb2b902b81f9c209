// Validates a glTF / GLB file with the Khronos glTF validator (npm gltf-validator):
// node validate.js FILE.glb; exit 0 when it reports no error.
const validator = require('gltf-validator');
const fs = require('fs');
const data = new Uint8Array(fs.readFileSync(process.argv[2]));
validator.validateBytes(data).then(r => {
  console.log(JSON.stringify({errors: r.issues.numErrors, warnings: r.issues.numWarnings, infos: r.issues.numInfos, messages: r.issues.messages.slice(0, 8).map(m => m.code + ' ' + m.message + ' ' + m.pointer)}, null, 1));
  process.exit(r.issues.numErrors ? 1 : 0);
}).catch(e => { console.error(e); process.exit(2); });
