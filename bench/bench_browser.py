"""Browser benchmark: from a control change to every panel and the 3D scene updated, in a real
(headless) Chromium against the real app (create_app + start_viewer) in this process.

    python bench/bench_browser.py [--changes 30] [--control body.M4] [--driver page|devtools]
                                  [--repeat 1]

Each change moves one slider (an ``input`` event, as a drag does) to a new value, so every
change is a new scenario (an analysis cache miss); a second series revisits values already
analysed (cache hits: what the UI costs on its own). The next change comes 50 ms after the
last one is shown (``--pause-ms``).

``--driver page`` (default) measures what a user's browser does: the page makes the changes
itself while no DevTools client is connected, and posts its timing marks to a small report
server here when done. Playwright sets the page up and disconnects. With ``--driver
devtools`` Playwright makes each change with one call that returns once it is shown, as the
browser tests do. Then every websocket message is also copied into DevTools events for
Playwright's driver, which runs on the same two cores: the driver used ~28 ms of CPU per change
(``/proc``), and a 40-change run cost the machine 5–8 s more CPU in all than with ``--driver
page`` (measured when the devtools driver still waited with three calls per change).

Times per change, from the event:

* ``plots``: the panels in view redrawn and painted in the page (the task after the next
  frame's paint); ``all_plots``: every panel, those out of view being drawn after that paint
  (from issue 33 on; a page before it draws all of them first, and both are the same);
* ``scene``: the viser iframe shows the new scenario revision (a MutationObserver inside the
  iframe) and one animation frame later (the WebGL frame with the new poses); not waited for
  while the scene is out of view (a page from issue 33 on updates it when it comes near);
* ``total``: the later of the two.

Where the time goes: ``compute`` (engine analysis, server), ``payload`` (figure specs +
serialisation, server), ``frames`` (playback frames, server) and ``viser`` (scene update calls,
server), both after the answer is sent, ``transfer`` (request + answer over the page's websocket
+ queueing, i.e. browser-seen time to the answer minus the server time), ``parse`` (JSON.parse;
~0 over the websocket, where it is part of receiving), ``render`` (all panels drawn),
``scene_client`` (the scene update beginning to go out → the viser frame showing it, including
``viser``); ``panel:<id>`` is the synchronous part of each panel's draw. The header line says
how the panels were drawn: ``paths`` (the page moved the drawn SVG itself, static/paths.js),
``fast`` (``Plotly.animate`` of the new arrays, axes kept), ``range`` (``Plotly.relayout`` of
the outgrown axes' ranges, then the traces moved by the page or redrawn by Plotly), ``full``
(``Plotly.react``), ``same`` (unchanged, not redrawn). ``--no-scene`` hides the viser iframe:
what the page costs alone; ``--pause-ms`` sets the pause after each change (50), ``--query``
adds to the page's query string (e.g. ``sceneLite=0`` for viser's stock client, ``paths=0`` for
Plotly drawing every update).

``machine`` says how this machine behaved around the run, since its spread decides the p95:
the engine analysis alone of ``--probe`` new scenarios, each after the same pause, before the
browser starts and after it closes (p50, p95, max [ms]), and the share of CPU time the
hypervisor took (``steal``, ``/proc/stat``) over the whole run. On a quiet machine its p95 is
within ~1.5× its p50; in a noisy period one analysis in twenty takes 3–10× its p50 with the
browser closed, and every step of a change (compute, transfer, render, scene) is as exposed.
A p95 of 40 changes is their third-largest, so one run's p95 moves with such stalls;
``--repeat N`` makes N whole runs, each in its own process and browser, and pools their changes.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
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

from app.live import free_port, start_live  # noqa: E402
from engine.params import Scenario  # noqa: E402
from engine.pipeline import analyze  # noqa: E402

OBSERVER = """() => {
  window.__sceneAt = {};
  const seen = () => {
    const m = document.body.innerText.match(/Scenario #(\\d+)/);
    if (m && !(m[1] in window.__sceneAt)) {
      const rev = m[1];
      window.__sceneAt[rev] = -1;
      requestAnimationFrame(() => {
        const at = performance.timeOrigin + performance.now();
        window.__sceneAt[rev] = at;
        parent.postMessage({exoBenchScene: rev, at}, "*"); // to the page's DRIVER
      });
    }
  };
  new MutationObserver(seen).observe(document.body,
      {subtree: true, childList: true, characterData: true});
  seen();
}"""

#: How often the benchmark's waits check the page [ms] (a timer inside the page).
POLL_MS = 10
#: The in-page driver's wait before its first change [ms].
SETTLE_MS = 1000

# The changes, made inside the page (``window.__bench``): ``step`` moves the slider to a value
# (an ``input`` event, as a drag does) and waits, on a timer inside the page (not on animation
# frames), until the page has painted the answer and the viser iframe has drawn its scene
# (its frame times arrive by postMessage from OBSERVER); ``run`` makes all series and posts
# their marks to the benchmark's report server, starting SETTLE_MS after it is called: Playwright
# disconnects meanwhile, and its clean-up would otherwise share the two cores with the first
# changes.
DRIVER = """([pollMs]) => {
  const sceneAt = {};
  window.addEventListener("message", (e) => {
    if (e.data && e.data.exoBenchScene) sceneAt[e.data.exoBenchScene] = e.data.at;
  });
  const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
  const until = async (f) => { for (;;) { if (f()) return; await sleep(pollMs); } };
  const markOf = (s) => window.exo.timings.find((m) => m.seq === s);
  const step = async (path, value, label, scene) => {
    const t0 = performance.timeOrigin + performance.now();
    const slider = document.querySelector(`[data-path='${path}'] input[type=range]`);
    slider.value = value;
    if (Number(slider.value) !== value) throw new Error(`slider snapped ${value}`);
    slider.dispatchEvent(new Event("input"));
    const seq = window.exo.seq;
    await until(() => window.exo.shownSeq >= seq);
    // wall_painted: the panels in view painted; wall_all_painted (null until then; a page
    // before issue 33 has none): every panel, the ones out of view drawn after that paint.
    await until(() => markOf(seq).wall_painted && markOf(seq).wall_all_painted !== null);
    const mark = markOf(seq);
    // a page from issue 33 on leaves a scene out of view as it is (window.exo.sceneNear)
    const shows = scene && window.exo.sceneNear !== false;
    if (shows) await until(() => sceneAt[String(mark.rev)] > 0);
    return {label, value, start: {t0, seq}, mark: JSON.parse(JSON.stringify(mark)),
            scene_at: shows ? sceneAt[String(mark.rev)] : null,
            shown: window.exo.sceneTimes[mark.rev] || {}};
  };
  const run = (path, series, pauseMs, scene, reportUrl, settleMs) => (async () => {
    await sleep(settleMs);
    const rows = [];
    for (const [label, values] of series) {
      for (const value of values) {
        rows.push(await step(path, value, label, scene));
        await sleep(pauseMs);
      }
    }
    return {rows};
  })().catch((e) => ({error: String(e)})).then((r) =>
    fetch(reportUrl, {method: "POST", mode: "no-cors", body: JSON.stringify(r)}));
  window.__bench = {step, run};
}"""


def pct(xs: list[float], q: float) -> float:
    xs = sorted(xs)
    if not xs:
        return float("nan")
    k = (len(xs) - 1) * q
    lo, hi = int(k), min(int(k) + 1, len(xs) - 1)
    return xs[lo] + (xs[hi] - xs[lo]) * (k - lo)


def row(r: dict) -> dict:
    """One change's times [ms] from what ``step`` recorded of it (the page's timing mark)."""
    start, mark, scene_at, shown = r["start"], r["mark"], r["scene_at"], r["shown"]
    srv = mark["server"]
    seen = scene_at is not None and scene_at > 0
    browser_to_body = mark["t_body"] - mark["t0"]
    out = {
        "series": r["label"],
        "value": r["value"],
        "plots": mark["wall_painted"] - start["t0"],
        "all_plots": (mark.get("wall_all_painted") or mark["wall_painted"]) - start["t0"],
        "scene": (scene_at - start["t0"]) if seen else float("nan"),
        "compute": srv["compute_ms"],
        "payload": srv["payload_ms"],
        "frames": shown.get("frames_ms", float("nan")),
        "viser": shown.get("ms", float("nan")),
        "server": srv["server_ms"],
        "transfer": browser_to_body - srv["server_ms"],
        "parse": mark["t_parsed"] - mark["t_body"],
        "render": mark["t_rendered"] - mark["t_parsed"],
        "scene_client": (scene_at - shown["sent_wall"]) if seen and shown else float("nan"),
        "visible": mark["t_visible"] - mark["t0"] + (mark["wall0"] - start["t0"]),
        **{f"panel:{k}": ms for k, ms in mark["panels"].items() if k not in ("visible", "modes")},
        "modes": mark["panels"]["modes"],
        "event": mark["wall0"] - start["t0"],
        "bytes": mark["bytes"],
    }
    out["total"] = max(out["plots"], out["scene"] if seen else 0)
    return out


def run_series(page, control: str, series: list, scene: bool, pause_ms: float) -> list[dict]:
    """``--driver devtools``: each change made and waited for over the DevTools connection."""
    rows = []
    for label, values in series:
        for v in values:
            rows.append(
                row(page.evaluate("(a) => window.__bench.step(...a)", [control, v, label, scene]))
            )
            page.wait_for_timeout(pause_ms)
    return rows


class Reports(ThreadingHTTPServer):
    """Receives the in-page driver's result (one POST) on 127.0.0.1."""

    def __init__(self) -> None:
        self.body: bytes | None = None
        self.arrived = threading.Event()
        outer = self

        class Handler(BaseHTTPRequestHandler):
            def do_POST(self) -> None:  # noqa: N802 (http.server's name)
                outer.body = self.rfile.read(int(self.headers["Content-Length"]))
                self.send_response(204)
                self.end_headers()
                outer.arrived.set()

            def log_message(self, *args) -> None:
                pass

        super().__init__(("127.0.0.1", 0), Handler)
        threading.Thread(target=self.serve_forever, daemon=True).start()

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self.server_address[1]}/"


def host_probe(n: int, pause_ms: float, offset: float) -> dict:
    """The engine analysis alone [ms] of ``n`` new scenarios (trunk masses 6–9 kg + ``offset``,
    no cache), each ``pause_ms`` after the last, as the benchmark's changes are."""
    base = Scenario()
    times = []
    for k in range(n):
        body = dataclasses.replace(base.body, M4=6.0 + 3.0 * k / max(n, 1) + offset)
        sc = dataclasses.replace(base, body=body)
        time.sleep(pause_ms / 1e3)
        t0 = time.perf_counter()
        analyze(sc)
        times.append(1e3 * (time.perf_counter() - t0))
    return {"p50": pct(times, 0.5), "p95": pct(times, 0.95), "max": max(times), "n": n}


def probe_text(probes: list[dict], digits: int) -> str:
    """The probes as "p50/p95/max" [ms], before / after."""
    return " / ".join("/".join(f"{p[k]:.{digits}f}" for k in ("p50", "p95", "max")) for p in probes)


def write(out: str, result: dict) -> int:
    """The benchmark's JSON to ``out``; the exit status."""
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    Path(out).write_text(json.dumps(result, indent=1))
    print(f"\nwrote {out}")
    return 0


def cpu_ticks() -> list[int] | None:
    """The machine's CPU time counters (``/proc/stat``: user … steal), or None off Linux."""
    try:
        return [int(v) for v in Path("/proc/stat").read_text().split("\n")[0].split()[1:9]]
    except OSError:
        return None


def steal_share(before: list[int] | None, after: list[int] | None) -> float:
    """The hypervisor's share of the CPU time between two ``cpu_ticks`` [%], NaN if unknown."""
    if before is None or after is None:
        return float("nan")
    d = [b - a for a, b in zip(before, after, strict=True)]
    return 100.0 * d[7] / max(sum(d), 1)


def summarise(rows: list[dict], label: str) -> dict:
    keys = (
        "total",
        "plots",
        "all_plots",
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
    out["label"] = label
    modes = [m for r in rows for m in r["modes"].values()]
    out["modes"] = {m: modes.count(m) / max(len(modes), 1) for m in sorted(set(modes))}
    out["panels_per_change"] = len(modes) / len(rows)
    out["bytes"] = statistics.median(r["bytes"] for r in rows)
    draws = ", ".join(f"{100 * v:.0f} % {k}" for k, v in out["modes"].items()) or "none"
    print(
        f"\n{label}: {len(rows)} changes, payload {out['bytes'] / 1e3:.0f} kB, "
        f"{out['panels_per_change']:.1f} panels drawn per change before it counts as shown, "
        f"panel draws: {draws}"
    )
    print(f"  {'':13s} {'p50 ms':>9s} {'p95 ms':>9s}")
    for k in keys:
        print(f"  {k:13s} {out[k]['p50']:9.1f} {out[k]['p95']:9.1f}")
    return out


def window_size(args) -> tuple[int, int]:
    """The page's size from ``args.window`` ("1920x1080"; none: 1366×768)."""
    w, _, h = (getattr(args, "window", "") or "1366x768").partition("x")
    return int(w), int(h)


def open_page(p, live, args, stack: list):
    """The app in a page of ``args.window`` (W×H, default 1366×768): a browser Playwright
    launches (``devtools``), or one started here with a DevTools port that Playwright connects
    to and can leave (``page``)."""
    W, H = window_size(args)
    q = [f"sceneDpr={args.scene_dpr}"] if args.scene_dpr else []
    q += [args.query] if args.query else []
    url = live.url + "/" + ("?" + "&".join(q) if q else "")
    if args.driver == "devtools":
        browser = p.chromium.launch(executable_path=args.chromium, args=CHROMIUM_ARGS)
        stack.append(browser.close)
        page = browser.new_page(viewport={"width": W, "height": H})
    else:
        port = free_port()
        # Chromium's helper processes may still write to the profile as it is removed.
        profile = tempfile.TemporaryDirectory(ignore_cleanup_errors=True)
        proc = subprocess.Popen(
            [
                args.chromium,
                "--headless",
                f"--remote-debugging-port={port}",
                f"--user-data-dir={profile.name}",
                f"--window-size={W},{H}",
                *CHROMIUM_ARGS,
                "about:blank",
            ],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        stack.extend([profile.cleanup, proc.wait, proc.terminate])
        for _ in range(200):
            try:
                browser = p.chromium.connect_over_cdp(f"http://127.0.0.1:{port}")
                break
            except Exception:  # the DevTools port is not open yet
                time.sleep(0.05)
        else:
            raise RuntimeError(f"{args.chromium} opened no DevTools port")
        page = browser.contexts[0].pages[0]
        target = page.context.new_cdp_session(page).send("Target.getTargetInfo")["targetInfo"]
        cdp = browser.new_browser_cdp_session()
        wid = cdp.send("Browser.getWindowForTarget", {"targetId": target["targetId"]})["windowId"]
        w, h = page.evaluate("[innerWidth, innerHeight]")
        cdp.send(
            "Browser.setWindowBounds",
            {"windowId": wid, "bounds": {"width": 2 * W - w, "height": 2 * H - h}},
        )
    page.set_default_timeout(90_000)
    page.goto(url)
    page.wait_for_selector("body[data-ready='1']")
    wait_paired(page)
    dismiss_scene_notices(page)
    size = page.evaluate("[innerWidth, innerHeight]")
    if size != [W, H]:
        raise RuntimeError(f"viewport {size}, not {W}x{H}")
    return browser, page


def run_in_page(page, browser, args, series: list, scene: bool, stack: list) -> list[dict]:
    """``--driver page``: all series made by the page itself while no DevTools client is
    connected (``browser.close()`` of a connected browser only disconnects)."""
    reports = Reports()
    stack.append(reports.shutdown)
    page.evaluate(
        "(a) => { window.__bench.run(...a); }",
        [args.control, series, args.pause_ms, scene, reports.url, SETTLE_MS],
    )
    browser.close()
    if not reports.arrived.wait(60 + 10 * sum(len(v) for _, v in series)):
        raise RuntimeError("the in-page driver reported nothing")
    got = json.loads(reports.body or b"{}")
    if "error" in got:
        raise RuntimeError(f"the in-page driver failed: {got['error']}")
    return [row(r) for r in got["rows"]]


def repeat(args: argparse.Namespace) -> int:
    """``--repeat``: the run made ``args.repeat`` times, each in its own process (a new server,
    cache and browser), then every change of a series pooled across the runs."""
    skip = ("repeat", "out", "no_scene")
    opts = [
        f"--{k.replace('_', '-')}={v}"
        for k, v in vars(args).items()
        if k not in skip and v not in (None, "")
    ]
    opts += ["--no-scene"] * args.no_scene
    runs = []
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(args.repeat):
            out = Path(tmp) / f"run{k}.json"
            subprocess.run(
                [sys.executable, __file__, *opts, f"--out={out}"],
                check=True,
                stdout=subprocess.DEVNULL,
            )
            runs.append(json.loads(out.read_text()))
            got = runs[-1]
            probes = probe_text(got["machine"]["probes"], 0)
            print(
                f"run {k + 1}: new p50/p95 {got['miss']['total']['p50']:.1f}/"
                f"{got['miss']['total']['p95']:.1f} ms, revisited "
                f"{got['hit']['total']['p50']:.1f}/{got['hit']['total']['p95']:.1f} ms; machine "
                f"probe p50/p95/max {probes} ms, steal {got['machine']['steal_pct']:.1f} %",
                flush=True,
            )
    pooled = {}
    for key in ("miss", "hit"):
        label = runs[0][key]["label"]
        rows = [r for got in runs for r in got["rows"] if r["series"] == label]
        per_run = [got[key]["total"]["p95"] for got in runs]
        pooled[key] = {
            "label": label,
            "n": len(rows),
            **{f"p{q}": pct([r["total"] for r in rows], q / 100) for q in (50, 90, 95, 99)},
            "runs_p95": per_run,
        }
        print(
            f"{label}, {len(rows)} changes in {len(runs)} runs: total p50 "
            f"{pooled[key]['p50']:.1f}, p90 {pooled[key]['p90']:.1f}, p95 "
            f"{pooled[key]['p95']:.1f}, p99 {pooled[key]['p99']:.1f} ms; the runs' p95 "
            f"{min(per_run):.0f}–{max(per_run):.0f} ms"
        )
    return write(args.out, {"pooled": pooled, "runs": runs})


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--changes", type=int, default=30)
    ap.add_argument("--control", default="body.M4")
    ap.add_argument("--chromium", default=CHROMIUM)
    ap.add_argument(
        "--driver",
        choices=("page", "devtools"),
        default="page",
        help="page: the page makes the changes with DevTools disconnected (as a user's "
        "browser); devtools: each change made and waited for over DevTools",
    )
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
    ap.add_argument(
        "--probe", type=int, default=30, help="analyses in each machine probe (0: none)"
    )
    ap.add_argument(
        "--repeat",
        type=int,
        default=1,
        help="whole runs, each in a new process and browser; also the p50/p95 of all their "
        "changes pooled",
    )
    ap.add_argument("--out", default=str(ROOT / "artifacts" / "bench_browser.json"))
    args = ap.parse_args()
    if args.repeat > 1:
        return repeat(args)
    n = max(args.changes, 1)
    labels = ("new scenario (analysis cache miss)", "revisited scenario (cache hit)")
    scene = not args.no_scene
    analyze(Scenario())  # imports and first-call costs out of the probe
    ticks0 = cpu_ticks()
    probes = [host_probe(args.probe, args.pause_ms, 0.0013)] if args.probe > 0 else []
    live = start_live("127.0.0.1")
    try:
        with sync_playwright() as p:
            stack: list = []  # clean-ups, last first
            try:
                browser, page = open_page(p, live, args, stack)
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
                series = [(labels[0], fresh), (labels[1], list(reversed(fresh)))]
                page.evaluate(DRIVER, [POLL_MS])
                if args.driver == "devtools":
                    rows = run_series(page, args.control, series, scene, args.pause_ms)
                else:
                    rows = run_in_page(page, browser, args, series, scene, stack)
            finally:
                while stack:
                    stack.pop()()
    finally:
        live.stop()
    if probes:
        probes.append(host_probe(args.probe, args.pause_ms, 0.0029))
    machine = {"probes": probes, "steal_pct": steal_share(ticks0, cpu_ticks())}
    print(
        f"Browser benchmark: control {args.control}, 1366x768, headless Chromium (software "
        f"WebGL), driver {args.driver}"
    )
    miss = [r for r in rows if r["series"] == labels[0]]
    hits = [r for r in rows if r["series"] == labels[1]]
    result = {
        "driver": args.driver,
        "miss": summarise(miss, labels[0]),
        "hit": summarise(hits, labels[1]),
        "machine": machine,
        "rows": rows,
    }
    shown = probe_text(probes, 1)
    print(
        f"\nmachine: the analysis alone ({args.probe} new scenarios, {args.pause_ms:g} ms apart, "
        f"browser closed) before / after the run, p50/p95/max ms: {shown or 'not probed'}; "
        f"steal {machine['steal_pct']:.1f} % of the CPU time"
    )
    return write(args.out, result)


if __name__ == "__main__":
    raise SystemExit(main())
