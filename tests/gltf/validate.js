// Validate glTF files with the Khronos validator; print one JSON report line per file.
// usage: node validate.js FILE...   (gltf-validator resolved from NODE_PATH)
const fs = require("fs");
const validator = require("gltf-validator");

async function main(files) {
  for (const file of files) {
    const report = await validator.validateBytes(new Uint8Array(fs.readFileSync(file)), {
      uri: file,
      maxIssues: 200,
      externalResourceFunction: () => Promise.reject(new Error("external resources are not allowed")),
    });
    console.log(JSON.stringify({ file, validator: report.validatorVersion, issues: report.issues }));
  }
}

main(process.argv.slice(2)).catch((error) => {
  console.error(String(error));
  process.exit(1);
});
