// The base the editor's custom elements share: an open shadow root stamped from a template,
// lookups inside it, and events that bubble out of it. Kept tiny: no rendering or state.

/** A <template> parsed once from HTML text, for ``Component``'s constructor. */
export function html(text) {
  const template = document.createElement("template");
  template.innerHTML = text;
  return template;
}

export class Component extends HTMLElement {
  /** ``template``: the element's shadow DOM (from ``html``), cloned into an open shadow root
   * (open so scripts and tests can look inside). */
  constructor(template) {
    super();
    this.attachShadow({ mode: "open" }).append(template.content.cloneNode(true));
  }

  /** The first element in the shadow root that matches ``selector``. */
  $(selector) {
    return this.shadowRoot.querySelector(selector);
  }

  /** Dispatch ``name`` with ``detail`` from this element; it bubbles and crosses shadow roots,
   * so the app can listen on any ancestor. */
  emit(name, detail) {
    this.dispatchEvent(new CustomEvent(name, { detail, bubbles: true, composed: true }));
  }
}
