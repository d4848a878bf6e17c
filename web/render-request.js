// The editor's view settings <-> the /api/render request body (docs/DESIGN.md). No DOM.
//
// The defaults are the server's (GET /api/render/defaults, declared once in renderer/render/params.py);
// the editor only adds the choices below, which are its own and not the API's.

import { toDocument } from "./ramp-math.js";

/** What the editor deliberately does differently from an API call's defaults. */
export const EDITOR_CHOICES = Object.freeze({
  mesh: "torus",
  // A mid grey, so that black lines and white highlights both show against it.
  background: "#3a3d42",
  // Creases on a smooth mesh are noise while shaping a ramp; one click turns them on.
  crease: false,
});

export const OUTLINE_KINDS = ["silhouette", "crease", "material", "boundary"];
export const UP_AXES = ["auto", "y", "z"];
/** view: the light turns with the camera; world: it stays with the mesh as the camera orbits. */
export const LIGHT_SPACES = ["view", "world"];

/** The default view, set once from the server's defaults (``useDefaults``) before the editor
 * starts; a live binding, so every module sees it. */
export let DEFAULT_VIEW = null;

const rad = (d) => (d * Math.PI) / 180;
const deg = (r) => (r * 180) / Math.PI;
const round = (x, k = 1e4) => Math.round(x * k) / k;

/** The inverse of ``lightDirection``: a direction -> whole-degree azimuth and elevation. */
export function lightAngles([x, y, z]) {
  const len = Math.hypot(x, y, z) || 1;
  return { azimuth: Math.round(deg(Math.atan2(x, z))), elevation: Math.round(deg(Math.asin(y / len))) };
}

/** The editor's view from ``GET /api/render/defaults`` ({request, parts_on}). */
export function viewFromDefaults({ request: d, parts_on: partsOn }) {
  const outline = { color: d.outline.silhouette?.color ?? "#000000" };
  for (const kind of OUTLINE_KINDS) {
    const line = d.outline[kind] ?? partsOn[`outline.${kind}`];
    outline[kind] = { on: d.outline[kind] != null, width: line.width };
    if (line.angle !== undefined) outline[kind].angle = line.angle;
  }
  if (!EDITOR_CHOICES.crease) outline.crease.on = false;
  return {
    mesh: EDITOR_CHOICES.mesh,
    light: { ...lightAngles(d.light.direction), space: d.light.space },
    camera: { yaw: d.camera.yaw, pitch: d.camera.pitch, zoom: d.camera.zoom, up: d.camera.up },
    outline,
    background: EDITOR_CHOICES.background,
    baseColor: d.base_color, // a "#rrggbb" override of the surface colour, or null for the mesh's own
    shading: d.shading,
    mapping: d.mapping,
    style: d.style, // {kind, ...options}: the look (cel, halftone, hatching, ...)
  };
}

export function useDefaults(defaults) {
  DEFAULT_VIEW = Object.freeze(viewFromDefaults(defaults));
  return DEFAULT_VIEW;
}

/** Azimuth/elevation in degrees -> a unit direction towards the light, view space: azimuth 0
 * is straight at the viewer (+z), positive azimuth to the right (+x), elevation up (+y) —
 * the convention renderer/render/scene.py uses for the same two angles. */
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

/** Frames during a drag are drafts drawn at half the preview's resolution (the same
 * picture: outlines and patterns keep their size on screen), which the browser scales up: a
 * quarter of the pixels to draw, encode and send, so the view keeps up with the pointer (the
 * release asks for the full frame). */
export const DRAFT_RESOLUTION = 0.5;

export function draftRequest(ramp, view, size) {
  return { ...renderRequest(ramp, view, size), quality: "draft", resolution: DRAFT_RESOLUTION };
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
    // The server's fastest encoding of a cel preview (unfiltered PNG at deflate level 1:
    // 3 ms at 576×728, where lossless WebP at its fastest takes 8 ms).
    format: "png",
    background: view.background,
    shading: view.shading,
    mapping: view.mapping,
    light: { azimuth: view.light.azimuth, elevation: view.light.elevation,
             space: LIGHT_SPACES.includes(view.light.space) ? view.light.space : "view" },
    camera: { yaw: view.camera.yaw, pitch: view.camera.pitch, zoom: view.camera.zoom,
              up: UP_AXES.includes(view.camera.up) ? view.camera.up : "auto" },
    outline,
  };
  if (view.baseColor) body.base_color = view.baseColor;
  if (view.style) body.style = view.style;
  return body;
}
