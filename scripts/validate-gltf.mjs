#!/usr/bin/env node
// Validate glTF files with the Khronos glTF Validator (npm gltf-validator),
// their external files (buffers, images) read from beside them. Prints each
// file's counts and its errors; exits non-zero if any file has an error.
//
// Usage: node scripts/validate-gltf.mjs FILE.gltf...   (with gltf-validator
// installed where Node finds it, e.g. NODE_PATH=$PREFIX/node_modules)
import { createRequire } from "node:module";
import { readFile } from "node:fs/promises";
import path from "node:path";

const require = createRequire(import.meta.url);
const validator = require("gltf-validator");

let failed = false;
for (const file of process.argv.slice(2)) {
  const bytes = await readFile(file);
  const report = await validator.validateBytes(new Uint8Array(bytes), {
    uri: path.basename(file),
    externalResourceFunction: (uri) =>
      readFile(path.resolve(path.dirname(file), decodeURIComponent(uri))),
  });
  const { numErrors, numWarnings, numInfos } = report.issues;
  console.log(`${file}: glTF Validator ${report.validatorVersion}: ${numErrors} errors, ${numWarnings} warnings, ${numInfos} infos`);
  for (const m of report.issues.messages) {
    if (m.severity <= 1) {
      console.log(`  ${m.severity === 0 ? "error" : "warning"} ${m.code} at ${m.pointer ?? ""}: ${m.message}`);
    }
  }
  failed ||= numErrors > 0;
}
process.exit(failed ? 1 : 0);
