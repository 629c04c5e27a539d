"""Whole-stack benchmark over commits: a baseline commit's page and server against this working
tree's, measured interleaved in one run, in the page, as ``bench_browser.py`` measures one.

    python bench/bench_commits.py [--base abdfae4] [--rounds 4] [--changes 30]

The baseline is checked out with ``git worktree add`` in a temporary directory. Each round starts
one server process per side (``python -m app.cli serve`` in that side's tree, with this venv:
the imports are checked to come from that tree) on free 127.0.0.1 ports, so no analysis cache
carries over from a round, then measures the sides one after the other (the order alternates
round by round: A B, B A, A B …). A side's block is ``bench_browser``'s in-page driver: a new
headless Chromium at ``--window`` (1366×768), ``--changes`` onward steps of ``--control``'s
slider (each a new scenario, a cache miss), made by the page itself with DevTools
disconnected; the next one 50 ms after the last is shown. The rounds' changes are pooled per
side. The page starts scrolled to the scene (``bench_browser.open_page`` waits for it to pair
there): at 1366×768 no panel is near it, at 1920×1080 figs. 7–9 are. ``--view fig7`` scrolls
that panel to the top of the window instead; the scene is then out of view and not waited for
(a page from issue 33 on updates it only near the view, abdfae4's never draws it there).
``--page-only`` serves the baseline's page (its ``static/``) from the working tree's server on
side A, so the sides differ by their page alone (issue 32's comparison of the static files).

Printed: each side's breakdown (``bench_browser.summarise``: total, plots, scene, compute,
payload, frames, viser, transfer, parse, render, scene_client, each panel's draw), then the
working tree's p50 and p95 of each over the baseline's (× > 1: slower now), and each round's
totals, with the load average (``/proc/loadavg``) at the start and end of every block. The
baseline exposes the same timing marks (``window.exo.timings`` with the server's
``compute_ms``/``payload_ms``, the scene's ``frames_ms``) from abdfae4 on; a key a side does not
report prints as nan. The servers are stopped (SIGTERM, then SIGKILL) and the worktree removed
whatever happens.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from types import SimpleNamespace

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "bench"))

from bench_browser import (  # noqa: E402
    CHROMIUM,
    DRIVER,
    OBSERVER,
    POLL_MS,
    free_port,
    open_page,
    pct,
    run_in_page,
    summarise,
    write,
)
from playwright.sync_api import sync_playwright  # noqa: E402

#: Runs ``exocrutch serve`` from the tree in ``sys.argv[1]`` after checking that ``app`` comes
#: from there and the page (``exocrutch_static``, which the editable install maps to the working
#: tree's ``static/``) from the ``exocrutch_static`` link in ``sys.argv[2]``.
SERVE = """import importlib.util, sys
from pathlib import Path
tree, shim = sys.argv[1], sys.argv[2]
sys.path[:0] = [tree, shim]
import app
page = Path(importlib.util.find_spec("exocrutch_static").submodule_search_locations[0])
static = (Path(shim) / "exocrutch_static").resolve()
assert Path(app.__file__).resolve().is_relative_to(Path(tree).resolve()), (app.__file__, tree)
assert page.resolve() == static, (page, static)
from app.cli import main
sys.argv = ["exocrutch", "serve", *sys.argv[3:]]
raise SystemExit(main())
"""


def load() -> str:
    """The load averages over 1, 5 and 15 min."""
    return " ".join(Path("/proc/loadavg").read_text().split()[:3])


class Server:
    """One side's ``exocrutch serve`` of ``tree`` in its own process on free ports of 127.0.0.1,
    serving the page in ``static`` (default the tree's), its output in ``log``."""

    def __init__(self, tree: Path, log: Path, static: Path | None = None) -> None:
        self.port, self.viser = free_port(), free_port()
        self.log = log
        shim = log.with_suffix(".shim")
        shim.mkdir()
        (shim / "exocrutch_static").symlink_to(static or tree / "static")
        with log.open("w") as out:
            self.proc = subprocess.Popen(
                [sys.executable, "-c", SERVE, str(tree), str(shim), "--host", "127.0.0.1"]
                + ["--port", str(self.port), "--viser-port", str(self.viser)],
                cwd=tree,
                stdout=out,
                stderr=subprocess.STDOUT,
                env={**os.environ, "PYTHONPATH": str(tree)},
            )

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self.port}"

    def wait(self, timeout: float = 120) -> None:
        """Until both of its ports take connections (it says it runs before uvicorn binds)."""
        deadline = time.monotonic() + timeout
        for port in (self.viser, self.port):
            while True:
                with socket.socket() as s:
                    if s.connect_ex(("127.0.0.1", port)) == 0:
                        break
                if self.proc.poll() is not None or time.monotonic() > deadline:
                    raise RuntimeError(f"server did not start: {self.log.read_text()[-2000:]}")
                time.sleep(0.1)

    def stop(self) -> None:
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(timeout=15)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()


def block(p, server: Server, args: argparse.Namespace) -> list[dict]:
    """``args.changes`` new scenarios on ``server``'s page, made by the page itself."""
    opts = SimpleNamespace(
        scene_dpr=None,
        query="",
        driver="page",
        chromium=args.chromium,
        control=args.control,
        pause_ms=args.pause_ms,
        window=args.window,
    )
    stack: list = []
    try:
        browser, page = open_page(p, server, opts, stack)
        page.frame(url=lambda u: "websocket=" in u).evaluate(OBSERVER)
        if args.view:  # the panel at the top of the window, as a user watching it scrolls
            page.evaluate(f"document.getElementById('plot-{args.view}').scrollIntoView()")
            page.wait_for_timeout(500)  # the observers report, the parts near it are drawn
            page.wait_for_function("!window.exo.idle || window.exo.idle()")
        base = page.evaluate(f"window.exo.values.{args.control}")
        step = float(
            page.locator(f"[data-path='{args.control}'] input[type=range]").get_attribute("step")
        )
        values = [round(base + step * (i + 1), 6) for i in range(args.changes)]
        page.evaluate(DRIVER, [POLL_MS])
        return run_in_page(page, browser, opts, [("new", values)], not args.view, stack)
    finally:
        while stack:
            stack.pop()()


def ratios(a: dict, b: dict) -> None:
    """B's p50 and p95 of each key over A's."""
    print(f"\n{'':13s} {'p50 ×':>7s} {'p95 ×':>7s}   (working tree / baseline)")
    for k in [k for k in b if isinstance(b[k], dict) and "p50" in b[k] and k in a]:
        r50, r95 = (b[k][q] / a[k][q] if a[k][q] else float("nan") for q in ("p50", "p95"))
        print(f"  {k:13s} {r50:7.2f} {r95:7.2f}")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--base", default="abdfae4", help="baseline commit (A)")
    ap.add_argument("--rounds", type=int, default=4, help="rounds, each a new server per side")
    ap.add_argument("--changes", type=int, default=30, help="new scenarios per side per round")
    ap.add_argument("--control", default="body.M4")
    ap.add_argument("--pause-ms", type=float, default=50)
    ap.add_argument("--window", default="1366x768", help="the page's size W×H (e.g. 1920x1080)")
    ap.add_argument(
        "--page-only",
        action="store_true",
        help="A: the baseline's page (static/) served by the working tree's server, so the two "
        "sides differ by their page alone",
    )
    ap.add_argument(
        "--view",
        default="",
        help="a panel (fig7, phase, …) scrolled to the top of the window before the changes; "
        "default the scene in view",
    )
    ap.add_argument("--chromium", default=CHROMIUM)
    ap.add_argument("--out", default=str(ROOT / "artifacts" / "bench_commits.json"))
    args = ap.parse_args()
    base = subprocess.run(
        ["git", "rev-parse", "--short", args.base],
        cwd=ROOT,
        check=True,
        capture_output=True,
        text=True,
    ).stdout.strip()
    head = subprocess.run(
        ["git", "describe", "--always", "--dirty"],
        cwd=ROOT,
        check=True,
        capture_output=True,
        text=True,
    ).stdout.strip()
    view = f"{args.window}, " + (
        f"panel {args.view} at the top" if args.view else "the scene in view"
    )
    a = f"{base}'s page served by the working tree" if args.page_only else f"{base} (git worktree)"
    print(f"A = {a}, B = working tree {ROOT} ({head}); {view}; load {load()}")
    rows: dict[str, list[dict]] = {"A": [], "B": []}
    rounds = []
    with contextlib.ExitStack() as stack:
        tmp = stack.enter_context(tempfile.TemporaryDirectory(prefix="bench-commits-"))
        tree = Path(tmp) / "base"
        subprocess.run(
            ["git", "worktree", "add", "--detach", "-q", str(tree), base], cwd=ROOT, check=True
        )
        stack.callback(
            subprocess.run,
            ["git", "worktree", "remove", "--force", str(tree)],
            cwd=ROOT,
            check=False,
        )
        trees = {"A": ROOT if args.page_only else tree, "B": ROOT}
        pages = {"A": tree / "static", "B": ROOT / "static"}
        p = stack.enter_context(sync_playwright())
        for r in range(args.rounds):
            servers = {
                side: Server(t, Path(tmp) / f"{side}{r}.log", pages[side])
                for side, t in trees.items()
            }
            try:
                for s in servers.values():
                    s.wait()
                got = {}
                for side in "AB" if r % 2 == 0 else "BA":
                    before = load()
                    got[side] = block(p, servers[side], args)
                    rows[side] += got[side]
                    totals = [x["total"] for x in got[side]]
                    got[side + "_load"] = (before, load())
                    print(
                        f"round {r + 1} {side}: p50 {pct(totals, 0.5):.1f}, p95 "
                        f"{pct(totals, 0.95):.1f} ms; load {before} → {load()}",
                        flush=True,
                    )
                rounds.append(
                    {
                        side: {
                            "p50": pct([x["total"] for x in got[side]], 0.5),
                            "p95": pct([x["total"] for x in got[side]], 0.95),
                            "load": got[side + "_load"],
                        }
                        for side in "AB"
                    }
                )
            finally:
                for s in servers.values():
                    s.stop()
    out = {
        side: summarise(rows[side], f"{side} ({base if side == 'A' else head})") for side in "AB"
    }
    ratios(out["A"], out["B"])
    print("\nper round, total p50 / p95 [ms]: A | B | B/A")
    for k, rd in enumerate(rounds):
        a, b = rd["A"], rd["B"]
        print(
            f"  {k + 1}: {a['p50']:.0f} / {a['p95']:.0f} | {b['p50']:.0f} / {b['p95']:.0f} | "
            f"{b['p50'] / a['p50']:.2f} / {b['p95'] / a['p95']:.2f}"
        )
    print(f"load at the end {load()}")
    return write(
        args.out, {"base": base, "head": head, "summary": out, "rounds": rounds, "rows": rows}
    )


if __name__ == "__main__":
    raise SystemExit(main())
