// The one module that imports the npm package (fourier-hand-flow, through www/index.html's import
// map: www/pkg/ is the package as scripts/build-wasm.sh builds it) and re-exports what the page
// uses. The demo is a client of the package: nothing here reaches into the wasm bindings but the
// package's own `wasm` export (templateVertexCount, templateTriangles: the template's sizes).
export * as fhf from 'fourier-hand-flow';
export { init, wasm, fit, fitSync, loadFlowModels, createTracker, createStream, createRenderer, isSoftwareGl, HandFlow, DisplayClock, MAX_LEAD } from 'fourier-hand-flow';
