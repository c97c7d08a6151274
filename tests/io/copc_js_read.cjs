// copc_js_read.cjs FILE: a manual check, not a test: npm copc@0.0.8 (copc.js) opens a COPC
// file, walks its hierarchy from the root page (and the pages it points to), decodes every
// node (with laz-perf) and prints one JSON line: the header's points, the nodes, the points their entries list and
// decode to, the points outside their node's cube, the spacing, the GPS range and the format.
// tools/fetch-data.sh does not install copc (only laz-perf, for the tests); with copc in
// NODE_PATH: NODE_PATH=.cache/npm/node_modules node tests/io/copc_js_read.cjs out.copc.laz
// (docs/io-lod.md "COPC out" has what it said of our files).
'use strict';
const fs = require('fs');
const { Copc } = require('copc');
async function main() {
  const path = process.argv[2];
  const bytes = fs.readFileSync(path);
  const get = async (b, e) => new Uint8Array(bytes.buffer, bytes.byteOffset + b, Math.min(e, bytes.length) - b);
  const copc = await Copc.create(get);
  // Every page: the root's, then those its entries point to, and theirs.
  const nodes = {};
  let pages = 0;
  for (const todo = [copc.info.rootHierarchyPage]; todo.length; ++pages) {
    const sub = await Copc.loadHierarchyPage(get, todo.pop());
    Object.assign(nodes, sub.nodes);
    todo.push(...Object.values(sub.pages));
  }
  let points = 0, decoded = 0, outside = 0, n = 0;
  const [x0, y0, z0, x1, y1, z1] = copc.info.cube;
  for (const [key, node] of Object.entries(nodes)) {
    const [d, x, y, z] = key.split('-').map(Number);
    const edge = (x1 - x0) / 2 ** d;
    const view = await Copc.loadPointDataView(get, copc, node);
    const gx = view.getter('X'), gy = view.getter('Y'), gz = view.getter('Z');
    for (let i = 0; i < view.pointCount; ++i) {
      const p = [gx(i), gy(i), gz(i)], lo = [x0 + x * edge, y0 + y * edge, z0 + z * edge];
      for (let k = 0; k < 3; ++k) if (p[k] < lo[k] - 1e-6 * edge || p[k] > lo[k] + edge * (1 + 1e-6)) { ++outside; break; }
    }
    points += node.pointCount; decoded += view.pointCount; ++n;
  }
  console.log(JSON.stringify({ header_points: copc.header.pointCount, nodes: n, pages,
    points, decoded, outside, spacing: copc.info.spacing, gps: copc.info.gpsTimeRange, format: copc.header.pointDataRecordFormat }));
}
main().catch((e) => { console.log(JSON.stringify({ error: String(e) })); process.exitCode = 1; });
