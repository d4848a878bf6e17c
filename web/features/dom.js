// The shared DOM lookup helper, separate so no feature redefines it.

export const $ = (sel) => document.querySelector(sel);
