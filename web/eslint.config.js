// ESLint for the dashboard: the recommended rules, typescript-eslint's type-aware ones on
// src/ (a promise left unhandled is a click that fails silently), and a ban on HTML
// strings that keeps one DOM style (`h` in src/dom.ts). Formatting is prettier's.

import js from '@eslint/js';
import { defineConfig } from 'eslint/config';
import globals from 'globals';
import tseslint from 'typescript-eslint';

const html = { message: 'build elements with h() from src/dom.ts' };

export default defineConfig(
  { ignores: ['dist/', 'test-results/', 'src/api-schema.d.ts'] },
  js.configs.recommended,
  {
    files: ['src/**/*.ts'],
    extends: [tseslint.configs.recommendedTypeChecked],
    languageOptions: { parserOptions: { projectService: true, tsconfigRootDir: import.meta.dirname } },
    rules: {
      'no-restricted-properties': [
        'error',
        { property: 'innerHTML', ...html },
        { property: 'outerHTML', ...html },
        { property: 'insertAdjacentHTML', ...html },
      ],
    },
  },
  {
    // Node scripts and tests; their page.evaluate callbacks run in the browser.
    files: ['**/*.mjs', '**/*.js'],
    languageOptions: { globals: { ...globals.node, ...globals.browser } },
    // `const { current: _, ...rest } = doc` is how a test drops a key.
    rules: { 'no-unused-vars': ['error', { ignoreRestSiblings: true }] },
  },
);
