// Inspector view controls and preview gestures (light, camera, outlines, surface), separate as the only code that edits the view.

import { clamp } from "../ramp-math.js";
import { OUTLINE_KINDS, wrapDegrees } from "../render-request.js";
import { $ } from "./dom.js";
import { patchView } from "./view-state.js";

export function install(store) {
  const el = {
    view: $("#view"),
    lightAz: $("#light-az"),
    lightEl: $("#light-el"),
    lightSpace: $("#light-space"),
    lightWidget: $("#light-widget"),
    camYaw: $("#cam-yaw"),
    camPitch: $("#cam-pitch"),
    camZoom: $("#cam-zoom"),
    camUp: $("#cam-up"),
    creaseAngle: $("#ol-crease-a"),
    olColor: $("#ol-color"),
    outlineError: $("#outline-error"),
    baseOn: $("#base-on"),
    baseColor: $("#base-color"),
    background: $("#background"),
    mapping: $("#mapping"),
    shading: $("#shading"),
  };
  const patch = (fn) => patchView(store, fn);

  function render({ view }) {
    const setRange = (input, value, fmt = (v) => `${Math.round(v)}°`) => {
      if (document.activeElement !== input) input.value = String(value);
      input.nextElementSibling.textContent = fmt(value);
    };
    setRange(el.lightAz, view.light.azimuth);
    setRange(el.lightEl, view.light.elevation);
    el.lightSpace.value = view.light.space;
    el.lightWidget.value = view.light;
    setRange(el.camYaw, view.camera.yaw);
    setRange(el.camPitch, view.camera.pitch);
    setRange(el.camZoom, view.camera.zoom, (v) => `${Number(v).toFixed(2)}×`);
    el.camUp.value = view.camera.up || "auto";
    for (const k of OUTLINE_KINDS) {
      $(`#ol-${k}`).checked = view.outline[k].on;
      const w = $(`#ol-${k}-w`);
      if (document.activeElement !== w) w.value = String(view.outline[k].width);
      w.disabled = !view.outline[k].on;
    }
    el.creaseAngle.value = String(view.outline.crease.angle);
    el.creaseAngle.disabled = !view.outline.crease.on;
    el.olColor.value = view.outline.color;
    el.baseOn.checked = !!view.baseColor;
    el.baseColor.value = view.baseColor || "#ffffff";
    el.baseColor.disabled = !view.baseColor;
    el.background.value = view.background;
    el.mapping.value = view.mapping;
    el.shading.value = view.shading;
  }

  el.lightAz.addEventListener("input", () => patch((v) => (v.light.azimuth = Number(el.lightAz.value))));
  el.lightEl.addEventListener("input", () => patch((v) => (v.light.elevation = Number(el.lightEl.value))));
  el.lightSpace.addEventListener("change", () => patch((v) => (v.light.space = el.lightSpace.value)));
  el.lightWidget.addEventListener("light-aim", (e) => {
    const { azimuth, elevation } = e.detail;
    patch((v) => {
      v.light.azimuth = wrapDegrees(azimuth);
      v.light.elevation = clamp(elevation, -90, 90);
    });
  });
  el.camYaw.addEventListener("input", () => patch((v) => (v.camera.yaw = Number(el.camYaw.value))));
  el.camPitch.addEventListener("input", () => patch((v) => (v.camera.pitch = Number(el.camPitch.value))));
  el.camZoom.addEventListener("input", () => patch((v) => (v.camera.zoom = Number(el.camZoom.value))));
  el.camUp.addEventListener("change", () => patch((v) => (v.camera.up = el.camUp.value)));
  for (const k of OUTLINE_KINDS) {
    $(`#ol-${k}`).addEventListener("change", (e) => patch((v) => (v.outline[k].on = e.target.checked)));
    $(`#ol-${k}-w`).addEventListener("change", (e) => {
      const w = Number(e.target.value);
      if (!(w > 0 && w <= 64)) {
        el.outlineError.textContent = "Line widths are pixels, above 0 and at most 64";
        return;
      }
      el.outlineError.textContent = "";
      patch((v) => (v.outline[k].width = w));
    });
  }
  el.creaseAngle.addEventListener("change", (e) => {
    const a = clamp(Number(e.target.value) || 40, 1, 179);
    patch((v) => (v.outline.crease.angle = a));
  });
  el.olColor.addEventListener("input", () => patch((v) => (v.outline.color = el.olColor.value)));
  el.baseOn.addEventListener("change", () => patch((v) => (v.baseColor = el.baseOn.checked ? el.baseColor.value : null)));
  el.baseColor.addEventListener("input", () => patch((v) => (v.baseColor = el.baseColor.value)));
  el.background.addEventListener("input", () => patch((v) => (v.background = el.background.value)));
  el.mapping.addEventListener("change", () => patch((v) => (v.mapping = el.mapping.value)));
  el.shading.addEventListener("change", () => patch((v) => (v.shading = el.shading.value)));

  el.view.addEventListener("orbit", (e) => {
    const { dyaw, dpitch } = e.detail;
    if (!dyaw && !dpitch) return;
    patch((v) => {
      v.camera.yaw = Math.round(wrapDegrees(v.camera.yaw + dyaw) * 10) / 10;
      v.camera.pitch = Math.round(clamp(v.camera.pitch + dpitch, -89, 89) * 10) / 10;
    });
  });
  el.view.addEventListener("light-drag", (e) => {
    const { dazimuth, delevation } = e.detail;
    if (!dazimuth && !delevation) return;
    patch((v) => {
      v.light.azimuth = Math.round(wrapDegrees(v.light.azimuth + dazimuth));
      v.light.elevation = Math.round(clamp(v.light.elevation + delevation, -90, 90));
    });
  });
  el.view.addEventListener("zoom", (e) => {
    patch((v) => (v.camera.zoom = Math.round(clamp(v.camera.zoom * e.detail.factor, 0.25, 4) * 100) / 100));
  });

  return { render };
}
