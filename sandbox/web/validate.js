// node validate.js FILE.glb|FILE.gltf ...: the Khronos glTF validator (the pinned npm
// gltf-validator) on each file. Prints one line per file (errors, warnings, infos, hints, and
// every error and warning with its pointer); exits 1 when any file has an error or a warning.
'use strict';
const fs = require('fs');
const path = require('path');
const validator = require('gltf-validator');

async function validate(file) {
    const bytes = fs.readFileSync(file);
    const report = await validator.validateBytes(new Uint8Array(bytes), {
        uri: path.basename(file),
        maxIssues: 0,  // every issue
        externalResourceFunction: (uri) => new Promise((resolve, reject) => {
            fs.readFile(path.resolve(path.dirname(file), decodeURIComponent(uri)), (error, data) =>
                error ? reject(error.toString()) : resolve(new Uint8Array(data)));
        }),
    });
    const issues = report.issues;
    console.log(`${file}: ${issues.numErrors} errors, ${issues.numWarnings} warnings, ${issues.numInfos} infos, ` +
                `${issues.numHints} hints (gltf-validator ${report.validatorVersion})`);
    for (const message of issues.messages)
        if (message.severity <= 1)
            console.log(`  ${message.severity === 0 ? 'error' : 'warning'} ${message.code} at ${message.pointer}: ${message.message}`);
    return issues.numErrors === 0 && issues.numWarnings === 0;
}

(async () => {
    const files = process.argv.slice(2);
    if (files.length === 0) {
        console.error('usage: node validate.js FILE.glb|FILE.gltf ...');
        process.exit(2);
    }
    let ok = true;
    for (const file of files) {
        try {
            ok = (await validate(file)) && ok;
        } catch (error) {
            console.log(`${file}: the validator could not read it: ${error}`);
            ok = false;
        }
    }
    process.exit(ok ? 0 : 1);
})();
