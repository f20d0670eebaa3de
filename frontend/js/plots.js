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

/** A card with a div[data-figure=name]; call drawInto(card, fig) when the figure arrives. */
export function figureCard(name, extra) {
  const plot = h("div.plot", { "data-figure": name, role: "img", "aria-label": figureTitle(name) });
  const card = h("figure.figure-card", { "data-card": name },
    h("figcaption", h("span", figureTitle(name)), extra || null), plot);
  card.plot = plot;
  return card;
}

/** Draw a backend-built Plotly figure into div; adds class "drawn" once Plotly has rendered. */
export async function drawFigure(div, fig) {
  const Plotly = await loadPlotly();
  const data = (fig.data || []).map((t) => (GL_FALLBACK[t.type] ? { ...t, type: GL_FALLBACK[t.type] } : t));
  const layout = { ...(fig.layout || {}) };
  // Template names ("plotly_white") are resolved by Python plotly only; plotly.js wants objects.
  if (typeof layout.template === "string") delete layout.template;
  const card = div.closest(".figure-card");
  const caption = card && card.querySelector("figcaption > span");
  if (caption && layout.title) caption.classList.add("sr-only");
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
  await Plotly.newPlot(div, data, layout, { responsive: true, displaylogo: false,
    toImageButtonOptions: { filename: div.dataset.figure || "figure" } });
  div.classList.add("drawn");
  return div;
}

export function figureError(div, err) {
  div.classList.add("failed");
  div.append(h("p.error", `Could not draw this figure: ${err.message || err}`));
}

export function purgeAll(root) {
  if (!window.Plotly || !root) return;
  for (const d of root.querySelectorAll(".js-plotly-plot")) {
    try { window.Plotly.purge(d); } catch { /* ignore */ }
  }
}
