"""The package keeps its dependency rule: `engine` needs only numpy and scipy."""

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FORBIDDEN = ("fastapi", "viser", "plotly", "pydantic", "starlette", "uvicorn")

# Imports every module of `engine` (engine.pipeline, the end-to-end entry point, first) in a
# fresh interpreter and prints which forbidden top-level packages ended up in sys.modules.
PROBE = """
import importlib, json, pkgutil, sys
import engine
modules = ["engine.pipeline"] + [
    m.name for m in pkgutil.walk_packages(engine.__path__, "engine.", onerror=lambda name: None)
]
for name in dict.fromkeys(modules):
    try:
        importlib.import_module(name)
    except ModuleNotFoundError as error:
        if error.name != name:
            raise
loaded = {name.partition(".")[0] for name in sys.modules}
print(json.dumps(sorted(loaded & set(sys.argv[1:]))))
"""


def test_engine_imports_no_web_plotting_or_ui_package() -> None:
    proc = subprocess.run(
        [sys.executable, "-c", PROBE, *FORBIDDEN],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout.splitlines()[-1]) == [], "engine imports these"


def test_test_modules_have_unique_names() -> None:
    """pytest imports test files by their basename (rootdir, no packages): two files of one
    name in different folders cannot both be collected."""
    names = [p.name for p in (ROOT / "tests").rglob("test_*.py")]
    assert len(names) == len(set(names)), sorted(n for n in names if names.count(n) > 1)
