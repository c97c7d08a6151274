// laz_perf_read.cjs FILE: a second reading of a LAZ file for the tests, by npm laz-perf@0.0.7
// (WASM; tools/fetch-data.sh installs it into .cache/npm, found through NODE_PATH): prints one
// JSON line with the file's point format, record length, point count and the sha256 of its
// point records in file order, or {"error": ...}. One file a process: laz-perf's WASM aborts
// the process on a file it cannot read. Used by tests/io/las_write_test.cpp.
'use strict';
const fs = require('fs');
const crypto = require('crypto');
const { createLazPerf } = require('laz-perf');

async function main() {
  const path = process.argv[2];
  if (!path || process.argv.length !== 3) {
    console.error('usage: laz_perf_read.cjs FILE');
    process.exit(2);
  }
  const lp = await createLazPerf();
  const bytes = fs.readFileSync(path);
  const file = lp._malloc(bytes.byteLength);
  lp.HEAPU8.set(bytes, file);
  const reader = new lp.LASZip();
  try {
    reader.open(file, bytes.byteLength);
    const count = reader.getCount(), length = reader.getPointLength();
    const record = lp._malloc(length);
    const hash = crypto.createHash('sha256');
    for (let i = 0; i < count; ++i) {
      reader.getPoint(record);
      hash.update(lp.HEAPU8.subarray(record, record + length));
    }
    lp._free(record);
    console.log(JSON.stringify({ fmt: reader.getPointFormat(), len: length, n: count, sha256: hash.digest('hex') }));
  } catch (e) {
    console.log(JSON.stringify({ error: String(e) }));
    process.exitCode = 1;
  } finally {
    reader.delete();
    lp._free(file);
  }
}

main();
