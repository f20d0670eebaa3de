// #/designs/{id} : a stored design in the editor (submit a run of it, or of an edited copy)
// and its runs.

import { h, clear, fmtTime } from "../dom.js";
import { api } from "../api.js";
import { workbench } from "./workbench.js";
import { runsTable, ACTIVE } from "../lists.js";
import { figureCard, drawFigure, figureError } from "../plots.js";

export async function designPage(ctx, main, id) {
  main.append(h("p.muted", `Loading design #${id}…`));
  let design;
  try {
    design = await api.design(id);
  } catch (err) {
    clear(main).append(h("h1", `Design #${id}`), h("p.error.big", `Could not load the design: ${err.message}`));
    return;
  }
  if (!ctx.alive()) return;
  const runsSlot = h("section.panel", h("h2", "Runs of this design"), h("p.muted", "Loading…"));
  const wb = workbench(ctx, { spec: design.spec, designId: design.id, resetLabel: "Revert edits",
    onReset: (editor) => editor.setSpec(design.spec) });
  const jsonLink = h("a", { href: `/api/v1/designs/${design.id}`, download: `design_${design.id}.json` }, "spec JSON");
  const structSlot = h("section.panel#structure-panel", h("h2", "Rotor: Campbell diagram and mode shapes"),
    h("p.muted", "Computing…"));
  clear(main).append(
    h("div.page-head", h("h1", `Design #${design.id} — ${design.name}`),
      h("span.muted", `created ${fmtTime(design.created_at)} · `, jsonLink)),
    h("section.panel", h("p.muted.small", "Submit runs this design as stored; after edits a new design is stored first (the original stays unchanged)."), wb.el),
    runsSlot, structSlot);
  loadStructure(ctx, structSlot, design.id);

  let table = null;
  const compareBtn = h("button.secondary", { type: "button", disabled: true }, "Compare selected");
  compareBtn.addEventListener("click", () => {
    const ids = table.selected().sort((a, b) => a - b);
    if (ids.length >= 2) location.hash = `#/compare?runs=${ids.join(",")}`;
  });
  const refresh = async () => {
    let runs;
    try { runs = await api.runs(design.id, 5000); } catch (err) {  // (all but a rare design's)
      if (ctx.alive() && !table) clear(runsSlot).append(h("h2", "Runs of this design"), h("p.error", err.message));
      return;
    }
    if (!ctx.alive()) return;
    if (!table) {
      table = runsTable(runs, { showDesign: false, toolbar: compareBtn,
        onSelect: (ids) => { compareBtn.disabled = ids.length < 2; } });
      clear(runsSlot).append(h("h2", "Runs of this design"), table.el);
    } else table.update(runs);
    ctx.timer(refresh, runs.some((r) => ACTIVE.has(r.status)) ? 2000 : 15000);
  };
  refresh();
}

async function loadStructure(ctx, slot, id) {
  let body;
  try {
    body = await api.designStructure(id);
  } catch (err) {
    if (ctx.alive()) clear(slot).append(h("h2", "Rotor: Campbell diagram and mode shapes"), h("p.error", err.message));
    return;
  }
  if (!ctx.alive()) return;
  const crit = body.critical_speeds_rpm.length
    ? `1X critical speeds: ${body.critical_speeds_rpm.map((s) => `${Math.round(s).toLocaleString()} rpm`).join(", ")}.`
    : "No 1X critical speed in the range.";
  const cards = Object.keys(body.figures).map((name) => figureCard(name));
  clear(slot).append(h("h2", "Rotor: Campbell diagram and mode shapes"),
    h("p.muted.small", `Rotor alone — supports: ${body.supports}. ${crit} `,
      body.figures.campbell_floating_rings ? "Third figure: rotor + rings on the four films linearized at the static equilibrium (rigid housing); circled modes are unstable (oil whirl)." : "The film-supported Campbell diagram is unavailable for this design (no static equilibrium)."),
    h("div.figure-grid", ...cards));
  for (const card of cards) {
    drawFigure(card.plot, body.figures[card.plot.dataset.figure]).catch((err) => figureError(card.plot, err));
  }
}
