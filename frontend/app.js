// Ringwhirl dashboard: hash router (#/, #/designs/5, #/runs/12, #/compare?runs=3,4).
// Plain ES modules, no build step; plotly.js is loaded from /static/node_modules on first use.

import { h, clear } from "./js/dom.js";
import { api } from "./js/api.js";
import { purgeAll } from "./js/plots.js";
import { homePage } from "./js/pages/home.js";
import { designPage } from "./js/pages/design.js";
import { runPage } from "./js/pages/run.js";
import { comparePage } from "./js/pages/compare.js";
import { studiesPage, studyPage } from "./js/pages/studies.js";

const main = document.getElementById("app");
let current = null;

/** Per-page context: timers die and late responses are dropped when the route changes. */
function newContext() {
  const timers = new Set();
  const ctx = {
    live: true,
    alive: () => ctx.live,
    timer(fn, ms) {
      if (!ctx.live) return;
      const t = setTimeout(() => { timers.delete(t); if (ctx.live) fn(); }, ms);
      timers.add(t);
    },
    dispose() {
      ctx.live = false;
      for (const t of timers) clearTimeout(t);
      timers.clear();
    },
  };
  return ctx;
}

export function parseHash(hash) {
  const raw = (hash || "").replace(/^#/, "") || "/";
  const [pathPart, queryPart = ""] = raw.split("?");
  const parts = pathPart.split("/").filter(Boolean);
  return { parts, query: new URLSearchParams(queryPart) };
}

function route() {
  if (current) current.dispose();
  purgeAll(main);
  clear(main);
  const ctx = newContext();
  current = ctx;
  const { parts, query } = parseHash(location.hash);
  const [section, id] = parts;
  const num = id !== undefined && /^\d+$/.test(id) ? Number(id) : null;
  let page;
  let nav = "home";
  if (!section) {
    document.title = "Ringwhirl — designs & runs";
    page = homePage(ctx, main);
  } else if (section === "runs" && num !== null) {
    document.title = `Ringwhirl — run #${num}`;
    page = runPage(ctx, main, num);
    nav = "";
  } else if (section === "designs" && num !== null) {
    document.title = `Ringwhirl — design #${num}`;
    page = designPage(ctx, main, num);
    nav = "";
  } else if (section === "studies" && num !== null) {
    document.title = `Ringwhirl — study #${num}`;
    page = studyPage(ctx, main, num, query);
    nav = "studies";
  } else if (section === "studies") {
    document.title = "Ringwhirl — studies";
    page = studiesPage(ctx, main);
    nav = "studies";
  } else if (section === "compare") {
    document.title = "Ringwhirl — compare";
    page = comparePage(ctx, main, query);
    nav = "compare";
  } else {
    main.append(h("h1", "Not found"), h("p", "No page at ", h("code", location.hash), ". ", h("a", { href: "#/" }, "Home")));
  }
  for (const a of document.querySelectorAll("[data-nav]")) a.classList.toggle("active", a.dataset.nav === nav);
  if (page && page.catch) {
    page.catch((err) => {
      console.error(err);
      if (ctx.alive()) main.append(h("p.error.big", `This page failed: ${err.message}`));
    });
  }
  window.scrollTo(0, 0);
}

async function health() {
  const el = document.getElementById("health");
  let hs;
  try {
    hs = await api.health();
  } catch (err) {  // 503 "degraded" carries the checks; anything else: unreachable
    if (err.status === 503 && err.body && typeof err.body === "object") hs = err.body;
    else {
      el.textContent = "API unreachable";
      el.className = "health bad";
      el.title = err.message;
      setTimeout(health, 30000);
      return;
    }
  }
  const bad = Object.entries(hs).filter(([k, v]) => k !== "status" && v !== "ok").map(([k, v]) => `${k}: ${v}`);
  // the workers online (any machine) and the queue: a run waits while there are none
  const ws = await api.workers().catch(() => null);
  const live = ws ? ws.workers.filter((w) => !w.stopping) : [];
  const split = ws && ws.engine_versions.length > 1;
  el.textContent = (bad.length ? `degraded (${bad.join(", ")})` : "API ok") + (ws == null ? " · workers unknown"
    : ` · ${live.length ? `${live.length} worker${live.length === 1 ? "" : "s"}` : "no worker online"} · ${ws.queued_jobs} queued`
      + (split ? ` · ${ws.engine_versions.length} engine versions` : ""));
  el.className = bad.length || !live.length || split ? "health warn" : "health ok";
  el.title = [JSON.stringify(hs), ...(ws ? ws.workers.map((w) =>
    `${w.node}${w.stopping ? " (stopping)" : ""}: ${w.concurrency ?? "?"} processes, ${w.threading_layer}, `
    + `${w.film_threads ?? "?"} film threads, engine ${w.engine_version}`) : [])].join("\n");
  setTimeout(health, 30000);
}

window.addEventListener("hashchange", route);
route();
health();
