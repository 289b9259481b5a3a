"""The package layering (pyproject.toml, [tool.importlinter]) and the public API."""

import ast
import subprocess
import sys
from pathlib import Path

import jaxspmhd as jsm

ROOT = Path(__file__).resolve().parents[1]


def test_import_contracts_kept():
    """A cycle or an upward import between subpackages breaks a contract."""
    result = subprocess.run(
        [
            sys.executable,
            "-c",
            "import sys; from importlinter.cli import lint_imports_command;"
            " sys.exit(lint_imports_command())",
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-2000:]
    assert "0 broken" in result.stdout


def test_no_subpackage_imports_the_package_root():
    """``from jaxspmhd import X`` inside the package would hide a cycle from the layers
    contract (the root re-exports every layer)."""
    offenders = []
    for path in (ROOT / "jaxspmhd").rglob("*.py"):
        if path.name == "__init__.py" and path.parent.name == "jaxspmhd":
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module == "jaxspmhd":
                offenders.append(f"{path.relative_to(ROOT)}:{node.lineno}")
            if isinstance(node, ast.Import) and any(
                a.name == "jaxspmhd" for a in node.names
            ):
                offenders.append(f"{path.relative_to(ROOT)}:{node.lineno}")
    assert not offenders, f"imports of the package root: {offenders}"


def test_public_api_is_documented():
    """Every public name is reachable from ``jaxspmhd`` and has a docstring."""

    def documented(name):
        doc = (getattr(jsm, name).__doc__ or "").strip()
        # a dataclass without a docstring gets its signature as __doc__
        return bool(doc) and not doc.startswith(f"{name}(")

    missing = [
        name for name in jsm.__all__ if name != "__version__" and not documented(name)
    ]
    assert not missing, f"public names without a docstring: {missing}"
    for name in (
        "build_setup",
        "list_problems",
        "run",
        "Run",
        "RunResult",
        "read_run",
        "read_snapshot",
        "SimulationError",
        "InputError",
        "make_step",
        "advance",
        "VectorPotential",
        "DirectInduction",
        "CubicSpline",
        "State",
        "Params",
        "Config",
    ):
        assert name in jsm.__all__, f"jaxspmhd.{name} is not public"
