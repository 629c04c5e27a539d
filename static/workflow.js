/* ExoCrutch: the clinician's workflow on the page.
 *
 * - "Patient" group: height, mass, sex and the device's own masses → POST
 *   /api/v1/scenario/patient fills Body (de Leva 1996); presets from /api/v1/ui/config.
 * - Units: a toggle shows efforts per body mass (N·m/kg) and forces in body weights (× BW),
 *   normalised by the patient's mass while Body is the builder's, else by the scenario's total
 *   mass. Angles are shown in degrees by the controls themselves (the API stays SI).
 * - A CSV download for every figure (full resolution, POST /api/v1/figures/<id>/csv).
 * - Saved scenarios: save, open, rename, delete (/api/v1/scenarios); a token asked once and kept
 *   for the tab (sessionStorage) when the server wants one.
 * - Shareable link: the URL carries the fields that differ from the defaults (?gait.d=0.3…),
 *   opening it restores the scenario; "Copy link".
 * - "Report (HTML/PDF)" in the downloads.
 * Hooks into app.js: window.exo (S) with S.setValues, S.load, S.redraw, S.transform and the
 * "exo:init" / "exo:rendered" events.
 */
(() => {
  "use strict";

  const W = { patient: null, normalise: false, last: null };
  window.exoWorkflow = W; // for tests and compare.js

  const style = document.createElement("style");
  style.textContent = `
    .wf-row { display: flex; gap: 6px; align-items: center; margin: 4px 0; flex-wrap: wrap; }
    .wf-row label { font-size: 12.5px; min-width: 7.5em; }
    .wf-row input[type=number] { width: 6.5em; }
    .wf-row input[type=text], .wf-row textarea { flex: 1; min-width: 8em; }
    .wf-note { font-size: 11.5px; color: var(--muted); margin: 4px 0; }
    .wf-saved { list-style: none; padding: 0; margin: 4px 0; font-size: 12.5px; }
    .wf-saved li { display: flex; gap: 4px; align-items: center; padding: 2px 0; border-bottom: 1px solid var(--line); }
    .wf-saved li span { flex: 1; overflow: hidden; text-overflow: ellipsis; white-space: nowrap; }
    .wf-saved button, .wf-box button { font-size: 12px; padding: 2px 6px; }
    .wf-share { width: 100%; font-size: 11px; }
  `;
  document.head.append(style);

  const $ = (sel, root = document) => root.querySelector(sel);
  function el(tag, attrs = {}, ...kids) {
    const e = document.createElement(tag);
    for (const [k, v] of Object.entries(attrs)) {
      if (k === "text") e.textContent = v;
      else if (k.startsWith("on")) e.addEventListener(k.slice(2), v);
      else if (v !== null && v !== undefined && v !== false) e.setAttribute(k, v === true ? "" : v);
    }
    e.append(...kids.filter((k) => k !== null && k !== undefined));
    return e;
  }
  W.el = el;
  const S = () => window.exo;
  const banner = (text) => { const b = $("#banner"); b.hidden = !text; b.textContent = text || ""; };
  const same = (a, b) => JSON.stringify(a) === JSON.stringify(b);

  // ------------------------------------------------------------------ requests with the token

  const TOKEN_KEY = "exocrutch-token";
  async function api(method, url, body, retry = true) {
    const headers = { "Content-Type": "application/json" };
    const token = sessionStorage.getItem(TOKEN_KEY);
    if (token) headers.Authorization = "Bearer " + token;
    const res = await fetch(url, { method, headers, body: body === undefined ? undefined : JSON.stringify(body) });
    if (res.status === 401 && retry) {
      const t = window.prompt("This server needs its API token (EXOCRUTCH_API_TOKEN) to change saved scenarios. It is kept for this tab only.");
      if (t) { sessionStorage.setItem(TOKEN_KEY, t.trim()); return api(method, url, body, false); }
    }
    const text = await res.text();
    let data = null;
    try { data = text ? JSON.parse(text) : null; } catch { data = text; }
    if (!res.ok) {
      const msg = Array.isArray(data?.detail) ? data.detail.map((d) => d.msg).join("; ") : String(text);
      // the message in words only: the status stays on the error (issue 32: no "422:" shown)
      throw Object.assign(new Error(msg), { status: res.status, data });
    }
    return data;
  }
  W.api = api;

  // ------------------------------------------------------------------ patient group

  const DEVICE = ["foot", "shank", "thigh", "pelvis", "trunk"];

  // A number field; with `range` [lo, hi] its accepted range beside the unit, as every control shows.
  function numberRow(id, label, unit, value, step, range) {
    const [min, max] = range || [null, null];
    const text = range ? `${unit} (${min}–${max})` : unit;
    return el("div", { class: "wf-row" }, el("label", { for: id, text: label }),
      el("input", { type: "number", id, step, value, min, max, "data-testid": id }), el("span", { class: "unit", text }));
  }

  function patientGroup(presets) {
    const det = el("details", { open: true, "data-group": "patient" }, el("summary", { text: "Patient (de Leva 1996)" }));
    const preset = el("select", { "data-testid": "patient-preset", "aria-label": "patient preset" },
      el("option", { value: "", text: "— preset —" }),
      ...Object.keys(presets).map((n) => el("option", { value: n, text: n })));
    const sex = el("select", { id: "patient-sex", "data-testid": "patient-sex" },
      el("option", { value: "male", text: "male" }), el("option", { value: "female", text: "female" }));
    const err = el("div", { class: "err", role: "alert", "data-testid": "patient-error" });
    const apply = el("button", { type: "button", "data-testid": "patient-apply", text: "Fill Body from patient" });
    const ranges = S()?.config?.patient_ranges || {}; // engine.anthropometry's accepted inputs
    det.append(
      el("div", { class: "wf-row" }, preset),
      numberRow("patient-height", "height", "m", "1.75", "0.01", ranges.height_m),
      numberRow("patient-mass", "body mass", "kg", "75", "0.5", ranges.mass_kg),
      el("div", { class: "wf-row" }, el("label", { for: "patient-sex", text: "sex" }), sex),
      el("p", { class: "wf-note", text: "Device masses per segment (kg; foot, shank, thigh per leg; joint motors are set under “Joint motor masses”):" }),
      ...DEVICE.map((k) => numberRow("device-" + k, "device " + k, "kg", "0", "0.1", ranges.device_kg)),
      el("div", { class: "wf-row" }, apply), err);
    const fill = async () => {
      err.textContent = "";
      const num = (id) => Number($("#" + id).value);
      const device = Object.fromEntries(DEVICE.map((k) => [k, num("device-" + k)]));
      const body = { height_m: num("patient-height"), mass_kg: num("patient-mass"), sex: sex.value, device, base: S().values };
      try {
        const out = await api("POST", "/api/v1/scenario/patient", body);
        W.patient = { ...out.patient, body: out.scenario.body };
        await S().load(out.scenario);
      } catch (e) {
        err.textContent = e.message;
      }
    };
    apply.addEventListener("click", fill);
    preset.addEventListener("change", () => {
      const p = presets[preset.value];
      if (!p) return;
      $("#patient-height").value = p.height_m;
      $("#patient-mass").value = p.mass_kg;
      sex.value = p.sex;
      fill();
    });
    return det;
  }

  // ------------------------------------------------------------------ units

  // The mass efforts and forces are divided by: the patient's while Body is the builder's,
  // else the scenario's total (the analysis summary).
  function basis() {
    const s = S();
    if (W.patient && same(W.patient.body, s.values.body)) return { kg: W.patient.mass_kg, what: "patient" };
    return { kg: s.data?.summary?.total_mass_kg || 1, what: "scenario total" };
  }

  function scaleAxis(title, kg, g) {
    if (!title) return null;
    if (title.includes("[N·m]")) return { k: 1 / kg, title: title.replace("[N·m]", "[N·m/kg]") };
    if (title.includes("[N]")) return { k: 1 / (kg * g), title: title.replace("[N]", "[× BW]") };
    return null;
  }

  function normalised(id, spec) {
    if (!W.normalise) return spec;
    const { kg } = basis();
    const g = S().values.options.gravity || 9.81;
    const layout = { ...spec.layout };
    const factors = {};
    for (const [name, ax] of Object.entries(spec.layout)) {
      if (!/^[xy]axis\d*$/.test(name)) continue;
      const title = typeof ax.title === "string" ? ax.title : ax.title?.text;
      const f = scaleAxis(title, kg, g);
      if (!f) continue;
      factors[name] = f.k;
      layout[name] = { ...ax, title: { ...(typeof ax.title === "object" ? ax.title : {}), text: f.title } };
      delete layout[name].range;
    }
    const axis = (ref, kind) => kind + "axis" + (ref && ref.length > 1 ? ref.slice(1) : "");
    const scale = (arr, k) => (k && Array.isArray(arr) ? arr.map((v) => (v === null ? null : v * k)) : arr);
    const data = spec.data.map((tr) => ({ ...tr,
      x: scale(tr.x, factors[axis(tr.xaxis, "x")]), y: scale(tr.y, factors[axis(tr.yaxis, "y")]) }));
    return { ...spec, data, layout };
  }

  function unitsToggle() {
    const cb = el("input", { type: "checkbox", "data-testid": "normalise" });
    const what = el("span", { class: "wf-note", "data-testid": "normalise-basis" });
    cb.addEventListener("change", () => {
      W.normalise = cb.checked;
      const b = basis();
      what.textContent = cb.checked ? `÷ ${b.kg.toPrecision(4)} kg (${b.what})` : "";
      S().redraw();
    });
    return el("label", { class: "inline", title: "Efforts in N·m/kg and forces in body weights" }, cb, "per body mass", what);
  }

  // ------------------------------------------------------------------ CSV per figure

  function addCsvButtons() {
    for (const card of document.querySelectorAll(".card.panel")) {
      const id = card.dataset.panel;
      const tools = card.querySelector(".panel-tools");
      tools.append(el("button", { type: "button", text: "CSV", "data-csv": id, title: "this figure's data at full resolution, SI units",
        onclick: () => fetchFile(`/api/v1/figures/${id}/csv`, `exocrutch-${id}.csv`) }));
    }
  }

  function save(blob, name) {
    const a = el("a", { href: URL.createObjectURL(blob), download: name });
    document.body.append(a);
    a.click();
    setTimeout(() => { URL.revokeObjectURL(a.href); a.remove(); }, 1000);
  }

  // ------------------------------------------------------------------ saved scenarios

  // The fields of `values` that differ from `defaults`, as a partial scenario.
  function partial(values, defaults) {
    const out = {};
    for (const [g, fields] of Object.entries(values)) {
      for (const [k, v] of Object.entries(fields)) {
        if (!same(v, defaults[g]?.[k])) (out[g] ??= {})[k] = v;
      }
    }
    return out;
  }
  W.partial = partial;

  function merged(part, defaults) {
    const out = JSON.parse(JSON.stringify(defaults));
    for (const [g, fields] of Object.entries(part || {})) Object.assign(out[g] ??= {}, fields);
    return out;
  }
  W.merged = merged;

  function savedGroup() {
    const det = el("details", { open: true, "data-group": "saved" }, el("summary", { text: "Saved scenarios" }));
    const name = el("input", { type: "text", placeholder: "name", "data-testid": "save-name", "aria-label": "scenario name" });
    const notes = el("textarea", { rows: 2, placeholder: "notes", "data-testid": "save-notes", "aria-label": "notes" });
    const list = el("ul", { class: "wf-saved", "data-testid": "saved-list" });
    const msg = el("div", { class: "err", role: "alert", "data-testid": "saved-error" });
    const saveBtn = el("button", { type: "button", text: "Save current", "data-testid": "save" });
    det.append(
      el("p", { class: "wf-note", text: "Names and notes are free text: do not enter patient identifiers (names, dates of birth, record numbers)." }),
      el("div", { class: "wf-row" }, name), el("div", { class: "wf-row" }, notes),
      el("div", { class: "wf-row" }, saveBtn), msg, list);
    const guard = async (fn) => { msg.textContent = ""; try { await fn(); } catch (e) { msg.textContent = e.message; } };
    saveBtn.addEventListener("click", () => guard(async () => {
      const s = S();
      await api("POST", "/api/v1/scenarios", { name: name.value.trim() || "unnamed", notes: notes.value, scenario: partial(s.values, s.config.defaults) });
      name.value = ""; notes.value = "";
      await refresh();
    }));
    async function refresh() {
      const items = await api("GET", "/api/v1/scenarios");
      W.saved = items;
      list.replaceChildren(...items.map((it) => el("li", { "data-saved": it.id },
        el("input", { type: "checkbox", "data-compare": it.id, "aria-label": "compare " + it.name, title: "include in the comparison" }),
        el("span", { text: it.name, title: it.notes || it.name }),
        el("button", { type: "button", text: "Open", "data-open": it.id, onclick: () => guard(async () => {
          const row = await api("GET", `/api/v1/scenarios/${it.id}`);
          await S().load(merged(row.scenario, S().config.defaults));
        }) }),
        el("button", { type: "button", text: "Rename", "data-rename": it.id, onclick: () => guard(async () => {
          const n = window.prompt("New name (no patient identifiers):", it.name);
          if (n && n.trim()) { await api("PUT", `/api/v1/scenarios/${it.id}`, { name: n.trim() }); await refresh(); }
        }) }),
        el("button", { type: "button", text: "Delete", "data-delete": it.id, onclick: () => guard(async () => {
          if (!window.confirm(`Delete “${it.name}”?`)) return;
          await api("DELETE", `/api/v1/scenarios/${it.id}`);
          await refresh();
        }) }))));
      window.dispatchEvent(new CustomEvent("exo:saved", { detail: items })); // compare.js
    }
    W.refreshSaved = () => guard(refresh);
    return det;
  }

  // ------------------------------------------------------------------ shareable link

  const GROUPS = () => Object.keys(S().config.defaults);
  const isGroup = (v) => v !== null && typeof v === "object" && !Array.isArray(v);
  // [path, value] of every field, sub-groups included (joints.lumbar.kind)
  const leaves = (obj, prefix = "") =>
    Object.entries(obj).flatMap(([k, v]) => (isGroup(v) ? leaves(v, `${prefix}${k}.`) : [[`${prefix}${k}`, v]]));
  const lookup = (obj, ks) => ks.reduce((o, k) => (isGroup(o) && k in o ? o[k] : undefined), obj);

  function linkParams(values, defaults) {
    const q = new URLSearchParams(location.search);
    for (const k of [...q.keys()]) if (GROUPS().includes(k.split(".")[0]) || k === "patient") q.delete(k);
    for (const [path, v] of leaves(values)) {
      if (!same(v, lookup(defaults, path.split(".")))) q.set(path, Array.isArray(v) ? v.join(",") : String(v));
    }
    if (W.patient && same(W.patient.body, values.body)) q.set("patient", `${W.patient.height_m},${W.patient.mass_kg},${W.patient.sex}`);
    return q;
  }

  function parseValue(raw, dflt) {
    if (Array.isArray(dflt)) return raw.split(",").map(Number);
    if (typeof dflt === "boolean") return raw === "true";
    if (raw === "null") return null;
    const x = Number(raw);
    if (typeof dflt === "number" || dflt === null) return raw.trim() !== "" && Number.isFinite(x) ? x : raw;
    return raw.trim() !== "" && Number.isFinite(x) ? x : raw; // e.g. options.sdot0: a name or a number
  }

  function restore(s) {
    const q = new URLSearchParams(location.search);
    const values = JSON.parse(JSON.stringify(s.values));
    let any = false;
    for (const [key, raw] of q) {
      const ks = key.split(".");
      const owner = lookup(values, ks.slice(0, -1));
      const dflt = lookup(s.config.defaults, ks);
      if (ks.length < 2 || !isGroup(owner) || !(ks.at(-1) in owner) || isGroup(dflt)) continue;
      owner[ks.at(-1)] = parseValue(raw, dflt);
      any = true;
    }
    if (any) s.setValues(values);
    const p = q.get("patient");
    if (p) {
      const [h, m, sex] = p.split(",");
      W.patient = { height_m: Number(h), mass_kg: Number(m), sex, body: values.body };
    }
  }

  function updateUrl() {
    const s = S();
    const q = linkParams(s.values, s.config.defaults);
    const url = location.pathname + (q.toString() ? "?" + q : "") + location.hash;
    if (url !== location.pathname + location.search + location.hash) history.replaceState(null, "", url);
    const box = $("[data-testid=share-url]");
    if (box) box.value = location.href;
  }

  function shareBox() {
    const box = el("input", { type: "text", readonly: true, class: "wf-share", "data-testid": "share-url", "aria-label": "link to this scenario" });
    const copy = el("button", { type: "button", text: "Copy link", "data-testid": "copy-link" });
    copy.addEventListener("click", async () => {
      updateUrl();
      W.last = location.href;
      try { await navigator.clipboard.writeText(location.href); copy.textContent = "Copied"; } catch {
        box.select(); document.execCommand("copy"); copy.textContent = "Copied";
      }
      setTimeout(() => { copy.textContent = "Copy link"; }, 1500);
    });
    return el("details", { "data-group": "share", open: true }, el("summary", { text: "Share" }),
      el("p", { class: "wf-note", text: "The link carries every field that differs from the paper's values." }),
      el("div", { class: "wf-row" }, box), el("div", { class: "wf-row" }, copy));
  }

  // ------------------------------------------------------------------ file downloads

  // POSTs the page's scenario to `url` and saves the answer as `name`.
  async function fetchFile(url, name) {
    const res = await fetch(url, { method: "POST", headers: { "Content-Type": "application/json" },
      body: JSON.stringify(S().values) });
    if (!res.ok) {
      let m = await res.text();
      try { m = JSON.parse(m).detail.map((d) => d.msg).join("; "); } catch { /* plain text */ }
      banner(`Download failed (${res.status}): ${m}`);
      return;
    }
    save(await res.blob(), name);
  }

  function downloadReport(format) {
    const fresh = window.exoVerify?.result?.key === JSON.stringify(S().values);
    return fetchFile(`/api/v1/report?format=${format}${fresh ? "&verify=true" : ""}`, `exocrutch-report.${format}`);
  }

  // ------------------------------------------------------------------ start

  window.addEventListener("exo:init", (ev) => {
    const s = ev.detail;
    restore(s);
    const controls = $("#controls");
    controls.prepend(patientGroup(s.config.patient_presets || {}), savedGroup(), shareBox());
    s.transform = normalised;
    $("#panels").before(el("div", { class: "wf-row units-row" }, unitsToggle()));
    addCsvButtons();
    const menu = $("#downloads .menu-body");
    for (const f of ["html", "pdf"]) {
      menu.append(el("button", { type: "button", text: `Report (${f.toUpperCase()})`, "data-report": f,
        onclick: () => { $("#downloads").open = false; downloadReport(f); } }));
    }
    W.refreshSaved();
  });
  // The address bar follows the scenario once the page has shown none for URL_QUIET_MS, when
  // it is idle: history.replaceState cost 3-15 ms of each slider change in Chromium, and its
  // idle callback still ran between the changes of a drag (issue 33); "Copy link" writes it
  // at once.
  const URL_QUIET_MS = 300;
  let urlTimer = null;
  window.addEventListener("exo:rendered", () => {
    clearTimeout(urlTimer);
    urlTimer = setTimeout(() => requestIdleCallback(updateUrl, { timeout: 1000 }), URL_QUIET_MS);
  });
})();
