// #/compare?runs=a,b,... : runs side by side, "differences only" parameter table, overlaid figures.

import { h, clear, fmtNum, fmtDuration, statusBadge } from "../dom.js";
import { api, urls } from "../api.js";
import { figureCard, drawFigure, figureError } from "../plots.js";
import { prettyUnit, splitUnit } from "../units.js";

export async function comparePage(ctx, main, query) {
  const ids = String(query.get("runs") || "").split(/[\s,]+/).map((x) => parseInt(x, 10)).filter(Number.isFinite);
  const picker = h("form.inline-form", { onsubmit: (e) => {
    e.preventDefault();
    const v = e.target.elements.runs.value.split(/[\s,]+/).filter(Boolean).join(",");
    location.hash = `#/compare?runs=${v}`;
  } }, h("label", { for: "compare-runs" }, "Runs "),
  h("input#compare-runs", { name: "runs", value: ids.join(","), placeholder: "e.g. 3,4", size: 16 }),
  h("button.secondary", { type: "submit" }, "Compare"));
  main.append(h("div.page-head", h("h1", "Compare runs"), picker));
  if (ids.length < 2) {
    main.append(h("p.muted", "Give two or more run IDs, or tick runs in the runs table on the home page and press “Compare selected”."));
    return;
  }
  const loading = h("p.muted", "Loading…");
  main.append(loading);
  let cmp;
  try {
    cmp = await api.compare(ids);
  } catch (err) {
    if (ctx.alive()) { loading.remove(); main.append(h("p.error.big", `Could not compare: ${err.message}`)); }
    return;
  }
  if (!ctx.alive()) return;
  loading.remove();
  const runs = cmp.runs || [];

  const builds = cmp.engine_builds || runs.map(() => []);
  // a run with a result but no recorded build counts as a build of its own ("unknown")
  const distinct = new Set(builds.flatMap((b, i) => (b.length ? b : runs[i].has_results ? ["unknown"] : [])));
  main.append(h("section.panel", h("h2", "Runs"), h("div.table-scroll", h("table.data.compact#compare-runs-table",
    h("thead", h("tr", ["run", "design", "fidelity", "status", "wall time", "engine build"].map((x) => h("th", x)))),
    h("tbody", runs.map((r, i) => h("tr",
      h("td", h("a", { href: `#/runs/${r.id}` }, `#${r.id}`)),
      h("td", h("a", { href: `#/designs/${r.design_id}` }, r.design_name || `#${r.design_id}`)),
      h("td", r.fidelity || "—"), h("td", statusBadge(r.status)), h("td", fmtDuration(r.wall_time_s)),
      h("td", h("code", (builds[i] || []).join(", ") || "—"))))))),
    distinct.size > 1 ? h("p.warn#engine-builds-differ", `These runs were computed by ${distinct.size} engine builds: `
      + "their differences may come from the engine as well as from the parameters.") : null));

  // Parameter table: the API's differences; "show all" flattens the stored specs client-side.
  const tableSlot = h("div");
  const onlyDiff = h("input#differences-only", { type: "checkbox", checked: true });
  const paramPanel = h("section.panel#differences",
    h("div.panel-head", h("h2", "Parameters"),
      h("label.check", onlyDiff, " differences only"),
      h("a.small", { href: urls.compare(ids), download: `compare_${ids.join("_")}.json` }, "comparison JSON")),
    tableSlot);
  main.append(paramPanel);
  let allRows = null;
  const paint = async () => {
    clear(tableSlot);
    if (onlyDiff.checked) {
      tableSlot.append(paramTable(runs, cmp.differences || [], "All compared runs have identical parameters."));
      return;
    }
    if (!allRows) {
      tableSlot.append(h("p.muted", "Loading the designs…"));
      try {
        const specs = await Promise.all(runs.map((r) => api.design(r.design_id).then((d) => d.spec)));
        allRows = allParameters(specs);
      } catch (err) {
        clear(tableSlot).append(h("p.error", `Could not load the designs: ${err.message}`));
        return;
      }
    }
    clear(tableSlot).append(paramTable(runs, allRows, "No parameters."));
  };
  onlyDiff.addEventListener("change", paint);
  paint();

  // Overlaid figures.
  const figs = cmp.figures || {};
  const grid = h("div.figure-grid#compare-figures");
  main.append(h("section.panel", h("h2", "Overlaid results"), grid));
  const names = Object.keys(figs);
  if (!names.length) grid.append(h("p.muted", "No overlaid figures (results appear once runs have succeeded)."));
  for (const name of names) {
    const card = figureCard(name);
    grid.append(card);
    try {
      await drawFigure(card.plot, figs[name]);
    } catch (err) {
      figureError(card.plot, err);
    }
    if (!ctx.alive()) return;
  }
}

function paramTable(runs, rows, emptyText) {
  if (!rows.length) return h("p.muted", emptyText);
  const differs = (vals) => new Set(vals.map((v) => JSON.stringify(v))).size > 1;
  return h("div.table-scroll", h("table.data.compact.params",
    h("thead", h("tr", h("th", "field"), h("th", "unit"),
      runs.map((r) => h("th.num", `run #${r.id}`, h("div.muted.small", r.design_name || ""))))),
    h("tbody", rows.map((d) => h("tr", { class: differs(d.values || []) ? "differs" : "" },
      h("td", h("code", d.field)), h("td", prettyUnit(d.unit) || splitUnit(String(d.field).split(".").pop()).unit),
      (d.values || []).map((v) => (typeof v === "string"
        ? h("td.text", v)  // free text (a description): wraps, so the run columns stay in view
        : h("td.num", Array.isArray(v) ? v.map((x) => fmtNum(x)).join(", ")
          : typeof v === "number" ? fmtNum(v, 6) : v == null ? "—" : String(v)))))))));
}

function flatten(obj, prefix, out) {
  if (obj && typeof obj === "object" && !Array.isArray(obj)) {
    for (const [k, v] of Object.entries(obj)) flatten(v, prefix ? `${prefix}.${k}` : k, out);
  } else if (Array.isArray(obj) && obj.some((x) => x && typeof x === "object")) {
    obj.forEach((v, i) => flatten(v, `${prefix}.${i}`, out));
  } else {
    out[prefix] = obj;
  }
  return out;
}

function allParameters(specs) {
  const flats = specs.map((s) => flatten(s, "", {}));
  const fields = [];
  for (const f of flats) for (const k of Object.keys(f)) if (!fields.includes(k)) fields.push(k);
  return fields.map((field) => ({ field, unit: splitUnit(field.split(".").pop()).unit,
    values: flats.map((f) => f[field]) }));
}
