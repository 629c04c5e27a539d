/* ExoCrutch: compare 2–4 scenarios (saved ones ticked in "Saved scenarios", and the current one).
 *
 * POST /api/v1/compare?panels=true → figs. 7, 8, 9 and 11 overlaid, one colour per scenario
 * (the traces of one scenario told apart by dash), and a side-by-side table: the input fields
 * that differ, then the verdicts and key numbers, rows that differ highlighted.
 */
(() => {
  "use strict";

  const COLORS = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd"];
  const DASHES = ["solid", "dash", "dot", "dashdot", "longdash", "longdashdot", "5px,2px"];
  const FIGS = ["fig7", "fig8", "fig9", "fig11"];
  const ROWS = [
    ["contact_ok", "contact maintained (stage 1)"], ["no_slip_crutch", "no slip at crutch tip"],
    ["no_slip_foot", "no slip at stance foot"], ["stage2_feasible", "stage 2 feasible"],
    ["region_inside", "lift-off guaranteed"], ["mu_crutch", "critical μ crutch"],
    ["mu_foot", "critical μ foot"], ["lambda_n_min", "min λn crutch [N]"],
    ["foot_normal_min", "min foot normal force [N]"], ["sdot0", "ṡ0 [1/s]"],
    ["stage2_duration_s", "stage-2 duration [s]"], ["total_mass_kg", "total mass [kg]"],
  ];
  const C = { result: null };
  window.exoCompare = C; // for tests

  const style = document.createElement("style");
  style.textContent = `
    .compare-card { padding: 10px 12px; margin-bottom: 12px; }
    .compare-card[hidden] { display: none; }
    .compare-plots { display: grid; grid-template-columns: repeat(auto-fill, minmax(460px, 1fr)); gap: 8px; }
    .compare-table td.differs, .compare-table tr.differs td { background: #fff4ce; font-weight: 600; }
    .compare-table { font-size: 12.5px; }
    .swatch { display: inline-block; width: 10px; height: 10px; border-radius: 2px; margin-right: 4px; }
  `;
  document.head.append(style);

  const $ = (sel, root = document) => root.querySelector(sel);
  const el = (...args) => window.exoWorkflow.el(...args); // workflow.js loads first
  const fmt = (v) => (v === null || v === undefined ? "–" : typeof v === "boolean" ? (v ? "yes" : "no")
    : typeof v === "number" ? String(Number(v.toPrecision(4))) : Array.isArray(v) ? v.map(fmt).join(", ") : String(v));
  const get = (obj, path) => path.split(".").reduce((o, k) => (o == null ? o : o[k]), obj);

  // One panel's overlay: every scenario's traces (bounds and fills left out) in its colour.
  function overlay(fid, items) {
    const data = [];
    items.forEach((it, k) => {
      let n = 0;
      for (const tr of it.panels[fid].data) {
        if (tr.legendgroup === "tb" || tr.legendgroup === "fb" || tr.fill || !String(tr.mode || "lines").includes("lines")) continue;
        data.push({ ...tr, name: `${it.name}: ${tr.name || ""}`, legendgroup: "s" + k, showlegend: true, visible: true,
          line: { ...(tr.line || {}), color: COLORS[k], dash: DASHES[n++ % DASHES.length] } });
      }
    });
    const layout = { ...items[0].panels[fid].layout, annotations: [], autosize: true, width: undefined, uirevision: undefined };
    for (const [k, ax] of Object.entries(layout)) if (/^[xy]axis\d*$/.test(k)) layout[k] = { ...ax, range: undefined, autorange: true };
    layout.legend = { ...(layout.legend || {}), font: { size: 10 } };
    return { data, layout };
  }

  function table(out) {
    const items = out.scenarios;
    const head = el("tr", {}, el("th", { text: "" }), ...items.map((it, k) =>
      el("th", {}, el("span", { class: "swatch", style: `background:${COLORS[k]}` }), it.name)));
    const rows = [];
    for (const path of out.differences) {
      rows.push(el("tr", { class: "differs", "data-field": path }, el("td", {}, el("code", { text: path })),
        ...items.map((it) => el("td", { class: "num", text: fmt(get(it.scenario, path)) }))));
    }
    const extra = Object.keys(items[0].summary).filter((k) => typeof items[0].summary[k] === "boolean" && !ROWS.some(([r]) => r === k));
    for (const [key, label] of [...ROWS, ...extra.map((k) => [k, k.replace(/_/g, " ")])]) {
      const vals = items.map((it) => it.summary[key]);
      const differs = vals.some((v) => JSON.stringify(v) !== JSON.stringify(vals[0]));
      rows.push(el("tr", { class: differs ? "differs" : "", "data-summary": key }, el("td", { text: label }),
        ...vals.map((v) => el("td", { class: "num", text: fmt(v) }))));
    }
    return el("table", { class: "table compare-table", "data-testid": "compare-table" }, el("thead", {}, head), el("tbody", {}, ...rows));
  }

  async function run() {
    const card = $("#compare");
    const msg = $("[data-testid=compare-error]");
    msg.textContent = "";
    const ticked = [...document.querySelectorAll("[data-compare]:checked")].map((c) => ({ id: c.dataset.compare }));
    const withCurrent = $("[data-testid=compare-current]").checked;
    const s = window.exo;
    const scenarios = [...(withCurrent ? [window.exoWorkflow.partial(s.values, s.config.defaults)] : []), ...ticked];
    if (scenarios.length < 2 || scenarios.length > 4) { msg.textContent = "Tick 2–4 scenarios (saved ones, and/or the current one)."; return; }
    let out;
    try {
      out = await window.exoWorkflow.api("POST", "/api/v1/compare?panels=true", { scenarios });
    } catch (e) { msg.textContent = e.message; return; }
    if (withCurrent) out.scenarios[0].name = "current";
    C.result = out;
    card.hidden = false;
    const plots = $(".compare-plots", card);
    plots.replaceChildren();
    const drawn = FIGS.map((fid) => {
      const div = el("div", { class: "plot", id: "compare-" + fid, "data-testid": "compare-" + fid });
      plots.append(div);
      const o = overlay(fid, out.scenarios);
      return Plotly.react(div, o.data, o.layout, { displaylogo: false, responsive: true });
    });
    $(".compare-table-wrap", card).replaceChildren(table(out));
    await Promise.all(drawn);
    card.dataset.ready = String((Number(card.dataset.ready) || 0) + 1);
  }

  function build() {
    const card = el("section", { class: "card compare-card", id: "compare", hidden: true, "aria-label": "Comparison" },
      el("div", { class: "card-head" }, el("h2", { text: "Comparison" }),
        el("button", { type: "button", text: "Close", onclick: () => { $("#compare").hidden = true; } })),
      el("div", { class: "compare-table-wrap" }), el("div", { class: "compare-plots" }));
    $("main").prepend(card);
    const saved = document.querySelector("details[data-group=saved]");
    saved.append(el("div", { class: "wf-row" },
      el("label", { class: "inline" }, el("input", { type: "checkbox", checked: true, "data-testid": "compare-current" }), "current"),
      el("button", { type: "button", text: "Compare ticked", "data-testid": "compare", onclick: run })),
    el("div", { class: "err", role: "alert", "data-testid": "compare-error" }));
  }

  window.addEventListener("exo:init", build); // after workflow.js has built "Saved scenarios"
})();
