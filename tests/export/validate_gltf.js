// Runs the Khronos glTF validator (npm gltf-validator) on each file named on the command line
// and prints one JSON line per file: {file, errors, warnings, infos, hints, messages}.
// Usage: node validate_gltf.js VALIDATOR_DIR FILE...   (VALIDATOR_DIR: where node_modules is)
'use strict';
const fs = require('fs');
const path = require('path');
const validator = require(path.join(process.argv[2], 'node_modules', 'gltf-validator'));

async function main() {
  for (const file of process.argv.slice(3)) {
    const report = await validator.validateBytes(new Uint8Array(fs.readFileSync(file)), {
      uri: path.basename(file),
      maxIssues: 0,
      externalResourceFunction: () => Promise.reject(new Error('no external resources expected')),
    });
    const i = report.issues;
    console.log(JSON.stringify({
      file, errors: i.numErrors, warnings: i.numWarnings, infos: i.numInfos, hints: i.numHints,
      messages: i.messages.filter((m) => m.severity <= 1).slice(0, 10).map((m) => `${m.code} ${m.pointer || ''}: ${m.message}`),
      info: i.messages.filter((m) => m.severity > 1).slice(0, 5).map((m) => `${m.code}: ${m.message}`),
    }));
  }
}
main().catch((e) => { console.error(String(e)); process.exit(2); });
