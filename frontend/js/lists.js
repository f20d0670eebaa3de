// The designs table and the runs table (sortable, filterable; runs selectable for comparing).

import { h, fmtTime, fmtDuration, statusBadge } from "./dom.js";
import { dataTable } from "./table.js";

export function designsTable(designs) {
  const cols = [
    { key: "id", label: "ID", numeric: true, render: (d) => h("a", { href: `#/designs/${d.id}` }, `#${d.id}`) },
    { key: "name", label: "Name", render: (d) => h("a", { href: `#/designs/${d.id}` }, d.name || "(unnamed)") },
    { key: "created_at", label: "Created", render: (d) => fmtTime(d.created_at) },
    { key: "c_i", label: "c inner (µm)", numeric: true, value: (d) => kp(d, "inner_clearance_um"),
      render: (d) => pair(d.key_parameters?.inner_clearance_um) },
    { key: "c_o", label: "c outer (µm)", numeric: true, value: (d) => kp(d, "outer_clearance_um"),
      render: (d) => pair(d.key_parameters?.outer_clearance_um) },
    { key: "unbalance", label: "Unbalance (g·mm)", numeric: true,
      value: (d) => d.key_parameters?.unbalance_gmm ?? null, render: (d) => num(d.key_parameters?.unbalance_gmm, 3) },
    { key: "speeds", label: "Speeds (krpm)", value: (d) => d.key_parameters?.speed_max_rpm ?? null,
      render: (d) => range(d.key_parameters?.speed_min_rpm, d.key_parameters?.speed_max_rpm) },
    { key: "n_runs", label: "Runs", numeric: true },
    { key: "last_run_status", label: "Last run", render: (d) => statusBadge(d.last_run_status) },
    { key: "p_in", label: "max p inner (MPa)", numeric: true,
      value: (d) => d.key_results?.peak_pressure_inner_max_MPa ?? null,
      render: (d) => num(d.key_results?.peak_pressure_inner_max_MPa, 2) },
    { key: "rsr", label: "RSR", value: (d) => d.key_results?.ring_speed_ratio_min ?? null,
      render: (d) => d.key_results ? `${num(d.key_results.ring_speed_ratio_min, 2)}–${num(d.key_results.ring_speed_ratio_max, 2)}` : "" },
    { key: "v1x", label: "max 1X rotor (mm/s)", numeric: true,
      value: (d) => d.key_results?.rotor_velocity_1x_max_mm_s ?? null,
      render: (d) => num(d.key_results?.rotor_velocity_1x_max_mm_s, 3) },
  ];
  return dataTable(cols, designs, { sort: { key: "id", dir: -1 }, filterPlaceholder: "Filter designs…",
    empty: "No designs stored yet: submit one above." });
}

// Key parameters and results: first bearing's value sorts; both bearings show.
const kp = (d, key) => (d.key_parameters?.[key] || [])[0] ?? null;
const num = (v, digits) => (typeof v === "number" ? v.toPrecision(digits) : "");
const pair = (vals) => (Array.isArray(vals) ? [...new Set(vals)].map((v) => (v ?? "–")).join(" / ") : "");
const range = (a, b) => (typeof a === "number" && typeof b === "number" ? `${a / 1000}–${b / 1000}` : "");

export function progressCell(run) {
  const p = run.progress || {};
  const frac = typeof p.fraction === "number" ? p.fraction : run.status === "succeeded" ? 1 : 0;
  const label = p.n_points ? `${p.points_done ?? 0}/${p.n_points}` : `${Math.round(frac * 100)} %`;
  return h("span.mini-progress", { title: `${Math.round(frac * 100)} %` },
    h("span.bar", h("span.fill", { style: `width:${(frac * 100).toFixed(1)}%` })), h("span.txt", label));
}

export function runsTable(runs, { onSelect, toolbar, showDesign = true } = {}) {
  const cols = [
    { key: "id", label: "Run", numeric: true, render: (r) => h("a", { href: `#/runs/${r.id}` }, `#${r.id}`) },
    showDesign && { key: "design_name", label: "Design", value: (r) => r.design_name || `design ${r.design_id}`,
      render: (r) => h("a", { href: `#/designs/${r.design_id}` }, r.design_name || `#${r.design_id}`) },
    { key: "fidelity", label: "Fidelity" },
    { key: "status", label: "Status", render: (r) => statusBadge(r.status) },
    { key: "progress", label: "Progress", value: (r) => (r.progress ? r.progress.fraction : null), render: progressCell },
    { key: "created_at", label: "Created", render: (r) => fmtTime(r.created_at) },
    { key: "wall_time_s", label: "Wall time", numeric: true, render: (r) => fmtDuration(r.wall_time_s) },
  ].filter(Boolean);
  return dataTable(cols, runs, { selectable: true, onSelect, toolbar, sort: { key: "id", dir: -1 },
    filterPlaceholder: "Filter runs (status, design, …)", empty: "No runs yet." });
}

export const ACTIVE = new Set(["queued", "running", "assembling"]);
