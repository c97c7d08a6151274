// copc_js_read.cjs FILE: a second reading of a COPC file for the tests, by npm copc@0.0.8 (the
// COPC reader of copc.js, which decodes with npm laz-perf; tools/fetch-data.sh installs both into
// .cache/npm, found through NODE_PATH). It reads the file as a COPC client does: the header, the
// info VLR, every hierarchy page from the root page down, and each node's chunk on its own. It
// prints one JSON line: the info VLR's cube and spacing, the pages and nodes (with points) read,
// the points summed over the nodes, the header's count, the points that lie outside their
// node's cube (key d-x-y-z: edge = the cube's / 2^d), and the sha256 of the nodes' point
// records taken in file order (by chunk offset), which is the sha256 of the file's records as a
// plain LAZ reader (tests/io/laz_perf_read.cjs) sees them; or {"error": ...}. One file a process
// (laz-perf's WASM aborts the process on a file it cannot read). Used by
// tests/io/copc_write_test.cpp; by hand: NODE_PATH=.cache/npm/node_modules node
// tests/io/copc_js_read.cjs FILE.
'use strict';
const crypto = require('crypto');
const { Copc, Las } = require('copc');
const { createLazPerf } = require('laz-perf');

async function main() {
  const path = process.argv[2];
  if (!path || process.argv.length !== 3) {
    console.error('usage: copc_js_read.cjs FILE');
    process.exit(2);
  }
  try {
    const lazPerf = await createLazPerf();
    const copc = await Copc.create(path);
    const nodes = [];
    const pending = [copc.info.rootHierarchyPage];
    let pages = 0;
    while (pending.length > 0) {
      const page = pending.pop();
      const subtree = await Copc.loadHierarchyPage(path, page);
      ++pages;
      for (const [key, node] of Object.entries(subtree.nodes))
        if (node && node.pointCount > 0) nodes.push({ key, ...node });
      for (const child of Object.values(subtree.pages)) if (child) pending.push(child);
    }
    nodes.sort((a, b) => a.pointDataOffset - b.pointDataOffset);
    const hash = crypto.createHash('sha256');
    const [x0, y0, z0, x1] = copc.info.cube;
    let points = 0, outside = 0;
    for (const node of nodes) {
      const records = await Copc.loadPointDataBuffer(path, copc.header, node, lazPerf);
      if (records.byteLength !== node.pointCount * copc.header.pointDataRecordLength)
        throw new Error(`node ${node.key}: ${records.byteLength} bytes decoded for ${node.pointCount} points`);
      hash.update(records);
      points += node.pointCount;
      const [d, kx, ky, kz] = node.key.split('-').map(Number);
      const edge = (x1 - x0) / 2 ** d, lo = [x0 + kx * edge, y0 + ky * edge, z0 + kz * edge];
      const view = Las.View.create(records, copc.header, copc.eb, ['X', 'Y', 'Z']);
      const get = [view.getter('X'), view.getter('Y'), view.getter('Z')];
      for (let i = 0; i < view.pointCount; ++i)
        for (let k = 0; k < 3; ++k) {
          const v = get[k](i);
          if (v < lo[k] - 1e-6 * edge || v > lo[k] + edge * (1 + 1e-6)) { ++outside; break; }
        }
    }
    console.log(JSON.stringify({
      fmt: copc.header.pointDataRecordFormat,
      len: copc.header.pointDataRecordLength,
      n: copc.header.pointCount,
      cube: copc.info.cube,
      spacing: copc.info.spacing,
      pages,
      nodes: nodes.length,
      points,
      outside,
      sha256: hash.digest('hex'),
    }));
  } catch (e) {
    console.log(JSON.stringify({ error: String(e && e.message ? e.message : e) }));
    process.exitCode = 1;
  }
}

main();
