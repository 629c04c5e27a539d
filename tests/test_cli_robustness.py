"""``exocrutch robustness`` end to end, in subprocesses."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from app.cli import main

ROOT = Path(__file__).resolve().parents[1]
FEASIBLE = [
    "--set",
    "friction.mu_crutch=2.5",
    "--set",
    "friction.mu_foot=0.6",
    "--set",
    'options.stage2_contacts="legs_welded"',
]


def cli(*args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "app.cli", "robustness", *args],
        cwd=ROOT,
        capture_output=True,
        timeout=timeout,
    )


def test_help_documents_the_defaults(capsys) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["robustness", "--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    for text in (
        "--samples",
        "--mass-error",
        "--delay",
        "default 0.005",
        "--scheduler",
        "--workers",
        "--push",
    ):
        assert text in out


def test_bad_input_as_main_module_exits_2() -> None:
    """``python -m app.cli`` runs the cli module as ``__main__``: its own InputError is caught."""
    r = cli(*FEASIBLE, "--samples", "0")
    assert r.returncode == 2
    assert b"samples" in r.stderr and b"Traceback" not in r.stderr


def test_infeasible_plan_exits_1_and_says_why(tmp_path: Path) -> None:
    out = tmp_path / "r.json"
    welded = ["--set", 'options.stage2_contacts="legs_welded"']  # the plant's scope
    assert main(["robustness", *welded, "--samples", "2", "-o", str(out)]) == 1
    result = json.loads(out.read_text())
    assert result["nominal"]["feasible"] is False and result["runs"] == []
    assert "mu_crutch" in result["nominal"]["message"]


@pytest.mark.parametrize(
    "args, where",
    [
        (["--samples", "0"], "samples"),
        (["--mass-error", "2"], "perturbation.mass_error"),
        (["--workers", "0"], "workers"),
        (["--set", "gait.d=-1"], "gait.d"),
    ],
)
def test_bad_input_exits_2_naming_the_field(args: list[str], where: str, capsys) -> None:
    assert main(["robustness", *FEASIBLE, *args]) == 2
    assert where in capsys.readouterr().err


@pytest.mark.slow
def test_two_workers_give_the_runs_of_one(tmp_path: Path) -> None:
    base = [*FEASIBLE, "--samples", "2", "--seed", "3", "--mass-error", "0.05", "--no-push-search"]
    results = []
    for workers in ("1", "2"):
        out = tmp_path / f"r{workers}.json"
        r = cli(*base, "--workers", workers, "-o", str(out))
        assert r.returncode == 0, r.stderr
        results.append(json.loads(out.read_text()))
    assert results[0]["runs"] == results[1]["runs"]
    assert results[0]["closed_loop"]["success_rate"] == 1.0
    assert results[0]["open_loop"]["success_rate"] == 0.0
