"""``exocrutch sweep`` end to end, in subprocesses."""

from __future__ import annotations

import csv
import fcntl
import io
import json
import os
import pty
import struct
import subprocess
import sys
import termios
from pathlib import Path

import numpy as np
import pytest

from engine.params import scenario_from_dict
from engine.pipeline import analyze
from engine.results import SUMMARY_NEEDS

ROOT = Path(__file__).resolve().parents[1]
FAST = ["--set", "sampling.rate_hz=200"]


def cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "app.cli", *args], cwd=ROOT, capture_output=True, timeout=300
    )


def no_timing(summary: dict) -> dict:
    return {k: v for k, v in summary.items() if k != "timing_ms"}


def test_json_points_in_grid_order_equal_single_analyses() -> None:
    r = cli(
        "sweep",
        *FAST,
        "--set",
        "body.motor_masses.3=0.5",
        "--param",
        "gait.d=0.25:0.29:3",
        "--param",
        "bounds.f6_max=[1000, 2700]",
        "--workers",
        "2",
    )
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["workers"] == 2 and out["elapsed_s"] > 0
    assert out["left_out"] == {"tip_error_max_m": ["simulation"]}
    ds = np.linspace(0.25, 0.29, 3).tolist()
    assert out["params"] == [
        {"path": "gait.d", "values": ds},
        {"path": "bounds.f6_max", "values": [1000, 2700]},
    ]
    assert [p["values"] for p in out["points"]] == [
        {"gait.d": d, "bounds.f6_max": f} for d in ds for f in (1000, 2700)
    ]
    masses = [0.2, 0.2, 0.2, 0.5, 0.2, 0.2, 0.2, 0.2, 0.2]
    for p in out["points"][::2]:
        sc = scenario_from_dict(
            {
                "sampling": {"rate_hz": 200},
                "body": {"motor_masses": masses},
                "gait": {"d": p["values"]["gait.d"]},
                "bounds": {"f6_max": p["values"]["bounds.f6_max"]},
            }
        )
        want = no_timing(analyze(sc).to_dict()["summary"])
        assert no_timing(p["summary"]) == {k: v for k, v in want.items() if k not in SUMMARY_NEEDS}
        assert p["error"] is None


def test_csv_one_row_per_point_with_dotted_columns(tmp_path: Path) -> None:
    out = tmp_path / "sweep.csv"
    welded = ("--set", 'options.stage2_contacts="legs_welded"')  # feasible at the loose bound
    r = cli(
        "sweep",
        *FAST,
        *welded,
        "--param",
        "bounds.tau5_max=100:10000:3",
        "--log",
        "bounds.tau5_max",
        "--fields",
        "stage1_peak,sdot0_interval,stage2_feasible",
        "--format",
        "csv",
        "-o",
        str(out),
        "--workers",
        "1",
    )
    assert r.returncode == 0, r.stderr
    rows = list(csv.DictReader(io.StringIO(out.read_text())))
    assert [float(row["bounds.tau5_max"]) for row in rows] == pytest.approx([100, 1000, 10000])
    assert {"stage1_peak.tau5", "stage1_peak.f6", "feasible", "limit"} <= set(rows[0])
    # the tight bound leaves no feasible ṡ0: an empty interval, stage 2 infeasible
    assert rows[0]["stage2_feasible"] == "False" and rows[0]["sdot0_interval.0"] == ""
    assert rows[2]["stage2_feasible"] == "True" and float(rows[2]["sdot0_interval.0"]) > 0


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["--param", "gait.d=0.2:0.3:0"], "--param gait.d=0.2:0.3:0: num: must be an integer ≥ 1"),
        (["--param", "gait.dd=0.2:0.3:2"], "unknown field 'dd' of gait"),
        (["--param", "gait.d=0.2:0.3"], "expected PATH=START:STOP:N"),
        (["--param", "gait.d=[0.2,"], "not a JSON list"),
        (["--param", "gait.v=-1:1:3", "--log", "gait.v"], "start: must be positive for log"),
        (["--param", "gait.d=0.2:0.3:2", "--log", "gait.v"], "--log gait.v: no --param gait.v"),
        (["--param", "gait.d=0.2:0.3:2", "--fields", "mu"], "--fields[0]: unknown summary key"),
        (["--param", "gait.d=0.2:0.3:200", "--param", "gait.v=0.2:0.3:101"], "at most 20000"),
        (["--param", "gait.d=0.2:0.3:2", "--set", "gait.v=-1"], "gait.v: "),
        (["--param", "gait.d=0.2:0.3:2", "--workers", "0"], "--workers: must be at least 1"),
    ],
)
def test_bad_input_exits_2_naming_the_option(args: list[str], words: str) -> None:
    r = cli("sweep", *args)
    assert r.returncode == 2, r.stderr
    assert r.stdout == b"" and words in r.stderr.decode()


def test_a_failing_point_is_a_row_not_an_abort() -> None:
    r = cli("sweep", *FAST, "--param", "body.L1=[0.1, 0.4]", "--workers", "1")
    assert r.returncode == 0, r.stderr
    bad, good = json.loads(r.stdout)["points"]
    assert bad["limit"] == "error" and "unreachable" in bad["error"]["message"]
    assert bad["summary"] is None and good["error"] is None


def test_progress_bar_on_a_terminal() -> None:
    main, tty = pty.openpty()
    fcntl.ioctl(tty, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 100, 0, 0))  # 100 columns
    try:
        proc = subprocess.run(
            [
                sys.executable,
                "-m",
                "app.cli",
                "sweep",
                *FAST,
                "--param",
                "gait.d=0.25:0.29:4",
                "--workers",
                "1",
            ],
            cwd=ROOT,
            stderr=tty,
            stdout=subprocess.PIPE,
            timeout=300,
        )
        os.close(tty)
        tty = -1
        seen = b""
        while True:
            try:
                chunk = os.read(main, 4096)
            except OSError:
                break
            if not chunk:
                break
            seen += chunk
    finally:
        os.close(main)
        if tty >= 0:
            os.close(tty)
    assert proc.returncode == 0
    text = seen.decode(errors="replace")
    assert "sweep" in text and "4/4" in text and "100%" in text
    assert len(json.loads(proc.stdout)["points"]) == 4
    # without a terminal there is no bar
    r = cli("sweep", *FAST, "--param", "gait.d=[0.27]", "--workers", "1")
    assert r.returncode == 0 and b"%" not in r.stderr
