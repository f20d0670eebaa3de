// #/runs/{id} : status, live progress (polled every second), cancel, timings; a serial run's
// points so far as it goes, then its results.

import { h, clear, fmtNum, fmtTime, fmtDuration, statusBadge, parseTime } from "../dom.js";
import { api, urls, ApiError } from "../api.js";
import { figureCard, drawFigure, figureError, purgeAll } from "../plots.js";
import { ACTIVE } from "../lists.js";
import { dataTable } from "../table.js";

const POLL_MS = 1000;

export async function runPage(ctx, main, id) {
  const head = h("div.page-head");
  const statusPanel = h("section.panel.run-status");
  const errorSlot = h("div#run-error-slot");
  const results = h("section#results");
  main.append(head, statusPanel, errorSlot, results);
  main.append(h("p.muted#run-loading", "Loading run…"));

  let run;
  try {
    run = await api.run(id);
  } catch (err) {
    clear(main).append(h("h1", `Run #${id}`), h("p.error.big", `Could not load the run: ${err.message}`));
    return;
  }
  if (!ctx.alive()) return;
  main.querySelector("#run-loading")?.remove();

  // Static skeleton of the status panel; update() fills it on every poll.
  const progress = h("progress#run-progress", { max: "1", value: "0", "aria-label": "run progress" });
  const progressText = h("span#progress-text.progress-text");
  const speedText = h("span#current-speed.current-speed");
  const cancelBtn = h("button#cancel-run.danger", { type: "button" }, "Cancel run");
  const cancelMsg = h("span.muted.small");
  const timings = h("dl.timings");
  const badge = h("span#run-status");
  statusPanel.append(
    h("div.status-line", badge, h("span.fid"), cancelBtn, cancelMsg),
    h("div.progress-line", progress, progressText, speedText),
    timings);

  cancelBtn.addEventListener("click", async () => {
    if (!confirm(`Cancel run #${id}? Finished speed points are kept.`)) return;
    cancelBtn.disabled = true;
    cancelMsg.textContent = "cancelling…";
    try {
      run = await api.cancel(id);
      cancelMsg.textContent = "cancel requested (a full-fidelity run stops within a second, a quick one after its speed point)";
      update();
    } catch (err) {
      cancelMsg.textContent = `cancel failed: ${err.message}`;
      cancelBtn.disabled = false;
    }
  });

  let startedPoll = Date.now();
  let noWorker = false;  // (asked while the run is queued)
  let workersAskedAt = 0;
  let resultsShownFor = null;

  function update() {
    clear(head).append(
      h("h1", `Run #${run.id}`, " ", h("span.muted", "of "),
        h("a", { href: `#/designs/${run.design_id}` }, run.design_name || `design #${run.design_id}`)),
      h("div.head-links",
        h("a", { href: urls.run(run.id), download: `run_${run.id}.json`, class: "small" }, "run JSON"),
        " · ", h("a", { href: `#/designs/${run.design_id}`, class: "small" }, "open design / re-run")));
    clear(badge).append(statusBadge(run.status));
    statusPanel.querySelector(".fid").textContent = `fidelity: ${run.fidelity || "—"}`;
    const p = run.progress || {};
    const frac = typeof p.fraction === "number" ? Math.max(0, Math.min(1, p.fraction)) : (run.status === "succeeded" ? 1 : 0);
    progress.value = frac;
    progress.setAttribute("aria-valuenow", String(Math.round(frac * 100)));
    progress.dataset.status = run.status;
    const done = p.points_done ?? 0;
    progressText.textContent = `${(frac * 100).toFixed(0)} %` + (p.n_points ? ` · ${done} of ${p.n_points} speed points` : "");
    const active = ACTIVE.has(run.status);
    speedText.textContent = p.phase && active ? `${p.phase}…`
      : p.current_speed_rpm != null && active
      ? `current speed point: ${fmtNum(Math.round(p.current_speed_rpm))} rpm`
      : !active ? ""
      : run.status === "queued" ? `waiting for a worker…${noWorker ? " No worker is online: the run starts when one is." : ""}`
      : run.status === "assembling" ? "assembling the speed points' results…"
      : p.n_points && done >= p.n_points ? "storing the results…"
      : "starting…";
    cancelBtn.hidden = !active;
    if (!active) cancelMsg.textContent = "";
    const elapsed = run.started_at && active ? Math.max(0, (Date.now() - parseTime(run.started_at).getTime()) / 1000) : null;
    clear(timings).append(
      h("dt", "created"), h("dd", fmtTime(run.created_at)),
      h("dt", "started"), h("dd", fmtTime(run.started_at)),
      h("dt", "finished"), h("dd", fmtTime(run.finished_at)),
      h("dt", "wall time"), h("dd", run.wall_time_s != null ? fmtDuration(run.wall_time_s) : elapsed != null ? `${fmtDuration(elapsed)} so far` : "—"));
    clear(errorSlot);
    if (run.status === "failed") {
      const where = p.n_points ? ` after ${done} of ${p.n_points} speed points` : "";
      errorSlot.append(h("div.run-error#run-error", { role: "alert" }, h("strong", `Run failed${where}:`),
        h("pre", run.error || "no error message recorded")));
    } else if (run.status === "cancelled") {
      errorSlot.append(h("div.run-note", { role: "status" }, "Run cancelled. ", run.error || "Results of finished speed points are shown where available."));
    }
    if (!active && resultsShownFor !== run.status) {
      resultsShownFor = run.status;
      showResults(ctx, results, run);
    } else if (run.status === "running" && !run.fan_out && run.results_points > 0
               && !run.results_complete && resultsShownFor !== `so far ${run.results_points}`) {
      // a serial run stores the points computed so far as it goes (at most every few
      // seconds): show each stored batch (a fanned-out run has results only once assembled)
      resultsShownFor = `so far ${run.results_points}`;
      showResults(ctx, results, run);
    }
  }

  async function poll() {
    if (!ctx.alive()) return;
    try {
      run = await api.run(id);
    } catch (err) {
      if (!ctx.alive()) return;
      progressText.textContent = `(lost contact: ${err.message}; retrying)`;
      ctx.timer(poll, POLL_MS * 3);
      return;
    }
    if (!ctx.alive()) return;
    if (run.status === "queued" && Date.now() - workersAskedAt > 5000) {  // is anyone there?
      workersAskedAt = Date.now();
      api.workers().then((w) => { noWorker = !w.workers.some((x) => !x.stopping); if (ctx.alive()) update(); })
        .catch(() => {});
    }
    update();
    if (ACTIVE.has(run.status)) ctx.timer(poll, Date.now() - startedPoll > 10 * 60e3 ? 3000 : POLL_MS);
  }

  update();
  if (ACTIVE.has(run.status)) ctx.timer(poll, POLL_MS);
}

async function showResults(pageCtx, root, run) {
  // a later call (the points stored next, the complete result) supersedes this one's pending
  // draws; the sections and figure cards stay, so the figures update in place (Plotly.react):
  // the user's zoom, pan, hidden legend entries and the page's scroll position survive
  const gen = String(Number(root.dataset.gen || 0) + 1);
  root.dataset.gen = gen;
  const ctx = Object.create(pageCtx);
  ctx.alive = () => pageCtx.alive() && root.dataset.gen === gen;
  if (!root.querySelector("#figures")) {
    root.append(h("section.panel", h("h2", "Figures"), h("div.figure-grid#figures")),
      h("section.panel#summary-panel", h("h2", "Speed points"), h("p.muted", "Loading summary…")),
      h("section.panel#downloads", h("h2", "Downloads"), h("p.muted", "Loading…")));
  }
  const grid = root.querySelector("#figures");
  const heading = grid.parentElement.querySelector("h2");
  const tablesSection = root.querySelector("#summary-panel");
  const dlSection = root.querySelector("#downloads");

  const partial = run.status !== "succeeded";
  const soFar = run.status === "running" && !run.fan_out;  // a serial run's points so far

  // Figures: whatever /figures lists, each in its own div[data-figure].
  (async () => {
    let names = [];
    try {
      names = (await api.figures(run.id)).names || [];
    } catch (err) {
      if (!ctx.alive()) return;
      heading.textContent = "Figures";
      placeCards(grid, [], h("p.muted", partial ? "No partial figures for this run." : `Could not list figures: ${err.message}`));
      return;
    }
    if (!ctx.alive()) return;
    heading.textContent = !partial || !names.length ? "Figures" : soFar
      ? `Figures (${plural(run.results_points, "speed point")} computed so far)` : "Figures (partial results)";
    const cards = orderFigures(names).map((name) => grid.querySelector(`:scope > [data-card="${name}"]`) || newCard(run, name));
    placeCards(grid, cards, names.length ? null : h("p.muted", partial ? "No partial figures for this run." : "No figures."));
    // Fetch all at once, draw one after another (in order) so the first figures appear early.
    const pending = cards.map((card) => api.figure(run.id, card.plot.dataset.figure));
    pending.forEach((p) => p.catch(() => {}));
    for (const [i, card] of cards.entries()) {
      if (!ctx.alive()) return;
      try {
        const fig = await pending[i];
        if (!ctx.alive()) return;
        await drawFigure(card.plot, fig);
      } catch (err) {
        if (ctx.alive()) figureError(card.plot, err);
      }
    }
  })();

  // Summary tables.
  (async () => {
    let summary;
    try {
      summary = await api.summary(run.id);
    } catch (err) {
      if (!ctx.alive()) return;
      clear(tablesSection).append(h("h2", "Speed points"),
        h("p.muted", err instanceof ApiError && err.status === 404 ? "No summary for this run." : `Could not load the summary: ${err.message}`));
      return;
    }
    if (!ctx.alive()) return;
    // the peaks table stays (its filter and sort order) when the next points arrive
    const rows = peakRows(summary);
    const kept = PEAK_TABLES.get(tablesSection);
    if (kept && kept.el.isConnected && rows.length) {
      tablesSection.querySelector(".speed-points").replaceWith(summaryTable(summary));
      kept.update(rows);
      return;
    }
    const peaks = rows.length ? peaksTable(rows) : null;
    if (peaks) PEAK_TABLES.set(tablesSection, peaks);
    clear(tablesSection).append(h("h2", "Speed points"), summaryTable(summary), h("h2", "Spectrum peaks"),
      peaks ? peaks.el : h("p.muted", "No peaks reported."));
  })();

  // Downloads.
  (async () => {
    let arrays = [];
    try { arrays = (await api.arrays(run.id)).names || []; } catch { /* none */ }
    if (!ctx.alive()) return;
    if (!arrays.length && partial) {
      clear(dlSection).append(h("h2", "Downloads"), h("p.muted", "No results stored for this run."));
      return;
    }
    const list = h("ul.downloads",
      h("li", h("a#download-summary", { href: urls.summary(run.id), download: `run_${run.id}_summary.json` }, "summary.json"),
        h("span.muted", " — per speed point: ring speed ratio, film pressures, minimum films, losses, peaks")),
      arrays.map((n) => h("li", h("code", n), " ",
        h("a", { href: urls.arrayCsv(run.id, n), download: `run_${run.id}_${n}.csv`, "data-array": n, "data-format": "csv" }, "CSV"), " · ",
        h("a", { href: urls.arrayJson(run.id, n), download: `run_${run.id}_${n}.json`, "data-array": n, "data-format": "json" }, "JSON"))));
    clear(dlSection).append(h("h2", "Downloads"), list);
    if (!arrays.length) dlSection.append(h("p.muted.small", "No stored arrays."));
  })();
}

function newCard(run, name) {
  const card = figureCard(name, h("a.small", { href: urls.figure(run.id, name), download: `run_${run.id}_${name}.json` }, "JSON"));
  if (name.startsWith("cascade") || name.includes("waterfall")) card.classList.add("wide-fig");
  return card;
}

// Put cards (then note) in the grid; the DOM is left alone when they are already there, so the
// plots and the page's scroll position stay; dropped cards' plots are freed.
function placeCards(grid, cards, note) {
  const kids = note ? [...cards, note] : cards;
  if (kids.length === grid.children.length && kids.every((c, i) => grid.children[i] === c)) return;
  for (const c of grid.querySelectorAll(":scope > .figure-card")) if (!cards.includes(c)) purgeAll(c);
  grid.replaceChildren(...kids);
}

const plural = (n, noun) => `${n} ${noun}${n === 1 ? "" : "s"}`;

const FIG_ORDER = ["cascade_compressor", "cascade_turbine", "ring_speed_ratio", "peak_pressures"];
function orderFigures(names) {
  const known = FIG_ORDER.filter((n) => names.includes(n));
  return [...known, ...names.filter((n) => !FIG_ORDER.includes(n))];
}

const pair = (a, digits = 4) => (Array.isArray(a) ? a.map((x) => fmtNum(x, digits)).join(" / ") : fmtNum(a, digits));

function summaryTable(summary) {
  const pts = summary.speed_points || [];
  const builds = summary.engine_builds || [];
  const bearings = summary.bearings || ["bearing 0", "bearing 1"];
  const cols = [
    ["speed", "rpm", (p) => fmtNum(p.speed_rpm)],
    ["ring speed ratio", "–", (p) => pair(p.ring_speed_ratio, 3)],
    ["peak p inner", "MPa", (p) => pair(p.peak_pressure_inner_MPa, 3)],
    ["peak p outer", "MPa", (p) => pair(p.peak_pressure_outer_MPa, 3)],
    ["h min inner", "µm", (p) => pair(p.h_min_inner_um, 3)],
    ["h min outer", "µm", (p) => pair(p.h_min_outer_um, 3)],
    ["power loss", "W", (p) => pair(p.power_loss_W, 3)],
    ["housing 1X", "mm/s", (p) => fmtNum(p.housing_velocity_1x_mm_s, 3)],
    ["housing subsync max", "mm/s", (p) => fmtNum(p.housing_velocity_subsync_max_mm_s, 3)],
  ];
  // full fidelity adds per-bearing fields: spike-free peaks after the peaks, film temperatures,
  // clearances grown by temperature
  const extra = (key, label, unit, digits) =>
    pts.some((p) => p[key] != null) ? [[label, unit, (p) => pair(p[key], digits)]] : [];
  cols.splice(4, 0,
    ...extra("peak_pressure_inner_p99_MPa", "p99 p inner", "MPa", 3),
    ...extra("peak_pressure_outer_p99_MPa", "p99 p outer", "MPa", 3));
  // stationarity (full fidelity): the ring speed ratio's change over the recording, and how
  // long the point settled (longer than settle_time_s when it settled until steady)
  const pct = (a) => (Array.isArray(a) ? a.map((x) => 100 * x) : a);
  if (pts.some((p) => p.ring_speed_drift != null)) {
    cols.splice(2, 0, ["ring speed drift", "%", (p) => pair(pct(p.ring_speed_drift), 2)]);
  }
  if (pts.some((p) => p.stats && p.stats.settle_time_s != null)) {
    cols.splice(1, 0, ["settled", "ms", (p) => fmtNum(p.stats && p.stats.settle_time_s != null
      ? 1e3 * p.stats.settle_time_s : null, 3)]);
  }
  cols.push(...extra("film_temperature_inner_C", "T inner film", "°C", 3),
    ...extra("film_temperature_outer_C", "T outer film", "°C", 3),
    ...extra("ring_temperature_C", "T ring", "°C", 3),
    ...extra("clearance_inner_um", "c inner (hot)", "µm", 3),
    ...extra("clearance_outer_um", "c outer (hot)", "µm", 3));
  return h("div.speed-points",
    h("p.muted.small", `Pairs are ${bearings.join(" / ")}. Fidelity ${summary.fidelity || "—"}`,
      summary.wall_time_s != null ? `, computed in ${fmtDuration(summary.wall_time_s)}` : "",
      builds.length ? ` by engine build ${builds.join(", ")}.` : "."),
    builds.length > 1 ? h("p.warn#engine-builds", `Computed by ${builds.length} engine builds (workers on different `
      + "versions): its speed points may not be comparable with each other.") : null,
    h("div.table-scroll", h("table.data.compact#speed-points",
      h("thead", h("tr", cols.map(([l, u]) => h("th.num", l, " ", h("span.unit", `[${u}]`))))),
      h("tbody", pts.map((p) => h("tr", cols.map(([, , f]) => h("td.num", f(p)))))))));
}

const PEAK_TABLES = new WeakMap();  // results section → its peaks table (kept across redraws)

function peakRows(summary) {
  const rows = [];
  for (const p of summary.speed_points || []) {
    for (const pk of p.peaks || []) rows.push({ speed_rpm: p.speed_rpm, ...pk, _i: rows.length });
  }
  return rows;
}

function peaksTable(rows) {
  const table = dataTable([
    { key: "speed_rpm", label: "speed", unit: "rpm", numeric: true, render: (r) => fmtNum(r.speed_rpm) },
    { key: "frequency_Hz", label: "frequency", unit: "Hz", numeric: true, render: (r) => fmtNum(r.frequency_Hz, 4) },
    { key: "amplitude_mm_s", label: "amplitude", unit: "mm/s", numeric: true, render: (r) => fmtNum(r.amplitude_mm_s, 3) },
    { key: "label", label: "label" },
    { key: "location", label: "location" },
  ], rows, { rowKey: (r) => r._i, filterPlaceholder: "Filter peaks (e.g. 1X turbine, 100000)…" });
  table.el.id = "peaks";
  table.el.querySelector(".table-scroll").classList.add("limit");
  return table;
}
