// The editor's view settings -> the /api/render request body (DESIGN.md §5). No DOM.

import { toDocument } from "./ramp-math.js";

export const DEFAULT_VIEW = Object.freeze({
  mesh: "torus",
  light: { azimuth: 39, elevation: 37 }, // ≈ the default direction [0.5, 0.6, 0.62], view space
  camera: { yaw: 30, pitch: 20, zoom: 1, up: "auto" }, // up: "auto" (z for STL, y otherwise) | "y" | "z"
  outline: {
    silhouette: { on: true, width: 2 },
    crease: { on: false, width: 1, angle: 40 },
    material: { on: true, width: 1 },
    boundary: { on: false, width: 1 },
    color: "#000000",
  },
  background: "#3a3d42",
  baseColor: null, // a "#rrggbb" override of the surface colour, or null for the mesh's own
  shading: "pixel",
  mapping: "clamped",
});

export const OUTLINE_KINDS = ["silhouette", "crease", "material", "boundary"];
export const UP_AXES = ["auto", "y", "z"];

const rad = (d) => (d * Math.PI) / 180;
const round = (x, k = 1e4) => Math.round(x * k) / k;

/** Azimuth/elevation in degrees -> a unit direction towards the light, view space: azimuth 0
 * is straight at the viewer (+z), positive azimuth to the right (+x), elevation up (+y) —
 * the convention renderer/scene.py uses for the same two angles. */
export function lightDirection(azimuth, elevation) {
  const a = rad(azimuth);
  const e = rad(elevation);
  return [round(Math.cos(e) * Math.sin(a)), round(Math.sin(e)), round(Math.cos(e) * Math.cos(a))];
}

/** Wrap an angle into (-180, 180]. */
export function wrapDegrees(d) {
  let x = ((((d + 180) % 360) + 360) % 360) - 180;
  if (x === -180) x = 180;
  return x;
}

/** Preview size: the element's box in device pixels (so the image fills it), each side a
 * multiple of 8, the longer side capped at ``max`` to keep software rendering interactive. */
export function previewSize(width, height, dpr = 1, max = 768) {
  const scale = Math.min(dpr, 2);
  let w = Math.max(64, width * scale);
  let h = Math.max(64, height * scale);
  const k = Math.min(1, max / Math.max(w, h));
  w = Math.max(64, Math.floor((w * k) / 8) * 8);
  h = Math.max(64, Math.floor((h * k) / 8) * 8);
  return [w, h];
}

export function renderRequest(ramp, view, size) {
  // Every kind is named: an absent one would get the server's default (crease is on there).
  const outline = {};
  for (const kind of OUTLINE_KINDS) {
    const o = view.outline[kind];
    if (!o?.on) {
      outline[kind] = false;
      continue;
    }
    outline[kind] = { width: o.width, color: view.outline.color };
    if (kind === "crease") outline[kind].angle = o.angle;
  }
  const body = {
    mesh: view.mesh,
    ramp: toDocument(ramp),
    size,
    format: "png",
    background: view.background,
    shading: view.shading,
    mapping: view.mapping,
    light: { azimuth: view.light.azimuth, elevation: view.light.elevation, space: "view" },
    camera: { yaw: view.camera.yaw, pitch: view.camera.pitch, zoom: view.camera.zoom,
              up: UP_AXES.includes(view.camera.up) ? view.camera.up : "auto" },
    outline,
  };
  if (view.baseColor) body.base_color = view.baseColor;
  return body;
}
