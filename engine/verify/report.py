"""Verification reports: one row per compared quantity, a tolerance check and a text table."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

#: Tolerances of the brief: stage-1 efforts and Λ relative to the quantity's peak magnitude;
#: stage-2 tip paths absolute [m]; dynamics terms (M, bias, G) relative.
TOL_STAGE1 = 1e-6
TOL_TERMS = 1e-9
TOL_TIP = 1e-3
#: The stance-foot reaction (A21), relative to its peak magnitude.
TOL_FOOT = 1e-6


@dataclass(frozen=True)
class Check:
    """One comparison. ``max_abs`` = max |independent − engine| over samples; ``scale`` the
    reference's peak magnitude (``error = max_abs/scale`` if ``relative`` else ``max_abs``);
    ``tol`` None marks an informational row that does not decide ``passed``."""

    name: str
    max_abs: float
    scale: float
    tol: float | None
    relative: bool = True
    unit: str = ""

    @property
    def error(self) -> float:
        if not self.relative:
            return self.max_abs
        return self.max_abs / self.scale if self.scale > 0 else self.max_abs

    @property
    def passed(self) -> bool:
        return self.tol is None or bool(self.error <= self.tol)

    def to_dict(self) -> dict[str, Any]:
        """Plain data: name, max_abs, scale, error, tol, relative, unit, passed (non-finite
        numbers become None)."""
        return {
            "name": self.name,
            "max_abs": plain(self.max_abs),
            "scale": plain(self.scale),
            "error": plain(self.error),
            "tol": plain(self.tol),
            "relative": self.relative,
            "unit": self.unit,
            "passed": self.passed,
        }


def compare(
    name: str,
    independent: np.ndarray,
    engine: np.ndarray,
    tol: float | None,
    *,
    relative: bool = True,
    unit: str = "",
) -> Check:
    """A ``Check`` of two equally shaped arrays (scale: the engine's peak |value|)."""
    a, b = np.asarray(independent, dtype=float), np.asarray(engine, dtype=float)
    if a.shape != b.shape:
        raise ValueError(f"{name}: shapes differ, {a.shape} vs {b.shape}")
    return Check(
        name,
        float(np.max(np.abs(a - b), initial=0.0)),
        float(np.max(np.abs(b), initial=0.0)),
        tol,
        relative,
        unit,
    )


def distance_check(
    name: str, independent: np.ndarray, engine: np.ndarray, tol: float | None, unit: str = "m"
) -> Check:
    """A ``Check`` on the largest Euclidean distance between two point paths (K, 2)."""
    a, b = np.asarray(independent, dtype=float), np.asarray(engine, dtype=float)
    if a.shape != b.shape:
        raise ValueError(f"{name}: shapes differ, {a.shape} vs {b.shape}")
    d = np.linalg.norm(a - b, axis=-1)
    return Check(
        name,
        float(d.max(initial=0.0)),
        float(np.linalg.norm(b, axis=-1).max(initial=0.0)),
        tol,
        relative=False,
        unit=unit,
    )


@dataclass(frozen=True)
class Report:
    """Checks of one verification (``title``), free-text ``notes`` and the compared arrays in
    ``data`` (not printed). ``passed``: every check with a tolerance is within it. ``parts``:
    the reports a combined report was made of (``combine``, ``verify_all``), for per-part
    tables."""

    title: str
    checks: tuple[Check, ...]
    notes: tuple[str, ...] = ()
    data: Mapping[str, Any] = field(default_factory=dict, repr=False, compare=False)
    parts: tuple[Report, ...] = field(default=(), repr=False, compare=False)

    @property
    def passed(self) -> bool:
        return all(c.passed for c in self.checks)

    @property
    def failures(self) -> tuple[Check, ...]:
        return tuple(c for c in self.checks if not c.passed)

    def check(self, name: str) -> Check:
        """The check called ``name``."""
        for c in self.checks:
            if c.name == name:
                return c
        raise KeyError(name)

    def to_dict(self, *, data: bool = True) -> dict[str, Any]:
        """JSON-friendly plain data: ``title``, ``passed``, ``checks`` (``Check.to_dict``),
        ``notes``, ``table`` (``format_table``) and, if ``data``, ``data`` with arrays as
        (nested) lists and non-finite numbers as None."""
        out: dict[str, Any] = {
            "title": self.title,
            "passed": self.passed,
            "checks": [c.to_dict() for c in self.checks],
            "notes": list(self.notes),
            "table": format_table(self),
        }
        if data:
            out["data"] = plain(self.data)
        return out


def combine(title: str, *reports: Report) -> Report:
    """One report holding every check (names prefixed by their report's title)."""
    checks = tuple(
        Check(f"{r.title}: {c.name}", c.max_abs, c.scale, c.tol, c.relative, c.unit)
        for r in reports
        for c in r.checks
    )
    notes = tuple(n for r in reports for n in r.notes)
    return Report(title, checks, notes, {r.title: r.data for r in reports}, tuple(reports))


def format_table(report: Report) -> str:
    """The report as a fixed-width text table (one row per check) plus its notes."""
    rows = [("quantity", "max |diff|", "peak |ref|", "error", "tol", "ok")]
    for c in report.checks:
        kind = "rel" if c.relative else "abs"
        tol = "-" if c.tol is None else f"{c.tol:.0e} {kind}"
        ok = "info" if c.tol is None else ("yes" if c.passed else "NO")
        unit = f" {c.unit}" if c.unit else ""
        rows.append(
            (c.name, f"{c.max_abs:.3e}{unit}", f"{c.scale:.3e}{unit}", f"{c.error:.3e}", tol, ok)
        )
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    lines = [f"{report.title}: {'PASSED' if report.passed else 'FAILED'}"]
    for j, r in enumerate(rows):
        lines.append(
            "  ".join(
                s.ljust(w) if i == 0 else s.rjust(w)
                for i, (s, w) in enumerate(zip(r, widths, strict=True))
            )
        )
        if j == 0:
            lines.append("  ".join("-" * w for w in widths))
    lines += [f"note: {n}" for n in report.notes]
    return "\n".join(lines)


def plain(x: Any) -> Any:
    """``x`` as JSON-friendly data: arrays → (nested) lists, numpy scalars → Python numbers,
    mappings → dicts with str keys, tuples → lists, NaN/±inf → None."""
    if isinstance(x, np.ndarray):
        if x.dtype.kind == "f" and not np.isfinite(x).all():
            return [plain(v) for v in x]
        return x.tolist()
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (int, np.integer)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        v = float(x)
        return v if math.isfinite(v) else None
    if isinstance(x, Mapping):
        return {str(k): plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [plain(v) for v in x]
    return x
