"""Helpers of the browser tests and the browser benchmark: wait for the page and its paired
3D scene, collect console errors, measure screenshots in the browser itself (no image
library needed)."""

from __future__ import annotations

import base64
import os

TIMEOUT_MS = 90_000
#: Debian's chromium (Playwright cannot download browsers here) and its flags: --disable-gpu
#: keeps WebGL in software without an idle viser tab eating half a core.
CHROMIUM = os.environ.get("EXOCRUTCH_CHROMIUM", "/usr/bin/chromium")
CHROMIUM_ARGS = [
    "--disable-gpu",
    "--no-sandbox",
    "--disable-background-networking",
    "--disable-component-update",
    "--no-first-run",
    "--disable-sync",
]


class Console:
    """Console errors and page errors of a page and its frames."""

    def __init__(self, page) -> None:
        self.errors: list[str] = []
        page.on(
            "console",
            lambda m: self.errors.append(f"{m.type}: {m.text}") if m.type == "error" else None,
        )
        page.on("pageerror", lambda e: self.errors.append(f"pageerror: {e}"))


def open_app(page, live, timeout: int = TIMEOUT_MS) -> None:
    """Load the page and wait for the first result and the paired 3D scene."""
    page.set_default_timeout(timeout)
    page.goto(live.url + "/")
    page.wait_for_selector("body[data-ready='1']")
    wait_paired(page)


def wait_paired(page, rev: int | None = None) -> None:
    """Wait until this tab's viser client is paired and shows scenario ``rev`` (or any)."""
    page.wait_for_function("() => window.exo && window.exo.paired && window.exo.sceneRev >= 0")
    text = f"Scenario #{rev}" if rev is not None else "Scenario #"
    scene_frame(page).get_by_text(text, exact=False).first.wait_for()


def scene_frame(page):
    """The viser iframe as a frame locator."""
    return page.frame_locator("iframe#scene")


def dismiss_scene_notices(page) -> None:
    """Close viser's 'software WebGL' notice (headless chromium renders WebGL in software)."""
    frame = scene_frame(page)
    notice = frame.get_by_text("Software WebGL rendering detected")
    if notice.count():
        close = frame.locator(
            "button.mantine-Notification-closeButton, .mantine-Notification-root button"
        ).first
        if close.count():
            close.click()
            notice.first.wait_for(state="detached", timeout=10_000)


def pixel_stats(page, png: bytes) -> dict:
    """Mean, variance and distinct-colour count of a PNG, decoded by the browser itself."""
    b64 = base64.b64encode(png).decode()
    return page.evaluate(
        """async (b64) => {
            const blob = await (await fetch('data:image/png;base64,' + b64)).blob();
            const bmp = await createImageBitmap(blob);
            const c = new OffscreenCanvas(bmp.width, bmp.height);
            const g = c.getContext('2d');
            g.drawImage(bmp, 0, 0);
            const d = g.getImageData(0, 0, bmp.width, bmp.height).data;
            let n = 0, s = 0, s2 = 0; const colours = new Set();
            for (let i = 0; i < d.length; i += 4) {
                const v = 0.299 * d[i] + 0.587 * d[i + 1] + 0.114 * d[i + 2];
                s += v; s2 += v * v; n++;
                if (i % 16 === 0)
                    colours.add((d[i] >> 3) << 10 | (d[i + 1] >> 3) << 5 | (d[i + 2] >> 3));
            }
            const mean = s / n;
            return {mean, variance: s2 / n - mean * mean, colours: colours.size,
                    width: bmp.width, height: bmp.height};
        }""",
        b64,
    )


def pixel_diff(page, a: bytes, b: bytes) -> float:
    """Fraction of pixels that differ between two PNGs of the same size."""
    return page.evaluate(
        """async ([a, b]) => {
            const load = async (x) => {
                const res = await fetch('data:image/png;base64,' + x);
                const bmp = await createImageBitmap(await res.blob());
                const c = new OffscreenCanvas(bmp.width, bmp.height);
                const g = c.getContext('2d'); g.drawImage(bmp, 0, 0);
                return g.getImageData(0, 0, bmp.width, bmp.height).data;
            };
            const [da, db] = [await load(a), await load(b)];
            if (da.length !== db.length) return 1;
            let diff = 0;
            for (let i = 0; i < da.length; i += 4) {
                const d = Math.abs(da[i] - db[i]) + Math.abs(da[i + 1] - db[i + 1])
                    + Math.abs(da[i + 2] - db[i + 2]);
                if (d > 30) diff++;
            }
            return diff / (da.length / 4);
        }""",
        [base64.b64encode(a).decode(), base64.b64encode(b).decode()],
    )
