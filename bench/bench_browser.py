"""Browser benchmark: from a control change to every panel and the 3D scene updated, in a real
(headless) Chromium against the real app (create_app + start_viewer) in this process.

    python bench/bench_browser.py [--changes 30] [--control body.M4] [--chromium /usr/bin/chromium]

Each change moves one slider (an ``input`` event, as a drag does) to a new value, so every
change is a new scenario (an analysis cache miss); a second series revisits values already
analysed (cache hits: what the UI costs on its own). Times per change, from the event:

* ``plots``: every panel redrawn and painted in the page (the task after the next frame's paint);
* ``scene``: the viser iframe shows the new scenario revision (a MutationObserver inside the
  iframe) and one animation frame later (the WebGL frame with the new poses);
* ``total``: the later of the two.

Where the time goes: ``compute`` (engine analysis, server), ``payload`` (figure specs +
serialisation, server), ``frames`` (playback frames, server), ``viser`` (scene update calls,
server, after the answer is sent), ``transfer`` (request + answer over the page's websocket +
queueing, i.e. browser-seen time to the answer minus the server time), ``parse`` (JSON.parse;
~0 over the websocket, where it is part of receiving), ``render``
(all panels drawn), ``scene_client`` (scene messages sent → the viser frame showing them);
``panel:<id>`` is the synchronous part of each panel's draw. The header line says how the panels
were drawn: ``paths`` (the page moved the drawn SVG itself, static/paths.js), ``fast``
(``Plotly.animate`` of the new arrays, axes kept), ``range`` (``Plotly.relayout`` of the
outgrown axes' ranges, then the traces moved by the page or redrawn by Plotly),
``full`` (``Plotly.react``), ``same`` (unchanged, not redrawn). ``--no-scene`` hides the viser
iframe: what the page costs alone; ``--pause-ms`` sets the pause after each change (50),
``--query`` adds to the page's query string (e.g. ``sceneLite=0`` for viser's stock client,
``paths=0`` for Plotly drawing every update).
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests" / "browser"))

from browser_helpers import (  # noqa: E402
    CHROMIUM,
    CHROMIUM_ARGS,
    dismiss_scene_notices,
    wait_paired,
)
from playwright.sync_api import sync_playwright  # noqa: E402

from app.viewer.live import start_live  # noqa: E402

OBSERVER = """() => {
  window.__sceneAt = {};
  const seen = () => {
    const m = document.body.innerText.match(/Scenario #(\\d+)/);
    if (m && !(m[1] in window.__sceneAt)) {
      const rev = m[1];
      window.__sceneAt[rev] = -1;
      requestAnimationFrame(() => {
        window.__sceneAt[rev] = performance.timeOrigin + performance.now();
      });
    }
  };
  new MutationObserver(seen).observe(document.body,
      {subtree: true, childList: true, characterData: true});
  seen();
}"""

#: How often the benchmark's waits check the page [ms] (a timer inside the page).
POLL_MS = 10

CHANGE = """([path, value]) => {
  const t0 = performance.timeOrigin + performance.now();
  const slider = document.querySelector(`[data-path='${path}'] input[type=range]`);
  slider.value = value;
  if (Number(slider.value) !== value) throw new Error(`slider snapped ${value} to ${slider.value}`);
  slider.dispatchEvent(new Event('input'));
  return {t0, seq: window.exo.seq};
}"""


def pct(xs: list[float], q: float) -> float:
    xs = sorted(xs)
    if not xs:
        return float("nan")
    k = (len(xs) - 1) * q
    lo, hi = int(k), min(int(k) + 1, len(xs) - 1)
    return xs[lo] + (xs[hi] - xs[lo]) * (k - lo)


def run_series(
    page,
    frame,
    control: str,
    values: list[float],
    label: str,
    scene: bool = True,
    pause_ms: float = 50,
) -> list[dict]:
    rows = []
    for v in values:
        start = page.evaluate(CHANGE, [control, v])
        seq = start["seq"]
        # Waits poll on a timer inside the page (not on animation frames, and not over the
        # DevTools connection), so that waiting adds no frames or round trips of its own.
        page.wait_for_function(
            "(s) => window.exo.shownSeq >= s", arg=seq, polling=POLL_MS, timeout=120_000
        )
        page.wait_for_function(
            "(s) => window.exo.timings.find(m => m.seq === s).wall_painted",
            arg=seq,
            polling=POLL_MS,
        )
        mark = page.evaluate("(s) => window.exo.timings.find(m => m.seq === s)", seq)
        rev = str(mark["rev"])
        scene_at = None
        if scene:
            frame.wait_for_function(
                "(r) => window.__sceneAt[r] > 0", arg=rev, polling=POLL_MS, timeout=30_000
            )
            scene_at = frame.evaluate("(r) => window.__sceneAt[r]", rev)
        srv = mark["server"]
        shown = page.evaluate("(r) => window.exo.sceneTimes[r]", mark["rev"]) or {}
        browser_to_body = mark["t_body"] - mark["t0"]
        row = {
            "series": label,
            "value": v,
            "plots": mark["wall_painted"] - start["t0"],
            "scene": (scene_at - start["t0"]) if scene_at and scene_at > 0 else float("nan"),
            "compute": srv["compute_ms"],
            "payload": srv["payload_ms"],
            "frames": srv["frames_ms"],
            "viser": shown.get("ms", float("nan")),
            "server": srv["server_ms"],
            "transfer": browser_to_body - srv["server_ms"],
            "parse": mark["t_parsed"] - mark["t_body"],
            "render": mark["t_rendered"] - mark["t_parsed"],
            "scene_client": (scene_at - shown["sent_wall"])
            if scene_at and scene_at > 0 and shown
            else float("nan"),
            "visible": mark["t_visible"] - mark["t0"] + (mark["wall0"] - start["t0"]),
            **{
                f"panel:{k}": ms
                for k, ms in mark["panels"].items()
                if k not in ("visible", "modes")
            },
            "modes": mark["panels"]["modes"],
            "event": mark["wall0"] - start["t0"],
            "bytes": mark["bytes"],
        }
        row["total"] = max(row["plots"], row["scene"] if row["scene"] == row["scene"] else 0)
        rows.append(row)
        page.wait_for_timeout(pause_ms)
    return rows


def summarise(rows: list[dict], label: str) -> dict:
    keys = (
        "total",
        "plots",
        "scene",
        "compute",
        "payload",
        "frames",
        "viser",
        "transfer",
        "parse",
        "render",
        "visible",
        "scene_client",
        *sorted(k for k in rows[0] if k.startswith("panel:")),
    )
    out = {
        k: {"p50": pct([r[k] for r in rows], 0.5), "p95": pct([r[k] for r in rows], 0.95)}
        for k in keys
    }
    out["n"] = len(rows)
    modes = [m for r in rows for m in r["modes"].values()]
    out["modes"] = {m: modes.count(m) / max(len(modes), 1) for m in sorted(set(modes))}
    out["bytes"] = statistics.median(r["bytes"] for r in rows)
    print(
        f"\n{label}: {len(rows)} changes, payload {out['bytes'] / 1e3:.0f} kB, panel draws: "
        + ", ".join(f"{100 * v:.0f} % {k}" for k, v in out["modes"].items())
    )
    print(f"  {'':13s} {'p50 ms':>9s} {'p95 ms':>9s}")
    for k in keys:
        print(f"  {k:13s} {out[k]['p50']:9.1f} {out[k]['p95']:9.1f}")
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--changes", type=int, default=30)
    ap.add_argument("--control", default="body.M4")
    ap.add_argument("--chromium", default=CHROMIUM)
    ap.add_argument(
        "--no-scene",
        action="store_true",
        help="hide the viser iframe (to see what its software WebGL costs the page)",
    )
    ap.add_argument(
        "--scene-dpr", type=float, default=None, help="the page's ?sceneDpr= (default: its own)"
    )
    ap.add_argument(
        "--pause-ms", type=float, default=50, help="pause after each change is shown [ms]"
    )
    ap.add_argument("--query", default="", help="extra query string for the page, e.g. nocv")
    ap.add_argument("--out", default=str(ROOT / "artifacts" / "bench_browser.json"))
    args = ap.parse_args()
    n = max(args.changes, 1)
    live = start_live("127.0.0.1")
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=args.chromium, args=CHROMIUM_ARGS)
            page = browser.new_page(viewport={"width": 1366, "height": 768})
            page.set_default_timeout(90_000)
            q = [f"sceneDpr={args.scene_dpr}"] if args.scene_dpr else []
            q += [args.query] if args.query else []
            page.goto(live.url + "/" + ("?" + "&".join(q) if q else ""))
            page.wait_for_selector("body[data-ready='1']")
            wait_paired(page)
            dismiss_scene_notices(page)
            frame = page.frame(url=lambda u: "websocket=" in u)
            frame.evaluate(OBSERVER)
            if args.no_scene:
                page.evaluate("document.querySelector('iframe#scene').style.display = 'none'")
            base = page.evaluate(f"window.exo.values.{args.control}")
            step = float(
                page.locator(f"[data-path='{args.control}'] input[type=range]").get_attribute(
                    "step"
                )
            )
            fresh = [round(base + step * (i + 1), 6) for i in range(n)]
            scene = not args.no_scene
            miss = run_series(
                page,
                frame,
                args.control,
                fresh,
                "new scenario (analysis cache miss)",
                scene,
                args.pause_ms,
            )
            hits = run_series(
                page,
                frame,
                args.control,
                list(reversed(fresh)),
                "revisited scenario (cache hit)",
                scene,
                args.pause_ms,
            )
            browser.close()
    finally:
        live.stop()
    print(
        f"Browser benchmark: control {args.control}, 1366x768, headless Chromium (software WebGL)"
    )
    result = {
        "miss": summarise(miss, "new scenario (analysis cache miss)"),
        "hit": summarise(hits, "revisited scenario (cache hit)"),
        "rows": miss + hits,
    }
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(result, indent=1))
    print(f"\nwrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
