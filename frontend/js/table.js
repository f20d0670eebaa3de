// A small sortable, filterable data table.
//
// columns: [{key, label, unit?, value?(row) -> sortable value, render?(row) -> Node|string,
//            numeric?: bool, title?}]
// options: {filter: true, selectable: true, rowKey: (row)=>id, onSelect(ids), empty: "text",
//           sort: {key, dir}}

import { h, clear } from "./dom.js";

export function dataTable(columns, rows, options = {}) {
  const state = {
    rows: rows || [],
    sortKey: options.sort ? options.sort.key : null,
    sortDir: options.sort ? options.sort.dir : 1,
    filter: "",
    selected: new Set(options.selected || []),
  };
  const rowKey = options.rowKey || ((r) => r.id);
  const valueOf = (col, row) => (col.value ? col.value(row) : row[col.key]);
  const textOf = (col, row) => {
    const v = valueOf(col, row);
    return v === null || v === undefined ? "" : String(v);
  };

  const tbody = h("tbody");
  const headCells = columns.map((col) => {
    const th = h("th", { scope: "col", "data-key": col.key, class: col.numeric ? "num" : "",
      title: col.title || "Click to sort", tabindex: "0" },
      col.label, col.unit ? [" ", h("span.unit", `[${col.unit}]`)] : null);
    const activate = () => {
      if (state.sortKey === col.key) state.sortDir = -state.sortDir;
      else { state.sortKey = col.key; state.sortDir = 1; }
      paint();
    };
    th.addEventListener("click", activate);
    th.addEventListener("keydown", (e) => { if (e.key === "Enter" || e.key === " ") { e.preventDefault(); activate(); } });
    return th;
  });
  const selectAll = options.selectable
    ? h("input", { type: "checkbox", title: "Select all shown", "aria-label": "select all" })
    : null;
  const headRow = h("tr", selectAll ? h("th.sel", selectAll) : null, headCells);
  const table = h("table.data", h("thead", headRow), tbody);
  const count = h("span.count.muted");
  const filterBox = options.filter === false ? null : h("input.filter", {
    type: "search", placeholder: options.filterPlaceholder || "Filter…",
    "aria-label": "filter table",
    oninput: (e) => { state.filter = e.target.value.trim().toLowerCase(); paint(); },
  });
  const toolbar = h("div.table-toolbar", filterBox, count, options.toolbar || null);
  const root = h("div.table-wrap", toolbar, h("div.table-scroll", table));

  function visibleRows() {
    let out = state.rows;
    if (state.filter) {
      const terms = state.filter.split(/\s+/);
      out = out.filter((r) => {
        const hay = columns.map((c) => textOf(c, r)).join(" ").toLowerCase();
        return terms.every((t) => hay.includes(t));
      });
    }
    if (state.sortKey) {
      const col = columns.find((c) => c.key === state.sortKey);
      if (col) {
        out = [...out].sort((a, b) => state.sortDir * compare(valueOf(col, a), valueOf(col, b)));
      }
    }
    return out;
  }

  function paint() {
    for (const th of headCells) {
      const on = th.dataset.key === state.sortKey;
      th.setAttribute("aria-sort", on ? (state.sortDir > 0 ? "ascending" : "descending") : "none");
    }
    const vis = visibleRows();
    clear(tbody);
    if (!vis.length) {
      tbody.append(h("tr.empty", h("td", { colspan: columns.length + (selectAll ? 1 : 0) },
        state.rows.length ? "No rows match the filter." : (options.empty || "Nothing yet."))));
    }
    for (const row of vis) {
      const id = rowKey(row);
      const tr = h("tr", { "data-id": id });
      if (selectAll) {
        const cb = h("input", { type: "checkbox", checked: state.selected.has(id),
          "aria-label": `select ${id}`, "data-select": id });
        cb.addEventListener("change", () => {
          if (cb.checked) state.selected.add(id); else state.selected.delete(id);
          notify();
        });
        tr.append(h("td.sel", cb));
      }
      for (const col of columns) {
        const content = col.render ? col.render(row) : textOf(col, row);
        tr.append(h("td", { class: col.numeric ? "num" : "" }, content));
      }
      tbody.append(tr);
    }
    count.textContent = state.filter ? `${vis.length} of ${state.rows.length}` : `${state.rows.length}`;
    if (selectAll) {
      selectAll.checked = vis.length > 0 && vis.every((r) => state.selected.has(rowKey(r)));
    }
  }

  function notify() {
    if (options.onSelect) options.onSelect([...state.selected]);
    if (selectAll) {
      const vis = visibleRows();
      selectAll.checked = vis.length > 0 && vis.every((r) => state.selected.has(rowKey(r)));
    }
  }

  if (selectAll) {
    selectAll.addEventListener("change", () => {
      for (const r of visibleRows()) {
        if (selectAll.checked) state.selected.add(rowKey(r)); else state.selected.delete(rowKey(r));
      }
      paint();
      notify();
    });
  }

  paint();
  return {
    el: root,
    update(newRows) {
      state.rows = newRows || [];
      const ids = new Set(state.rows.map(rowKey));
      for (const id of [...state.selected]) if (!ids.has(id)) state.selected.delete(id);
      paint();
    },
    selected: () => [...state.selected],
  };
}

function compare(a, b) {
  const na = a === null || a === undefined || a === "";
  const nb = b === null || b === undefined || b === "";
  if (na || nb) return na === nb ? 0 : na ? 1 : -1;
  if (typeof a === "number" && typeof b === "number") return a - b;
  return String(a).localeCompare(String(b), "en", { numeric: true });
}
