"""What the page's websocket answers cost to deflate, per ``Settings.ws_deflate_level``, in one
run: real answers sent on connections made by hypercorn's own handshake, levels interleaved.

    .venv/bin/python bench/bench_ws_deflate.py [--levels 0,1,6] [--n 40] [--rounds 3]

The answers are those of a slider change (``app.web.sessions.PagePayload``): the default
scenario at ``--n`` trunk masses, with the panels near the view at 1920×1080 (figs. 7–9) and
near fig. 7 at the top (figs. 7–9, 11, 12). For each level, hypercorn's handshake of a
browser's offer makes the connection (``app.server.install_ws_deflate``; level 6 is wsproto's
own, the extension as hypercorn ships it) and ``send`` frames each answer: the CPU the server's
event loop spends on it. A browser's inflate of it is timed with zlib alike. Prints bytes,
p50/p95 per answer [ms] and the ratios to level 6 from the same run.
"""

from __future__ import annotations

import argparse
import sys
import time
import zlib
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from hypercorn.protocol.ws_stream import Handshake  # noqa: E402
from wsproto.events import TextMessage  # noqa: E402

from app import services  # noqa: E402
from app.server import install_ws_deflate  # noqa: E402
from app.views.page import analysis_parts  # noqa: E402
from app.web.sessions import MAX_POINTS, PagePayload  # noqa: E402

VIEWS = {
    "1920x1080": ["fig7", "fig8", "fig9"],
    "fig7 at the top": ["fig7", "fig8", "fig9", "fig11", "fig12"],
}
HEAD = [
    (b"connection", b"Upgrade"),
    (b"upgrade", b"websocket"),
    (b"sec-websocket-version", b"13"),
    (b"sec-websocket-key", b"dGhlIHNhbXBsZSBub25jZQ=="),
    (b"sec-websocket-extensions", b"permessage-deflate; client_max_window_bits"),
]


def answers(names: list[str], n: int) -> list[str]:
    """The page's answers to ``n`` trunk-mass changes with the parts ``names``."""
    out = []
    for k in range(n):
        sc = services.resolve_scenario({"body": {"M4": 30.0 + 0.5 * k}})
        entry = services.CACHE.entry(sc, parts=analysis_parts(names))[0]
        body = PagePayload(entry, MAX_POINTS).body(names)
        out.append(f'{{"type":"answer","seq":1,"status":200,"body":{body.decode()}}}')
    return out


def pct(values: list[float], q: float) -> float:
    values = sorted(values)
    return values[min(len(values) - 1, round(q * (len(values) - 1)))]


def measure(level: int, texts: list[str]) -> tuple[list[float], list[float], int]:
    """Send ``texts`` on one connection at ``level``: send and inflate times [ms], bytes."""
    install_ws_deflate(level)
    connection = Handshake(HEAD, "1.1").accept(None, [])[2]
    inflate = zlib.decompressobj(-15)
    sends, inflates, size = [], [], 0
    for text in texts:
        t0 = time.process_time()
        frame = connection.send(TextMessage(data=text))
        t1 = time.process_time()
        if level:
            at = 4 if frame[1] & 0x7F == 126 else 10 if frame[1] & 0x7F == 127 else 2
            inflate.decompress(frame[at:] + b"\x00\x00\xff\xff")
        t2 = time.process_time()
        sends.append(1e3 * (t1 - t0))
        inflates.append(1e3 * (t2 - t1))
        size += len(frame)
    return sends, inflates, size // len(texts)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--levels", default="0,1,6")
    ap.add_argument("--n", type=int, default=40, help="answers (trunk masses) per view")
    ap.add_argument("--rounds", type=int, default=3, help="levels interleaved this many times")
    args = ap.parse_args()
    levels = [int(x) for x in args.levels.split(",")]
    if 6 not in levels:
        levels.append(6)
    for view, names in VIEWS.items():
        texts = answers(names, args.n)
        raw = sum(len(t) for t in texts) // len(texts)
        got: dict[int, tuple[list[float], list[float], int]] = {v: ([], [], 0) for v in levels}
        for r in range(args.rounds):
            for level in levels if r % 2 == 0 else levels[::-1]:
                sends, inflates, size = measure(level, texts)
                got[level][0].extend(sends)
                got[level][1].extend(inflates)
                got[level] = (got[level][0], got[level][1], size)
        base = got[6]
        print(f"{view} ({', '.join(names)}): {len(texts)} answers of {raw / 1e3:.1f} kB")
        print("  level   bytes    send p50/p95 ms   inflate p50 ms   × send p50 / p95 of level 6")
        for level in levels:
            sends, inflates, size = got[level]
            ratio = (pct(sends, q) / pct(base[0], q) for q in (0.5, 0.95))
            print(
                f"  {level:>5} {size / 1e3:6.1f} kB   "
                f"{pct(sends, 0.5):6.3f} / {pct(sends, 0.95):6.3f}      "
                f"{pct(inflates, 0.5):6.3f}          {next(ratio):5.2f} / {next(ratio):5.2f}"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
