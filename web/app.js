// Entry: creates the store, installs each feature in web/features/ and routes store changes to them in one fixed order.

import "./components/color-picker.js";
import "./components/light-widget.js";
import "./components/mesh-picker.js";
import "./components/ramp-editor.js";
import "./components/render-view.js";
import "./components/texel-strip.js";
import * as compare from "./features/compare.js";
import * as exportPanel from "./features/export-panel.js";
import * as files from "./features/files.js";
import * as generator from "./features/generator.js";
import * as library from "./features/library.js";
import * as meshes from "./features/meshes.js";
import * as persistence from "./features/persistence.js";
import * as presets from "./features/presets.js";
import * as preview from "./features/preview.js";
import * as rampPanel from "./features/ramp-panel.js";
import * as strip from "./features/strip.js";
import * as styles from "./features/styles.js";
import * as viewControls from "./features/view-controls.js";
import { api } from "./api.js";
import { useDefaults } from "./render-request.js";
import { createStore } from "./store.js";

// The server's render defaults come first: the view, saved or new, is laid over them.
useDefaults(await api.renderDefaults());

const store = createStore(persistence.initialState());
const session = persistence.install(store);

const ramp = rampPanel.install(store);
generator.install(store);
const table = strip.install(store);
const image = preview.install(store);
const controls = viewControls.install(store);
const looks = styles.install(store);
const meshList = meshes.install(store);
const presetMenu = presets.install(store);
files.install(store, { uploadMesh: meshList.upload });
compare.install(store, { presets: presetMenu });
const exporter = exportPanel.install(store);
const saved = library.install(store, { persist: session.persist });

store.subscribe((state, change) => {
  if (change.ramp || change.selection || change.other) ramp.render(state);
  if (change.ramp || change.other) saved.render(state);
  if (change.view) {
    controls.render(state);
    meshList.render(state);
    looks.render(state);
  }
  if (change.ramp) {
    table.schedule();
    image.schedule();
  } else if (change.view) {
    image.schedule();
  }
  if (change.ramp || change.view || change.other) session.persistSoon();
});

// ---------------------------------------------------------------- start

await saved.openFromUrl();
ramp.render(store.get());
saved.render(store.get());
controls.render(store.get());
meshList.render(store.get());
table.schedule();
Promise.all([meshList.load(), presetMenu.load(), saved.load(), exporter.load(), looks.load()]).then(() => {
  image.schedule();
  document.documentElement.dataset.ready = "true";
});

/** Nothing left to do: no sample or render in flight or waiting, and the strip and the preview
 * have answered for the current ramp and view at the preview's current size. */
const settled = () => table.settled() && image.settled();

// For tests and the console: the store and whether the editor has settled, nothing else.
window.shadeTable = { store, settled };
