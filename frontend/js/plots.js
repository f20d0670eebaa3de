// Plotly (from npm, served under /static/node_modules) loaded on first use; figure helpers.

import { h } from "./dom.js";

const PLOTLY_URL = new URL("../node_modules/plotly.js-dist-min/plotly.min.js", import.meta.url).href;
let loading = null;

export function loadPlotly() {
  if (window.Plotly) return Promise.resolve(window.Plotly);
  if (!loading) {
    loading = new Promise((resolve, reject) => {
      const s = document.createElement("script");
      s.src = PLOTLY_URL;
      s.async = true;
      s.onload = () => (window.Plotly ? resolve(window.Plotly) : reject(new Error("Plotly did not load")));
      s.onerror = () => { loading = null; reject(new Error(`could not load ${PLOTLY_URL}`)); };
      document.head.append(s);
    });
  }
  return loading;
}

// Trace types that need WebGL: browsers give a page only 8–16 contexts, so draw them as SVG.
const GL_FALLBACK = { scattergl: "scatter", heatmapgl: "heatmap", scatterpolargl: "scatterpolar" };

const TITLES = {
  cascade_compressor: "Rotor velocity cascade — compressor end",
  cascade_turbine: "Rotor velocity cascade — turbine end",
  ring_speed_ratio: "Ring speed ratio vs speed",
  peak_pressures: "Peak film pressures vs speed",
};

export function figureTitle(name) {
  return TITLES[name] || String(name).replace(/_/g, " ");
}

/** A card with a div[data-figure=name]; call drawFigure(card.plot, fig) when the figure arrives. */
export function figureCard(name, extra) {
  const plot = h("div.plot", { "data-figure": name, role: "img", "aria-label": figureTitle(name) });
  const card = h("figure.figure-card", { "data-card": name },
    h("figcaption", h("span", figureTitle(name)), extra || null), plot);
  card.plot = plot;
  return card;
}

// A Plotly title ("text" or {text}) as plain text, for labels.
const plainTitle = (t) => String((typeof t === "object" && t ? t.text : t) || "")
  .replace(/<[^>]*>/g, " ").replace(/\s+/g, " ").trim();

/** Draw a backend-built Plotly figure into div, or update the one drawn there in place
 * (Plotly.react with a constant layout.uirevision: the user's zoom, pan and hidden legend
 * entries survive new data); adds class "drawn" once Plotly has rendered. */
export async function drawFigure(div, fig) {
  const Plotly = await loadPlotly();
  // traces keyed by name (uid), so a hidden legend entry stays hidden when traces are added
  const seen = {};
  const data = (fig.data || []).map((t, i) => {
    const key = t.name != null ? String(t.name) : `#${i}`;
    seen[key] = (seen[key] || 0) + 1;
    return { uid: seen[key] > 1 ? `${key}#${seen[key]}` : key, ...t,
      ...(GL_FALLBACK[t.type] ? { type: GL_FALLBACK[t.type] } : {}) };
  });
  const layout = { ...(fig.layout || {}) };
  // Template names ("plotly_white") are resolved by Python plotly only; plotly.js wants objects.
  if (typeof layout.template === "string") delete layout.template;
  if (layout.uirevision === undefined) layout.uirevision = div.dataset.figure || "figure";
  const card = div.closest(".figure-card");
  const caption = card && card.querySelector("figcaption > span");
  const title = plainTitle(layout.title);
  if (title) div.setAttribute("aria-label", title);
  if (caption && title) {
    caption.textContent = title;
    caption.classList.add("sr-only");
  }
  if (layout.width === undefined) layout.autosize = true;
  if (layout.height === undefined) layout.height = 380;
  layout.margin = { l: 60, r: 20, t: layout.title ? 40 : 20, b: 50, ...(layout.margin || {}) };
  // A horizontal legend below the plot: pin it to the bottom of the figure (container coords,
  // so it never covers the x-axis title) and give the figure the height its rows need.
  const lg = layout.legend;
  if (lg && lg.orientation === "h" && typeof lg.y === "number" && lg.y < 0 && !lg.yanchor) {
    const names = data.filter((t) => t.showlegend !== false && t.name).map((t) => String(t.name));
    const widthPx = Math.max(300, (div.clientWidth || 560) - 40);
    const entryPx = 48 + 6.6 * Math.max(0, ...names.map((n) => n.length));
    const perRow = Math.max(1, Math.floor(widthPx / entryPx));
    const rows = Math.ceil(names.length / perRow);
    const legendPx = rows * 19 + 8;
    layout.legend = { ...lg, yref: "container", y: 0, yanchor: "bottom" };
    layout.margin = { ...layout.margin, b: 64 + legendPx };
    if (fig.layout.height === undefined) layout.height += legendPx;
  }
  layout.font = { family: "system-ui, -apple-system, 'Segoe UI', Roboto, sans-serif", size: 12,
    ...(layout.font || {}) };
  div.classList.remove("failed");
  div.querySelector(":scope > p.error")?.remove();
  await Plotly.react(div, data, layout, { responsive: true, displaylogo: false,
    toImageButtonOptions: { filename: div.dataset.figure || "figure" } });
  div.classList.add("drawn");
  return div;
}

export function figureError(div, err) {
  if (window.Plotly && div.classList.contains("js-plotly-plot")) window.Plotly.purge(div);
  div.classList.remove("drawn");
  div.classList.add("failed");
  div.querySelector(":scope > p.error")?.remove();
  div.append(h("p.error", `Could not draw this figure: ${err.message || err}`));
}

export function purgeAll(root) {
  if (!window.Plotly || !root) return;
  for (const d of root.querySelectorAll(".js-plotly-plot")) {
    try { window.Plotly.purge(d); } catch { /* ignore */ }
  }
}
