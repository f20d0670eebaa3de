// #/studies : start a parameter study (one design field swept over values) and list studies.
// #/studies/{id}?speed=… : its runs (live), the spectra at one speed overlaid per value, the
// 1X and sub-synchronous amplitudes per value.

import { h, clear, fmtNum } from "../dom.js";
import { api, ApiError } from "../api.js";
import { runsTable, ACTIVE } from "../lists.js";
import { figureCard, drawFigure, figureError } from "../plots.js";

const PRESETS = [
  ["bearings.*.outer_clearance_um", "30, 25, 20, 15", "outer clearance, both bearings (µm) — the seed's study"],
  ["rotor.disks.0.unbalance_gmm", "0.05, 0.1, 0.2, 0.4", "compressor-wheel unbalance (g·mm) — the seed's study"],
  ["bearings.*.inner_clearance_um", "10, 15, 20", "inner clearance, both bearings (µm)"],
  ["bearings.*.inner_film_temperature_C", "110, 130, 150", "inner film temperature (°C)"],
];

export async function studiesPage(ctx, main) {
  const field = h("input#study-field", { name: "field", size: 40, value: PRESETS[0][0] });
  const values = h("input#study-values", { name: "values", size: 24, value: PRESETS[0][1] });
  const name = h("input#study-name", { name: "name", size: 24, value: "outer clearance study" });
  const fidelity = h("select#study-fidelity", h("option", { value: "" }, "fidelity as in design"),
    h("option", { value: "quick" }, "quick"), h("option", { value: "full" }, "full"));
  const fanOut = h("input#study-fan-out", { type: "checkbox" });
  const status = h("p.submit-status", { role: "status" });
  const presets = h("ul.small", ...PRESETS.map(([f, v, label]) => h("li", h("a", { href: "#/studies", onclick: (e) => {
    e.preventDefault(); field.value = f; values.value = v; name.value = label.split(" (")[0] + " study";
  } }, label), " ", h("code", f))));
  const form = h("form.panel", { onsubmit: async (e) => {
    e.preventDefault();
    status.textContent = "Submitting…";
    status.className = "submit-status";
    let spec;
    try {
      spec = JSON.parse(sessionStorage.getItem("ringwhirl.draft") || "null") || await api.demo();
    } catch { spec = await api.demo(); }
    const vals = values.value.split(/[\s,;]+/).filter(Boolean).map(Number);
    try {
      const study = await api.createStudy({ name: name.value, spec, field: field.value.trim(), values: vals,
        ...(fidelity.value ? { fidelity: fidelity.value } : {}), fan_out: fanOut.checked });
      if (ctx.alive()) location.hash = `#/studies/${study.id}`;
    } catch (err) {
      status.className = "submit-status error";
      status.textContent = err instanceof ApiError && err.items.length
        ? err.items.map((i) => i.msg).join("; ") : `Not submitted — ${err.message}`;
    }
  } },
  h("h2", "New study"),
  h("p.muted.small", "Sweeps one field of the design in the home page's editor (or the demo) over the values: one stored design and one run per value."),
  h("div.inline-form", h("label", { for: "study-name" }, "name "), name),
  h("div.inline-form", h("label", { for: "study-field" }, "field "), field, h("label", { for: "study-values" }, " values "), values),
  h("div.inline-form", fidelity, h("label.inline", fanOut, " fan out speed points"),
    h("button#submit-study.primary", { type: "submit" }, "Start study")),
  status, h("p.muted.small", "Presets:"), presets);
  const listSlot = h("section.panel", h("h2", "Studies"), h("p.muted", "Loading…"));
  main.append(h("div.page-head", h("h1", "Parameter studies")), form, listSlot);
  let studies = [];
  try { studies = await api.studies(); } catch (err) { clear(listSlot).append(h("p.error", err.message)); return; }
  if (!ctx.alive()) return;
  clear(listSlot).append(h("h2", "Studies"), studies.length ? h("table.data",
    h("thead", h("tr", h("th", "ID"), h("th", "Name"), h("th", "Field"), h("th", "Values"))),
    h("tbody", ...studies.map((s) => h("tr", h("td", h("a", { href: `#/studies/${s.id}` }, `#${s.id}`)),
      h("td", s.name), h("td", h("code", s.field)), h("td", s.values.join(", ")))))) : h("p.muted", "No studies yet."));
}

export async function studyPage(ctx, main, id, query) {
  const speed = query.get("speed");
  const head = h("div.page-head", h("h1", `Study #${id}`));
  const runsSlot = h("section.panel", h("h2", "Runs"));
  const figSlot = h("section.panel#study-figures", h("h2", "Spectra per value"));
  main.append(head, runsSlot, figSlot);
  let table = null;
  const refresh = async () => {
    let study;
    try { study = await api.study(id, speed); } catch (err) {
      if (ctx.alive()) clear(runsSlot).append(h("p.error.big", `Could not load the study: ${err.message}`));
      return;
    }
    if (!ctx.alive()) return;
    clear(head).append(h("h1", `Study #${study.id} — ${study.name}`), h("span.muted", h("code", study.field), ` = ${study.values.join(", ")}`));
    if (!table) { table = runsTable(study.runs); clear(runsSlot).append(h("h2", "Runs"), table.el); } else table.update(study.runs);
    const active = study.runs.some((r) => ACTIVE.has(r.status));
    if (!active) {
      const speeds = [...new Set(study.trend.map((t) => t.speed_rpm))];
      const card = figureCard("study_spectra");
      clear(figSlot).append(h("h2", "Spectra per value"),
        h("p.muted.small", `At ${speeds.map((s) => `${Math.round(s)} rpm`).join(", ") || "—"}; choose another speed with `, h("code", "?speed=RPM"), " in the URL."),
        card, h("table.data#study-trend", h("thead", h("tr", h("th", "value"), h("th", "speed (rpm)"), h("th", "1X (mm/s)"), h("th", "sub-synchronous max (mm/s)"), h("th", "engine build"))),
          h("tbody", ...study.trend.map((t) => h("tr", h("td", String(t.value)), h("td", fmtNum(t.speed_rpm, 6)),
            h("td", fmtNum(t.amplitude_1x_mm_s, 4)), h("td", fmtNum(t.subsync_max_mm_s, 4)),
            h("td", h("code", (t.engine_builds || []).join(", ") || "—")))))),
        ...((study.engine_builds || []).length > 1 ? [h("p.warn#study-builds-differ", `The runs were computed by ${study.engine_builds.length} engine builds `
          + `(${study.engine_builds.join(", ")}): the trend may show the builds' differences as well as the parameter's.`)] : []));
      drawFigure(card.plot, study.spectra).catch((err) => figureError(card.plot, err));
    } else {
      clear(figSlot).append(h("h2", "Spectra per value"), h("p.muted", "Waiting for the runs to finish…"));
      ctx.timer(refresh, 1500);
    }
  };
  await refresh();
}
