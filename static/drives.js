/* ExoCrutch: the drives panel (issue 28).
 *
 * A card under the verdict strip: the drive preset (GET /api/v1/drives: "none", the
 * catalogue's presets, "custom"; choosing one sets drives.preset through window.exo.apply,
 * app.js), the sizing table of the step (the payload's `sizing`, app/sizing_table.py: need vs
 * rating vs margin of peak, RMS, speed and power per actuator, energy per step, Wh per km) with
 * a CSV download, and the torque–speed plane of one actuator (the payload's `torque_speed`,
 * app/sizing_figures.py), drawn with Plotly's public API. Redrawn after every render
 * ("exo:rendered", app.js). Per-actuator drive fields are set through the API or
 * `--set drives.tau5.peak=…` (custom preset).
 */
(() => {
  "use strict";

  const D = { catalogue: null, actuator: "tau5" };
  window.exoDrives = D; // for tests
  window.exo.planeActuator = () => D.actuator; // the plane app.js fetches as a part
  window.exo.planeInView = () => D.inView; // ... with a scenario's answer when in view

  const style = document.createElement("style");
  style.textContent = `
    .drives { margin: 8px 0; padding: 8px 12px; font-size: 13px; }
    .drives .bar { display: flex; align-items: center; gap: 10px; flex-wrap: wrap; }
    .drives table { width: 100%; border-collapse: collapse; margin-top: 6px; font-size: 12px; }
    .drives td, .drives th { padding: 2px 5px; text-align: right; border-bottom: 1px solid #2a3b52; }
    .drives td:first-child, .drives th:first-child { text-align: left; }
    .drives tr.bad td { color: #ff8a80; }
    .drives .plot { height: 360px; margin-top: 6px; background: #fff; }
  `;
  document.head.append(style);

  function el(tag, attrs = {}, ...kids) {
    const e = document.createElement(tag);
    for (const [k, v] of Object.entries(attrs)) {
      if (k === "text") e.textContent = v;
      else if (k === "class") e.className = v;
      else if (k.startsWith("on")) e.addEventListener(k.slice(2), v);
      else if (v !== null && v !== undefined) e.setAttribute(k, v);
    }
    e.append(...kids);
    return e;
  }

  const fmt = (v, digits = 4) => (v === null || v === undefined ? "–"
    : typeof v === "number" ? Number(v.toPrecision(digits)).toString() : String(v));
  const pct = (m) => (m === null || m === undefined ? "–" : `${(100 * m).toFixed(0)} %`);

  const preset = el("select", { "data-testid": "drives-preset", "aria-label": "drive preset",
    onchange: () => window.exo && window.exo.apply("drives.preset", preset.value) });
  const actuator = el("select", { "data-testid": "drives-actuator", "aria-label": "actuator",
    onchange: () => { D.actuator = actuator.value; draw(true); } });
  const totals = el("span", { "data-testid": "drives-totals", "aria-live": "polite" });
  const csvButton = el("button", { type: "button", "data-testid": "drives-csv", text: "CSV",
    title: "Download the sizing table as CSV", onclick: () => download() });
  const head = ["actuator", "limit", "peak need", "peak rating", "margin", "RMS need", "continuous",
    "margin", "speed need", "max speed", "margin", "power need W", "max power W", "margin",
    "energy J", "fits"];
  const table = el("table", { "data-testid": "drives-table" },
    el("thead", {}, el("tr", {}, ...head.map((h) => el("th", { text: h })))), el("tbody"));
  const plot = el("div", { class: "plot", "data-testid": "drives-plot", "data-part": "torque_speed" });
  const section = el("section", { class: "card drives", id: "drives", "data-testid": "drives" },
    el("div", { class: "bar" }, el("strong", { text: "Drives" }), el("label", { text: "preset " }, preset),
      el("label", { text: "torque–speed of " }, actuator), csvButton, totals),
    table, plot);
  const anchor = document.getElementById("fixes") || document.getElementById("verdicts");
  if (anchor) anchor.after(section);

  fetch("/api/v1/drives").then((r) => r.json()).then((cat) => {
    D.catalogue = cat;
    for (const p of cat.presets) preset.append(el("option", { value: p.id, text: p.id, title: p.description }));
    draw();
  });

  function rowCells(r) {
    // issue 32: the bound's label (its control's) and the failing limits in words, not paths or codes
    const source = window.exo?.controls?.get(r.bound_source)?.spec?.label || r.bound_source.split(".").pop();
    const texts = window.exo?.config?.reason_codes || {};
    const limits = (r.limits || "").split(" ").filter(Boolean).map((c) => texts[c] || c.replace(/_/g, " ")).join(" ");
    return [r.actuator, source, r.peak_need, r.peak_rating, pct(r.peak_margin), r.rms_need,
      r.rms_rating, pct(r.rms_margin), r.speed_need, r.speed_rating, pct(r.speed_margin),
      r.power_W_need, r.power_W_rating, pct(r.power_W_margin), r.energy_J,
      r.fits === null ? "–" : r.fits ? "yes" : `no: ${limits}`];
  }

  function download() {
    const sz = window.exo?.data?.sizing;
    if (!sz) return;
    const cols = Object.keys(sz.rows[0] || {});
    const lines = [cols.join(",")].concat(sz.rows.map((r) => cols.map((c) => (r[c] ?? "")).join(",")));
    lines.push(`# per_step_J,${sz.per_step_J}`, `# Wh_per_km,${sz.Wh_per_km}`);
    const a = el("a", { href: URL.createObjectURL(new Blob([lines.join("\n") + "\n"], { type: "text/csv" })),
      download: "exocrutch-sizing.csv" });
    a.click();
    URL.revokeObjectURL(a.href);
  }

  // The torque-speed plane is drawn while the section is on screen: its Plotly.react took
  // 20-60 ms of every slider change (issue 33) with the section scrolled away; a change made
  // meanwhile is drawn when it comes into view. The table and totals are drawn every time.
  D.inView = false;
  D.planeStale = false;
  new IntersectionObserver((entries) => {
    D.inView = entries.some((e) => e.isIntersecting);
    if (D.inView && D.planeStale) drawPlane();
  }).observe(plot);

  // The planes come with the page's parts (app.js, issue 33): asked for when missing, drawn
  // when they arrive ("exo:parts").
  // When only numbers changed (the same traces and styles), Plotly relays out the axis ranges
  // if they changed (the server rounds their ends, figures/sizing.py nice_up) and redraws the
  // traces alone: a Plotly.react of the plane took 30-50 ms of every slider change with the
  // plane in view (issue 33).
  const PLANE_CONFIG = { displayModeBar: false, responsive: true };
  const ranges = (lay) => ({ "xaxis.range": lay.xaxis.range, "yaxis.range": lay.yaxis.range });
  // The axes drawn are kept while the new ones fit inside them and span at least KEEP of
  // them; outgrown, they grow GROW times past the new end (a slider moving on crosses fewer
  // ends). Null: keep them.
  const KEEP = 0.5, GROW = 1.25;
  function keptRanges(want, drawn) {
    const out = {};
    for (const [k, [lo, hi]] of Object.entries(want)) {
      const [dlo, dhi] = drawn[k] || [NaN, NaN];
      if (hi <= dhi && lo >= dlo && hi - lo >= KEEP * (dhi - dlo)) continue;
      out[k] = hi > dhi ? [lo * GROW, hi * GROW] : [lo, hi];
    }
    return Object.keys(out).length ? out : null;
  }
  const planeKey = (spec) => {
    const { xaxis, yaxis, ...rest } = spec.layout;
    const axes = [xaxis, yaxis].map(({ range, ...a }) => a);
    return JSON.stringify([rest, axes, spec.data.map(({ x, y, ...tr }) => tr)]);
  };
  async function drawPlane() {
    const data = window.exo?.data;
    if (data?.sizing && !data.torque_speed?.[D.actuator]) { window.exo.requestParts([window.exo.planePart()]); return; }
    D.planeStale = false;
    const spec = data?.torque_speed?.[D.actuator];
    if (!spec || !window.Plotly) return;
    const key = planeKey(spec);
    if (key === D.planeKey && plot.data) {
      const r = keptRanges(ranges(spec.layout), ranges(plot.layout));
      if (r) await Plotly.relayout(plot, r);
      await window.exo.redrawData(plot, spec.data.map((tr) => ({ x: tr.x, y: tr.y })));
      return;
    }
    D.planeKey = key;
    await Plotly.react(plot, spec.data, spec.layout, PLANE_CONFIG);
  }

  function draw(now = false) {
    const data = window.exo?.data;
    const sz = data?.sizing;
    section.hidden = !sz;
    if (!sz) return;
    const current = window.exo.values?.drives?.preset ?? "none";
    if (preset.options.length) preset.value = current;
    const names = sz.rows.map((r) => r.actuator);  // tau4 only for a concept with a lumbar motor
    if ([...actuator.options].map((o) => o.value).join() !== names.join()) {
      actuator.replaceChildren(...names.map((n) => el("option", { value: n, text: n })));
      if (!names.includes(D.actuator)) D.actuator = "tau5";
      actuator.value = D.actuator;
    }
    const ok = sz.drives_ok === null ? "no drives chosen" : sz.drives_ok ? "every drive fits" : "a drive does not fit";
    totals.textContent = `${ok} · ${fmt(sz.per_step_J)} J per step · ${fmt(sz.Wh_per_km)} Wh/km`;
    const body = table.querySelector("tbody");
    body.innerHTML = "";
    for (const r of sz.rows) {
      body.append(el("tr", { class: r.fits === false ? "bad" : "", "data-actuator": r.actuator },
        ...rowCells(r).map((c) => el("td", { text: typeof c === "number" ? fmt(c) : c ?? "–" }))));
    }
    D.planeStale = true;
    if (now || D.inView) drawPlane();
  }

  window.addEventListener("exo:rendered", draw);
  window.addEventListener("exo:parts", (e) => {
    if (e.detail.parts.includes(window.exo.planePart()) && D.planeStale && D.inView) drawPlane();
  });

})();
