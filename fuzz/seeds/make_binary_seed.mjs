// Writes fuzz/seeds/flow_json/with_vertices.fhfb: the JSON seed with_vertices.json in the binary form
// (HandFlow.toBytes, crate::flow_binary), so the flow_json fuzz target starts from a valid binary flow too.
// Needs pkg/ (WASM_PROFILE=wasm-dev bash scripts/build-package.sh). Run: node fuzz/seeds/make_binary_seed.mjs
// (the dictionary fuzz/dicts/json.dict has the magic "FHFB" too)
import fs from 'node:fs';
import { init, wasm } from '../../pkg/index.js';

await init();
const dir = new URL('./flow_json/', import.meta.url);
const flow = wasm.HandFlow.fromJson(fs.readFileSync(new URL('with_vertices.json', dir), 'utf8'));
fs.writeFileSync(new URL('with_vertices.fhfb', dir), flow.toBytes());
flow.free();
