// #/ : the demo design in the editor; below, the designs table and the runs table.

import { h, clear } from "../dom.js";
import { api } from "../api.js";
import { workbench } from "./workbench.js";
import { designsTable, runsTable, ACTIVE } from "../lists.js";

const DRAFT = "ringwhirl.draft";
const PAGE = 100;  // rows of each list at first, and added by "Show more"
const MAX_ROWS = 5000;  // the API's largest page (LIST_LIMIT_MAX)

export async function homePage(ctx, main) {
  const editorSlot = h("section.panel#editor-panel", h("h2", "New design — start from the demo turbocharger"),
    h("p.muted", "Loading the demo design…"));
  const designsSlot = h("section.panel#designs-panel", h("h2", "Designs"), h("p.muted", "Loading…"));
  const runsSlot = h("section.panel#runs-panel", h("h2", "Runs"), h("p.muted", "Loading…"));
  main.append(editorSlot, designsSlot, runsSlot);

  // Lists first (fast), then the editor.
  loadLists(ctx, designsSlot, runsSlot);

  let demo;
  try {
    demo = await api.demo();
  } catch (err) {
    clear(editorSlot).append(h("h2", "New design"), h("p.error", `Could not load the demo design: ${err.message}`));
    return;
  }
  if (!ctx.alive()) return;
  let initial = demo;
  const draft = sessionStorage.getItem(DRAFT);
  if (draft) {
    try { initial = JSON.parse(draft); } catch { /* ignore */ }
  }
  const wb = workbench(ctx, { spec: initial, draftKey: DRAFT, resetLabel: "Reset to demo",
    onReset: (editor) => editor.setSpec(demo) });
  clear(editorSlot).append(
    h("div.panel-head", h("h2", "New design"),
      h("span.muted", draft ? "Restored your unsaved draft. " : "The demo turbocharger, editable. ",
        "Units come from the field names; the API checks every rule on submit."),
      h("a.small.jump", { href: "#/", onclick: (e) => { e.preventDefault(); designsSlot.scrollIntoView({ behavior: "smooth" }); } },
        "↓ designs & runs")),
    wb.el);
}

async function loadLists(ctx, designsSlot, runsSlot) {
  let dTable = null;
  let rTable = null;
  const compareBtn = h("button#compare-selected.secondary", { type: "button", disabled: true }, "Compare selected");
  compareBtn.addEventListener("click", () => {
    const ids = rTable.selected().sort((a, b) => a - b);
    if (ids.length >= 2) location.hash = `#/compare?runs=${ids.join(",")}`;
  });
  const onSelect = (ids) => {
    compareBtn.disabled = ids.length < 2;
    compareBtn.textContent = ids.length ? `Compare selected (${ids.length})` : "Compare selected";
  };

  // The newest PAGE designs and runs; "Show more" adds a page (the API serves the newest first).
  const limits = { designs: PAGE, runs: PAGE };
  const more = { designs: moreLine("designs"), runs: moreLine("runs") };
  function moreLine(what) {
    const text = h("span");
    const btn = h(`button#more-${what}.secondary.small`, { type: "button" }, `Show ${PAGE} more`);
    btn.addEventListener("click", () => { limits[what] = Math.min(limits[what] + PAGE, MAX_ROWS); refresh(); });
    return { el: h(`p.muted.more#more-${what}-line`, { hidden: true }, text, " ", btn), text, btn };
  }
  const showMore = (what, n) => {
    more[what].el.hidden = n < limits[what];  // (a shorter page is the last)
    more[what].btn.hidden = limits[what] >= MAX_ROWS;
    more[what].text.textContent = `Showing the newest ${n} ${what} (the filter searches these)` +
      (limits[what] >= MAX_ROWS ? "; older ones through the API (before_id)." : ".");
  };

  let poll = 0;  // (a refresh makes pending polls and answers stale: one poll at a time)
  const schedule = (ms) => {
    const mine = poll;
    ctx.timer(() => { if (mine === poll) refresh(); }, ms);
  };
  const refresh = async () => {
    const mine = ++poll;
    let designs, runs;
    try {
      [designs, runs] = await Promise.all([api.designs(limits.designs), api.runs(null, limits.runs)]);
    } catch (err) {
      if (!ctx.alive() || mine !== poll) return;
      if (!dTable) clear(designsSlot).append(h("h2", "Designs"), h("p.error", `Could not load: ${err.message}`));
      if (!rTable) clear(runsSlot).append(h("h2", "Runs"), h("p.error", `Could not load: ${err.message}`));
      schedule(10000);
      return;
    }
    if (!ctx.alive() || mine !== poll) return;  // (a later refresh answers instead)
    if (!dTable) {
      dTable = designsTable(designs);
      clear(designsSlot).append(h("h2", "Designs"), dTable.el, more.designs.el);
    } else dTable.update(designs);
    if (!rTable) {
      rTable = runsTable(runs, { onSelect, toolbar: compareBtn });
      clear(runsSlot).append(h("h2", "Runs"), rTable.el, more.runs.el);
    } else rTable.update(runs);
    showMore("designs", designs.length);
    showMore("runs", runs.length);
    // Keep the lists live while something is running.
    schedule(runs.some((r) => ACTIVE.has(r.status)) ? 2000 : 15000);
  };
  await refresh();
}
