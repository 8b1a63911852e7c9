/// <reference types="vitest/config" />
import { defineConfig } from 'vite';

// `npm run dev` proxies the API to a console started with `feedtrack serve`.
export default defineConfig({
  build: { outDir: 'dist', emptyOutDir: true, target: 'es2022', chunkSizeWarningLimit: 900 },
  server: {
    proxy: {
      '/api': { target: 'http://127.0.0.1:8080', ws: true },
      '/metrics': 'http://127.0.0.1:8080',
    },
  },
  // `npm run test:unit`: the pure modules' tests beside them, in node (no DOM); the
  // browser tests in tests/ are node's test runner's.
  test: { include: ['src/**/*.test.ts'], environment: 'node' },
});
