// Thin fetch wrapper around the Ringwhirl REST API (base /api/v1).

export const API = "/api/v1";

export class ApiError extends Error {
  constructor(status, body, url) {
    super(ApiError.describe(status, body));
    this.status = status;
    this.body = body;
    this.url = url;
  }

  /** Validation items ({field, value, rule, msg}) of a 422, else []. */
  get items() {
    const d = this.body && this.body.detail;
    return Array.isArray(d) ? d.filter((x) => x && typeof x === "object") : [];
  }

  static describe(status, body) {
    if (body && typeof body.detail === "string") return `${status}: ${body.detail}`;
    if (body && Array.isArray(body.detail)) {
      return `${status}: ` + body.detail.map((x) => x.msg || x.rule || JSON.stringify(x)).join("; ");
    }
    if (typeof body === "string" && body) return `${status}: ${body.slice(0, 300)}`;
    return `HTTP ${status}`;
  }
}

async function request(method, path, body) {
  const url = path.startsWith("/") && !path.startsWith(API) && !path.startsWith("/health")
    ? API + path : path;
  const opts = { method, headers: { Accept: "application/json" } };
  if (body !== undefined) {
    opts.headers["Content-Type"] = "application/json";
    opts.body = JSON.stringify(body);
  }
  let resp;
  try {
    resp = await fetch(url, opts);
  } catch (e) {
    throw new ApiError(0, `network error: ${e.message}`, url);
  }
  const text = await resp.text();
  let data = text;
  try { data = text ? JSON.parse(text) : null; } catch { /* keep text */ }
  if (!resp.ok) throw new ApiError(resp.status, data, url);
  return data;
}

export const get = (p) => request("GET", p);
export const post = (p, body) => request("POST", p, body);

export const api = {
  health: () => get("/health"),
  workers: () => get("/workers"),
  demo: () => get("/designs/demo"),
  studies: () => get("/studies"),
  study: (id, speed) => get(`/studies/${id}${speed ? `?speed_rpm=${speed}` : ""}`),
  createStudy: (body) => post("/studies", body),
  designs: (limit) => get(`/designs${limit ? `?limit=${limit}` : ""}`),
  design: (id) => get(`/designs/${id}`),
  designStructure: (id) => get(`/designs/${id}/structure`),
  createDesign: (name, spec) => post("/designs", { name, spec }),
  submitRun: (designId, fidelity, fanOut = false) =>
    post(`/designs/${designId}/runs`, { ...(fidelity ? { fidelity } : {}), ...(fanOut ? { fan_out: true } : {}) }),
  runs: (designId, limit) => get(`/runs?${new URLSearchParams({
    ...(designId == null ? {} : { design_id: designId }), ...(limit ? { limit } : {}) })}`),
  run: (id) => get(`/runs/${id}`),
  cancel: (id) => post(`/runs/${id}/cancel`),
  summary: (id) => get(`/runs/${id}/summary`),
  arrays: (id) => get(`/runs/${id}/arrays`),
  figures: (id) => get(`/runs/${id}/figures`),
  figure: (id, name) => get(`/runs/${id}/figures/${encodeURIComponent(name)}`),
  compare: (ids) => get(`/compare?runs=${ids.join(",")}`),
};

/** URLs for download links (not fetched by the app). */
export const urls = {
  summary: (id) => `${API}/runs/${id}/summary`,
  arrayCsv: (id, name) => `${API}/runs/${id}/arrays/${encodeURIComponent(name)}.csv`,
  arrayJson: (id, name) => `${API}/runs/${id}/arrays/${encodeURIComponent(name)}.json`,
  figure: (id, name) => `${API}/runs/${id}/figures/${encodeURIComponent(name)}`,
  compare: (ids) => `${API}/compare?runs=${ids.join(",")}`,
  run: (id) => `${API}/runs/${id}`,
};
