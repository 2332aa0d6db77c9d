// What the examples' pages add to the browser's globals for their tests (window.__example,
// window.__vite) and what Vite adds to import.meta (env): declared for tsconfig.examples.json.
export {};
declare global {
  interface Window {
    __example: Record<string, unknown>;
    __vite: Record<string, unknown>;
  }
  interface ImportMeta {
    readonly env: { readonly BASE_URL: string; readonly [key: string]: unknown };
  }
}
