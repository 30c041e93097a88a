"""The layout: the engine (src/dem) imports nothing of the study (potcal); the console script runs."""
import ast
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _imported_modules(path: Path):
    tree = ast.parse(path.read_text(), str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield alias.name
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            yield node.module


def test_engine_imports_nothing_of_the_study():
    files = sorted((ROOT / "src" / "dem").rglob("*.py"))
    assert len(files) > 10
    upward = {f"{f.relative_to(ROOT)}: {m}" for f in files for m in _imported_modules(f)
              if m == "potcal" or m.startswith("potcal.")}
    assert not upward


def test_engine_does_not_load_the_study_at_run_time():
    """Importing the engine and running its CLI's help loads no potcal module (lazy imports too)."""
    code = ("import sys, dem, dem.runner, dem.__main__; "
            "print(sorted(m for m in sys.modules if m == 'potcal' or m.startswith('potcal.')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]"


def test_potcal_console_script_runs():
    exe = shutil.which("potcal", path=str(Path(sys.executable).parent))
    assert exe, "the potcal console script is not installed beside this Python (pip install -e .)"
    out = subprocess.run([exe, "--help"], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    for cmd in ("pot", "bonds", "drop", "sensor", "synthesize"):
        assert cmd in out.stdout
    ver = subprocess.run([exe, "--version"], capture_output=True, text=True, timeout=120)
    assert ver.returncode == 0 and ver.stdout.startswith("potcal ")


def test_engine_cli_points_to_the_experiment_cli():
    out = subprocess.run([sys.executable, "-m", "dem", "pot", "-o", "x"], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 2 and "potcal pot" in out.stderr
