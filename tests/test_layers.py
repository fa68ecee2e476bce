"""The import graph runs one way (issue 11, DESIGN.md "Imports run downwards only"):
``routers -> services | execution -> perception | mission | planner | fleet | storage -> domain``.

Every ``import`` in ``app/`` is read from the source (function-level imports included, so a lazy import
cannot hide an arrow), and each package may reach only the packages listed for it below.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

APP = Path(__file__).resolve().parent.parent / "app"
BASE = {"domain", "errors", "config"}  # the vocabulary, the error root and the settings type
STAGES = {"perception", "mission", "planner", "fleet", "storage"}

#: package -> the app packages its modules may import (besides its own)
ALLOWED: dict[str, set[str]] = {
    "domain": {"errors"},
    "errors": set(),
    "config": set(),
    **{stage: set(BASE) for stage in STAGES},
    "execution": BASE | STAGES,
    "services": BASE | STAGES | {"execution"},
    "routers": BASE | {"services", "execution"},
}
#: composition roots: they wire everything and nothing imports them
ROOTS = {"main", "cli", "demo"}


def package_of(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "app"


def app_imports() -> list[tuple[str, str, int]]:
    """(importing module, imported module, line) for every import in app/."""
    found = []
    for path in sorted(APP.rglob("*.py")):
        module = ".".join(("app", *path.relative_to(APP).with_suffix("").parts)).removesuffix(".__init__")
        for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
            if isinstance(node, ast.Import):
                found += [(module, alias.name, node.lineno) for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                found += [(module, node.module, node.lineno)]
                if node.module == "app":  # "from app import x" imports the package x
                    found += [(module, f"app.{alias.name}", node.lineno) for alias in node.names]
    return found


def test_the_graph_is_read():
    """The reader sees the known arrows (a guard against a test that silently checks nothing)."""
    arrows = {(package_of(a), package_of(b)) for a, b, _ in app_imports() if b.startswith("app.")}
    assert ("services", "planner") in arrows and ("routers", "services") in arrows and len(arrows) > 20


@pytest.mark.parametrize("package", sorted(ALLOWED))
def test_imports_run_downwards(package: str):
    """A package imports only the layers below it: never a sibling stage, never upwards."""
    wrong = [f"{src}:{line} imports {dst}" for src, dst, line in app_imports()
             if dst.startswith("app.") and package_of(src) == package
             and package_of(dst) not in ALLOWED[package] | {package}]
    assert not wrong, "\n".join(wrong)


def test_nothing_imports_a_composition_root():
    wrong = [f"{src}:{line} imports {dst}" for src, dst, line in app_imports()
             if dst.startswith("app.") and package_of(dst) in ROOTS and package_of(src) not in ROOTS]
    assert not wrong, "\n".join(wrong)


def test_the_service_ships_no_offline_tooling():
    """No file in app/ imports the renderer, training, reports, benchmarks or tests."""
    wrong = [f"{src}:{line} imports {dst}" for src, dst, line in app_imports()
             if dst.split(".")[0] in ("tools", "benchmarks", "tests")]
    assert not wrong, "\n".join(wrong)


def test_fleet_executes_plans_without_planner_internals():
    wrong = [f"{src}:{line} imports {dst}" for src, dst, line in app_imports()
             if package_of(src) == "fleet" and dst.startswith("app.planner")]
    assert not wrong, "\n".join(wrong)
