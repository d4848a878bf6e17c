// The HTTP API of docs/DESIGN.md §5, as the editor uses it. Paths are relative to the page's
// directory ("api/..."), so the editor works when the app is mounted under a prefix.

export class ApiError extends Error {
  constructor({ code = "error", message = "request failed", field = null } = {}, status = 0) {
    super(message);
    this.name = "ApiError";
    this.code = code;
    this.field = field;
    this.status = status;
  }
}

const BASE = new URL("./", document.baseURI);

export function apiUrl(path) {
  return new URL(path.replace(/^\//, ""), BASE).href;
}

async function errorFrom(response) {
  let body = null;
  try {
    body = await response.json();
  } catch {
    /* not JSON: fall through to the status text */
  }
  const err = body?.error ?? (typeof body?.detail === "string" ? { message: body.detail } : null);
  return new ApiError(
    err || { code: `http_${response.status}`, message: `${response.status} ${response.statusText}` },
    response.status,
  );
}

async function request(path, { method = "GET", json, body, headers = {}, signal, accept } = {}) {
  const init = { method, headers: { ...headers }, signal };
  if (json !== undefined) {
    init.body = JSON.stringify(json);
    init.headers["Content-Type"] = "application/json";
  } else if (body !== undefined) {
    init.body = body;
  }
  if (accept) init.headers.Accept = accept;
  let response;
  try {
    response = await fetch(apiUrl(path), init);
  } catch (e) {
    if (e.name === "AbortError") throw e;
    throw new ApiError({ code: "network", message: "the server can't be reached" });
  }
  if (!response.ok) throw await errorFrom(response);
  return response;
}

const json = async (r) => (r.status === 204 ? null : r.json());

/** Lists come back either bare or wrapped ({"presets": [...]}, {"items": [...]}). */
export function listOf(body, key) {
  if (Array.isArray(body)) return body;
  if (body && Array.isArray(body[key])) return body[key];
  if (body && Array.isArray(body.items)) return body.items;
  if (body && typeof body === "object") {
    // {"name": ramp, ...}
    return Object.entries(body).map(([id, v]) => ({ id, ...(typeof v === "object" ? v : {}) }));
  }
  return [];
}

export const api = {
  health: (o) => request("api/health", o).then(json),
  presets: (o) => request("api/presets", o).then(json),
  renderDefaults: (o) => request("api/render/defaults", o).then(json),
  openapi: (o) => request("openapi.json", o).then(json),
  meshes: (o) => request("api/meshes", o).then(json),
  deleteMesh: (id, o = {}) =>
    request(`api/meshes/${encodeURIComponent(id)}`, { ...o, method: "DELETE" }).then(json),
  sample: (doc, o = {}) => request("api/ramps/sample", { ...o, method: "POST", json: doc }).then(json),
  render: (body, o = {}) =>
    request("api/render", { ...o, method: "POST", json: body, accept: "application/json" }).then(json),

  /** A contact sheet (POST /api/render/sheet) as an image Blob. */
  sheet: (body, o = {}) =>
    request("api/render/sheet", { ...o, method: "POST", json: body }).then((r) => r.blob()),
  /** A turntable (POST /api/render/turntable) as a WebP or GIF Blob. */
  turntable: (body, o = {}) =>
    request("api/render/turntable", { ...o, method: "POST", json: body }).then((r) => r.blob()),

  formats: (o) => request("api/formats", o).then(json),

  /** POST a ramp document to an export path (``api/ramps/export?format=…&option=…``). */
  async exportPath(path, doc, o = {}) {
    const r = await request(path, { ...o, method: "POST", json: doc });
    return { blob: await r.blob(), filename: filenameFrom(r.headers.get("Content-Disposition")) };
  },

  importRamp(file, o = {}) {
    const form = new FormData();
    form.append("file", file, file.name);
    return request("api/ramps/import", { ...o, method: "POST", body: form }).then(json);
  },

  library: (q = "", o) => request(q ? `api/ramps?q=${encodeURIComponent(q)}` : "api/ramps", o).then(json),
  getRamp: (id, o) => request(`api/ramps/${encodeURIComponent(id)}`, o).then(json),
  createRamp: (doc, o = {}) => request("api/ramps", { ...o, method: "POST", json: doc }).then(json),
  updateRamp: (id, token, doc, o = {}) =>
    request(`api/ramps/${encodeURIComponent(id)}`, {
      ...o, method: "PUT", json: doc, headers: { "X-Edit-Token": token },
    }).then(json),
  deleteRamp: (id, token, o = {}) =>
    request(`api/ramps/${encodeURIComponent(id)}`, {
      ...o, method: "DELETE", headers: { "X-Edit-Token": token },
    }).then(json),

  /** Upload a mesh with progress (fetch can't report upload progress; XHR can).
   * ``onProgress(fraction)``; resolves to the mesh record, rejects with ApiError. */
  uploadMesh(file, onProgress = () => {}, { signal } = {}) {
    return new Promise((resolve, reject) => {
      const xhr = new XMLHttpRequest();
      xhr.open("POST", apiUrl("api/meshes"));
      xhr.responseType = "json";
      xhr.upload.onprogress = (e) => e.lengthComputable && onProgress(e.loaded / e.total);
      xhr.upload.onload = () => onProgress(1);
      xhr.onload = () => {
        const body = xhr.response;
        if (xhr.status >= 200 && xhr.status < 300) resolve(body);
        else reject(new ApiError(body?.error || { code: `http_${xhr.status}`, message: `upload failed (${xhr.status})` }, xhr.status));
      };
      xhr.onerror = () => reject(new ApiError({ code: "network", message: "upload failed: the server can't be reached" }));
      xhr.onabort = () => reject(new DOMException("aborted", "AbortError"));
      signal?.addEventListener("abort", () => xhr.abort());
      const form = new FormData();
      form.append("file", file, file.name);
      xhr.send(form);
    });
  },
};

/** The absolute URL of a saved ramp as a file in ``ext`` (a format name or extension:
 * png, png16, tres, shd, ...): GET /api/ramps/{id}/texture.{ext}, for pipelines. */
export function textureUrl(id, ext = "png", query = "") {
  const url = apiUrl(`api/ramps/${encodeURIComponent(id)}/texture.${encodeURIComponent(ext)}`);
  return query ? `${url}?${query}` : url;
}

/** The editor's link to a saved ramp (``/?ramp=<id>``), for sending to someone. */
export function shareUrl(id) {
  const url = new URL("./", document.baseURI);
  url.search = `?ramp=${encodeURIComponent(id)}`;
  return url.href;
}

/** The filename of a Content-Disposition header (RFC 6266: filename* wins), or null. */
export function filenameFrom(header) {
  if (!header) return null;
  const star = /filename\*\s*=\s*([^']*)'[^']*'([^;]+)/i.exec(header);
  if (star) {
    try {
      return decodeURIComponent(star[2].trim());
    } catch {
      /* fall back to the plain parameter */
    }
  }
  const plain = /filename\s*=\s*("([^"]*)"|[^;]+)/i.exec(header);
  return plain ? (plain[2] ?? plain[1]).trim() : null;
}
