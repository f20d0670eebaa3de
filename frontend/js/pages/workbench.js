// Editor + "Submit run" bar, shared by the home page (demo design) and a stored design's page.

import { h } from "../dom.js";
import { api, ApiError } from "../api.js";
import { designEditor } from "../editor.js";

/**
 * opts: {spec, designId?: stored design this spec came from, draftKey?: sessionStorage key}
 * Submitting: unchanged stored design -> POST /designs/{id}/runs; otherwise POST /designs first.
 */
export function workbench(ctx, opts) {
  let dirty = false;
  const editor = designEditor(opts.spec, {
    onChange: () => {
      dirty = true;
      if (opts.draftKey) {
        try { sessionStorage.setItem(opts.draftKey, JSON.stringify(editor.getSpec())); } catch { /* JSON mode mid-edit */ }
      }
    },
  });
  const status = h("span#submit-status.submit-status", { role: "status" });
  const fidelity = h("select#run-fidelity", { title: "fidelity of the run" },
    h("option", { value: "" }, "fidelity as in design"),
    h("option", { value: "quick" }, "quick"), h("option", { value: "full" }, "full"));
  const fanOut = h("input#run-fan-out", { type: "checkbox" });
  const fanOutLabel = h("label.inline", { title: "one task per speed point, each from a fresh start: several workers finish sooner" },
    fanOut, " fan out speed points");
  const submit = h("button#submit-run.primary", { type: "submit" }, "Submit run");
  const reset = opts.onReset ? h("button.secondary", { type: "button", onclick: () => {
    if (opts.draftKey) sessionStorage.removeItem(opts.draftKey);
    opts.onReset(editor);
    dirty = false;
    status.textContent = "";
  } }, opts.resetLabel || "Reset") : null;

  const form = h("form.workbench", { novalidate: true },
    h("div.actionbar", submit, fidelity, fanOutLabel, editor.toggle, reset, status),
    editor.el);

  // Enter in a value field must not submit a run.
  form.addEventListener("keydown", (e) => {
    if (e.key === "Enter" && e.target instanceof HTMLInputElement && e.target.type !== "submit") e.preventDefault();
  });

  form.addEventListener("submit", async (e) => {
    e.preventDefault();
    let spec;
    try {
      spec = editor.getSpec();
    } catch (err) {
      editor.showErrors([], `The JSON does not parse: ${err.message}`);
      return;
    }
    submit.disabled = true;
    status.className = "submit-status";
    try {
      let designId = opts.designId;
      if (designId == null || dirty) {
        status.textContent = "Storing design…";
        const name = (spec.name && String(spec.name).trim()) || "design";
        const created = await api.createDesign(name, spec);
        designId = created.id;
      }
      editor.showErrors([]);
      status.textContent = `Design #${designId} stored; submitting run…`;
      const run = await api.submitRun(designId, fidelity.value || undefined, fanOut.checked);
      if (!ctx.alive()) return;
      if (opts.draftKey) sessionStorage.removeItem(opts.draftKey);
      location.hash = `#/runs/${run.id}`;
    } catch (err) {
      if (!ctx.alive()) return;
      status.className = "submit-status error";
      if (err instanceof ApiError && err.status === 422 && err.items.length) {
        editor.showErrors(err.items);
        status.textContent = `Not submitted: ${err.items.length} validation error${err.items.length === 1 ? "" : "s"} (see the fields).`;
      } else {
        editor.showErrors([], `Submitting failed — ${err.message}`);
        status.textContent = "Not submitted.";
      }
    } finally {
      submit.disabled = false;
    }
  });

  return { el: form, editor };
}
