// The design editor: the spec as grouped form fields (units from the field-name suffixes),
// shaft elements / disks / supports / feed holes as small tables, a JSON text mode, and the
// API's 422 validation messages shown next to the fields they name.

import { h, clear } from "./dom.js";
import { splitUnit, labelOf } from "./units.js";

const ENUMS = { fidelity: ["quick", "full"], mode: ["stepped", "ramp"] };

// Rows appended by "+ row" (and the columns of empty tables).
const ROW_TEMPLATES = {
  shaft_elements: { length_mm: 10.0, outer_diameter_mm: 7.0, inner_diameter_mm: 0.0 },
  disks: { name: "disk", node: 0, mass_kg: 0.01, Ip_kgm2: 0.0, Id_kgm2: 0.0,
    unbalance_gmm: 0.0, unbalance_phase_deg: 0.0 },
  supports: { node: 0, kxx_N_m: 0.0, kyy_N_m: 0.0, kxy_N_m: 0.0, kyx_N_m: 0.0,
    cxx_Ns_m: 0.0, cyy_Ns_m: 0.0 },
  feed_holes: { angle_deg: 0.0, diameter_mm: 1.0 },
};

const OPERATING_DEFAULTS = {
  stepped: { mode: "stepped", speeds_rpm: [20000, 60000, 100000, 140000, 180000] },
  ramp: { mode: "ramp", start_rpm: 20000, end_rpm: 200000, duration_s: 1.0 },
};

// [id, legend, top-level keys, column] (column 0 = full width, 1 = left, 2 = right)
const GROUPS = [
  ["general", "Design", ["name", "description"], 0],
  ["rotor", "Rotor", ["rotor"], 1],
  ["oil", "Oil", ["oil"], 1],
  ["bearings", "Floating ring bearings", ["bearings"], 2],
  ["operating", "Operating (run-up)", ["operating"], 2],
  ["analysis", "Analysis", ["analysis"], 2],
];

const isScalar = (v) => v === null || ["number", "string", "boolean"].includes(typeof v);
const isNumberList = (v) => Array.isArray(v) && v.every((x) => typeof x === "number" || typeof x === "string");
const isObjectList = (v) => Array.isArray(v) && v.every((x) => x && typeof x === "object" && !Array.isArray(x));
const fieldId = (path) => "f-" + path.replace(/[^\w-]/g, "-");
const deepClone = (o) => JSON.parse(JSON.stringify(o));

function getAt(obj, parts) {
  return parts.reduce((o, p) => (o == null ? undefined : o[p]), obj);
}

function setAt(obj, parts, value) {
  const last = parts[parts.length - 1];
  const parent = getAt(obj, parts.slice(0, -1));
  if (parent == null) return;
  if (value === undefined) {
    if (Array.isArray(parent)) parent[last] = null; else delete parent[last];
  } else {
    parent[last] = value;
  }
}

/** Text -> number if it is one; "" -> undefined (field omitted, API default); else the text. */
function parseNumber(text) {
  const t = String(text).trim();
  if (t === "") return undefined;
  const n = Number(t.replace(/_/g, ""));
  return Number.isFinite(n) ? n : t;
}

function parseNumberList(text) {
  const t = String(text).trim();
  if (t === "") return [];
  return t.split(/[\s,;]+/).filter(Boolean).map((x) => parseNumber(x));
}

function showValue(v) {
  if (v === null || v === undefined) return "";
  if (Array.isArray(v)) return v.join(", ");
  return String(v);
}

export function designEditor(initialSpec, opts = {}) {
  let spec = deepClone(initialSpec);
  let jsonMode = false;
  const listeners = [];
  const changed = () => { for (const f of listeners) f(); if (opts.onChange) opts.onChange(); };

  const errorBox = h("div.error-summary", { hidden: true, role: "alert", id: "form-errors" });
  const formBody = h("div.form-body");
  const jsonArea = h("textarea#spec-json.json-editor", { spellcheck: "false", rows: 30,
    "aria-label": "design spec as JSON" });
  const jsonError = h("p.error", { hidden: true });
  const jsonWrap = h("div.json-wrap", { hidden: true }, jsonError, jsonArea);
  const toggle = h("button.secondary#json-toggle", { type: "button", "aria-pressed": "false" },
    "Edit as JSON");
  toggle.addEventListener("click", () => setJsonMode(!jsonMode));
  jsonArea.addEventListener("input", () => { jsonError.hidden = true; changed(); });

  const root = h("div.editor", errorBox, formBody, jsonWrap);

  // ---------------------------------------------------------------- inputs
  function bindInput(path, value, key, extra = {}) {
    const parts = path.split(".");
    const id = fieldId(path);
    let input;
    if (ENUMS[key]) {
      const options = [...ENUMS[key]];
      if (value != null && !options.includes(value)) options.push(value);
      input = h("select", { id, name: path }, options.map((o) => h("option", { value: o }, o)));
      input.value = value ?? "";
      input.addEventListener("change", () => {
        if (key === "mode" && parts.length === 2 && parts[0] === "operating") {
          switchMode(input.value);
          return;
        }
        setAt(spec, parts, input.value);
        clearFieldError(path);
        changed();
      });
      return input;
    }
    if (typeof value === "boolean") {
      input = h("input", { id, name: path, type: "checkbox", checked: value });
      input.addEventListener("change", () => { setAt(spec, parts, input.checked); clearFieldError(path); changed(); });
      return input;
    }
    const list = Array.isArray(value);
    const numeric = list || typeof value === "number" || value === null;
    input = h("input", { id, name: path, type: "text", value: showValue(value),
      inputmode: numeric && !list ? "decimal" : null, autocomplete: "off", spellcheck: "false",
      class: numeric ? (list ? "list" : "num") : "", placeholder: value === null ? "auto" : null,
      ...extra });
    input.addEventListener("input", () => {
      let v;
      if (list) v = parseNumberList(input.value);
      else if (numeric) v = parseNumber(input.value);
      else v = input.value;
      setAt(spec, parts, v);
      clearFieldError(path);
      changed();
    });
    if (list) input.title = "comma-separated list";
    return input;
  }

  function fieldRow(path, key, value) {
    const { unit } = splitUnit(key);
    const input = bindInput(path, value, key);
    const wide = key === "description" || key === "name" && !path.includes(".") || Array.isArray(value);
    return h(`div.field${wide ? ".wide" : ""}`, { "data-field": path },
      h("label", { for: input.id, title: key }, labelOf(key)),
      h("div.input-line", input, h("span.unit", unit || "")),
      h("div.field-error", { "aria-live": "polite" }));
  }

  // ---------------------------------------------------------------- tables
  function objectTable(path, rows, key, attach) {
    const template = ROW_TEMPLATES[key] || (rows[0] ? Object.fromEntries(Object.keys(rows[0]).map((k) => [k, 0])) : {});
    const cols = [];
    for (const r of rows) for (const k of Object.keys(r)) if (!cols.includes(k) && isScalar(r[k])) cols.push(k);
    for (const k of Object.keys(template)) if (!cols.includes(k)) cols.push(k);
    const wrap = h("div.subtable", { "data-field": path });
    const paint = () => {
      clear(wrap);
      const head = h("tr", h("th.idx", { title: key === "shaft_elements" ? "element i spans nodes i..i+1" : "index" }, "#"),
        cols.map((c) => h("th", { title: c }, labelOf(c), splitUnit(c).unit ? [" ", h("span.unit", `[${splitUnit(c).unit}]`)] : null)),
        h("th.act"));
      const body = h("tbody");
      rows.forEach((row, i) => {
        const rpath = `${path}.${i}`;
        const tr = h("tr", { "data-field": rpath },
          h("td.idx", String(i)),
          cols.map((c) => {
            const v = row[c] === undefined ? (typeof template[c] === "string" ? "" : null) : row[c];
            const cpath = `${rpath}.${c}`;
            const input = bindInput(cpath, v, c, { "aria-label": `${key} ${i} ${c}`, size: typeof v === "string" ? 10 : 5,
              placeholder: row[c] === undefined ? "default" : null });
            return h("td", { "data-field": cpath }, input, h("div.field-error"));
          }),
          h("td.act", h("button.icon", { type: "button", title: "remove row", "aria-label": `remove ${key} ${i}`,
            onclick: () => { rows.splice(i, 1); paint(); changed(); } }, "×")));
        body.append(tr);
      });
      const add = h("button.small", { type: "button", onclick: () => {
        if (attach) { attach(rows); attach = null; }
        rows.push(deepClone(template)); paint(); changed();
      } },
        "+ row");
      wrap.append(h("div.table-scroll", h("table.grid", h("thead", head), body)), h("div.row-actions", add,
        h("div.field-error")));
      if (key === "shaft_elements") {
        const total = rows.reduce((s, r) => s + (typeof r.length_mm === "number" ? r.length_mm : 0), 0);
        wrap.append(h("p.hint", `${rows.length} elements, ${rows.length + 1} nodes (0…${rows.length}), `
          + `total length ${Number(total.toPrecision(6))} mm. Node 0 is the compressor end.`));
      }
    };
    paint();
    return wrap;
  }

  /** Array of objects shown with fields as rows and elements as columns (the two bearings). */
  function transposedTable(path, items) {
    const rows = [];
    const nested = [];
    for (const it of items) {
      for (const k of Object.keys(it)) {
        const v = it[k];
        const tableLike = Array.isArray(v) && (ROW_TEMPLATES[k] || v.some((x) => x && typeof x === "object"));
        if (!tableLike && (isScalar(v) || isNumberList(v))) { if (!rows.includes(k)) rows.push(k); } else if (!nested.includes(k)) nested.push(k);
      }
    }
    const head = h("tr", h("th", "parameter"), h("th.unitcol", "unit"),
      items.map((it, i) => h("th", { "data-field": `${path}.${i}` }, `#${i} ${it.name || ""}`, h("div.field-error"))));
    const body = h("tbody", rows.map((k) => h("tr",
      h("th", { scope: "row", title: k }, labelOf(k)),
      h("td.unitcol", splitUnit(k).unit),
      items.map((it, i) => {
        const cpath = `${path}.${i}.${k}`;
        const v = it[k] === undefined ? null : it[k];
        return h("td", { "data-field": cpath }, bindInput(cpath, v, k, { "aria-label": `${path} ${i} ${k}` }), h("div.field-error"));
      }))));
    const out = h("div", h("div.table-scroll", h("table.grid.transposed", h("thead", head), body)));
    for (const k of nested) {
      const blocks = items.map((it, i) => {
        const v = it[k];
        const p = `${path}.${i}.${k}`;
        let content;
        if (isObjectList(v)) content = objectTable(p, v, k);
        else if (v && typeof v === "object") content = objectFields(p, v);
        else content = fieldRow(p, k, v ?? null);
        return h("div.nested-block", h("h4", `${labelOf(k)} — #${i} ${it.name || ""}`), content);
      });
      out.append(h("div.nested-row", blocks));
    }
    return out;
  }

  function objectFields(path, obj) {
    const grid = h("div.fields");
    const tail = [];
    for (const [k, v] of Object.entries(obj)) {
      const p = path ? `${path}.${k}` : k;
      if (isScalar(v) || (isNumberList(v) && !isObjectList(v)) || (Array.isArray(v) && v.length === 0 && !ROW_TEMPLATES[k])) {
        grid.append(fieldRow(p, k, v));
      } else if (isObjectList(v) || (Array.isArray(v) && v.length === 0)) {
        tail.push(h("div.sub", { "data-field": p }, h("h3", labelOf(k)), objectTable(p, v, k)));
      } else if (v && typeof v === "object") {
        tail.push(h("div.sub", { "data-field": p }, h("h3", labelOf(k)), objectFields(p, v)));
      }
    }
    return h("div", grid.childElementCount ? grid : null, tail);
  }

  // ---------------------------------------------------------------- groups
  function groupBody(key) {
    const v = spec[key];
    if (key === "bearings" && isObjectList(v)) return transposedTable("bearings", v);
    if (v && typeof v === "object" && !Array.isArray(v)) {
      if (key === "rotor") return rotorBody(v);
      return objectFields(key, v);
    }
    return h("div.fields", fieldRow(key, key, v ?? null));
  }

  function rotorBody(rotor) {
    const order = ["shaft_elements", "disks", "material", "supports"];
    const keys = [...order.filter((k) => k in rotor || ROW_TEMPLATES[k]), ...Object.keys(rotor).filter((k) => !order.includes(k))];
    const out = h("div.rotor");
    for (const k of keys) {
      if (rotor[k] === undefined && k !== "supports") continue;
      const p = `rotor.${k}`;
      const absent = rotor[k] === undefined;
      const v = absent ? [] : rotor[k];
      // An absent list (supports) joins the spec only once it gets a row.
      const attach = absent ? (arr) => { rotor[k] = arr; } : null;
      if (Array.isArray(v)) out.append(h("div.sub", { "data-field": p }, h("h3", labelOf(k)), objectTable(p, v, k, attach)));
      else if (v && typeof v === "object") out.append(h("div.sub", { "data-field": p }, h("h3", labelOf(k)), objectFields(p, v)));
      else out.append(h("div.fields", fieldRow(p, k, v)));
    }
    return out;
  }

  const groupEls = {};
  function renderForm() {
    clear(formBody);
    const used = new Set();
    const columns = [h("div.col-full"), h("div.col"), h("div.col")];
    formBody.append(...columns);
    for (const [gid, title, keys, column] of GROUPS) {
      const present = keys.filter((k) => k in spec);
      if (!present.length) continue;
      present.forEach((k) => used.add(k));
      let body;
      if (gid === "general") {
        body = h("div.fields", present.map((k) => {
          const row = fieldRow(k, k, spec[k]);
          if (k === "name") row.querySelector("input").id = "design-name";
          if (k === "name") row.querySelector("label").htmlFor = "design-name";
          return row;
        }));
      } else {
        body = groupBody(keys[0]);
      }
      const fs = h("fieldset.group", { "data-group": gid, "data-field": keys.length === 1 ? keys[0] : null },
        h("legend", title), h("div.field-error.group-error"), body);
      groupEls[gid] = fs;
      columns[column].append(fs);
    }
    const rest = Object.keys(spec).filter((k) => !used.has(k));
    if (rest.length) {
      columns[0].append(h("fieldset.group", { "data-group": "other" }, h("legend", "Other"),
        objectFields("", Object.fromEntries(rest.map((k) => [k, spec[k]])))));
    }
  }

  const modeCache = {};
  function switchMode(mode) {
    const cur = spec.operating || {};
    if (cur.mode) modeCache[cur.mode] = cur;
    spec.operating = modeCache[mode] || deepClone(OPERATING_DEFAULTS[mode] || { mode });
    const fs = groupEls.operating;
    const body = groupBody("operating");
    fs.replaceChild(body, fs.lastChild);
    changed();
  }

  function setJsonMode(on) {
    if (on === jsonMode) return true;
    if (on) {
      jsonArea.value = JSON.stringify(spec, null, 2);
      jsonError.hidden = true;
    } else {
      try {
        spec = JSON.parse(jsonArea.value);
      } catch (e) {
        jsonError.textContent = `Not valid JSON: ${e.message}`;
        jsonError.hidden = false;
        return false;
      }
      renderForm();
      if (lastErrors.length) markFields(lastErrors);
    }
    jsonMode = on;
    formBody.hidden = on;
    jsonWrap.hidden = !on;
    toggle.textContent = on ? "Back to form" : "Edit as JSON";
    toggle.setAttribute("aria-pressed", String(on));
    return true;
  }

  // ---------------------------------------------------------------- errors
  let lastErrors = [];
  function clearFieldError(path) {
    const el = root.querySelector(`[data-field="${CSS.escape(path)}"]`);
    if (!el) return;
    el.classList.remove("invalid");
    const fe = ownError(el);
    if (fe) fe.textContent = "";
  }

  function ownError(el) {
    for (const c of el.children) if (c.classList.contains("field-error")) return c;
    const r = el.querySelector(":scope > .row-actions > .field-error, :scope > .subtable > .row-actions > .field-error");
    return r || el.querySelector(".field-error");
  }

  function targetFor(field) {
    const parts = String(field).split(".");
    for (let n = parts.length; n > 0; n--) {
      const el = root.querySelector(`[data-field="${CSS.escape(parts.slice(0, n).join("."))}"]`);
      if (el) return el;
    }
    return null;
  }

  function markFields(items) {
    for (const el of root.querySelectorAll(".invalid")) el.classList.remove("invalid");
    for (const el of root.querySelectorAll(".field-error")) el.textContent = "";
    for (const it of items) {
      const el = targetFor(it.field);
      if (!el) continue;
      el.classList.add("invalid");
      const fe = ownError(el);
      if (fe) {
        const exact = el.dataset.field === it.field;
        const text = exact ? it.rule || it.msg : `${it.field}: ${it.rule || it.msg}`;
        fe.textContent = fe.textContent ? `${fe.textContent}; ${text}` : text;
        fe.title = it.msg || "";
      }
    }
  }

  function focusField(field) {
    if (jsonMode) {
      const key = String(field).split(".").pop();
      const idx = jsonArea.value.indexOf(`"${key}"`);
      jsonArea.focus();
      if (idx >= 0) jsonArea.setSelectionRange(idx, idx + key.length + 2);
      return;
    }
    const el = targetFor(field);
    if (!el) return;
    el.scrollIntoView({ block: "center", behavior: "smooth" });
    const input = el.matches("input,select,textarea") ? el : el.querySelector("input,select,textarea");
    if (input) input.focus({ preventScroll: true });
  }

  function showErrors(items, heading) {
    // Paths are relative to the spec; tolerate "spec." / "body.spec." prefixes all the same.
    lastErrors = (items || []).map((it) => ({ ...it,
      field: String(it.field ?? (Array.isArray(it.loc) ? it.loc.join(".") : "<root>")).replace(/^(body\.)?spec\./, "") }));
    clear(errorBox);
    if (!lastErrors.length && !heading) { errorBox.hidden = true; markFields([]); return; }
    errorBox.hidden = false;
    errorBox.append(h("strong", heading || `The API rejected the design (${lastErrors.length} problem${lastErrors.length === 1 ? "" : "s"}):`));
    if (lastErrors.length) {
      errorBox.append(h("ul", lastErrors.map((it) => h("li",
        h("button.linklike", { type: "button", onclick: () => focusField(it.field) }, it.field),
        h("span", ` = ${JSON.stringify(it.value)}: ${it.rule || it.msg}`)))));
    }
    markFields(lastErrors);
  }

  renderForm();

  return {
    el: root,
    toggle,
    /** The spec to submit; throws SyntaxError in JSON mode if the text does not parse. */
    getSpec() {
      if (jsonMode) {
        try {
          return JSON.parse(jsonArea.value);
        } catch (e) {
          jsonError.textContent = `Not valid JSON: ${e.message}`;
          jsonError.hidden = false;
          throw e;
        }
      }
      return deepClone(spec);
    },
    getName() {
      try { return this.getSpec().name || ""; } catch { return spec.name || ""; }
    },
    setSpec(s) {
      spec = deepClone(s);
      if (jsonMode) jsonArea.value = JSON.stringify(spec, null, 2);
      renderForm();
      showErrors([]);
    },
    showErrors,
    onChange(f) { listeners.push(f); },
    isJsonMode: () => jsonMode,
  };
}
