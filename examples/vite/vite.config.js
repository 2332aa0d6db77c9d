// Only the dev server (`vite`) needs this: dependency pre-bundling would move the package's module
// away from its wasm/, models/ and worker.js (the pre-bundled copy then fetches index.html as its
// wasm). `vite build` works without any configuration.
export default {
  optimizeDeps: { exclude: ['fourier-hand-flow'] },
};
