// History: the runs list (#/history), one run (#/runs/ID), and compare (#/compare/ID,ID,…).

export { createHistoryPage } from './list';
export { createRunPage } from './run';
export { createComparePage } from './compare';
