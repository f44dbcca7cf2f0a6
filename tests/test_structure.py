"""The package's shape, read from its source: no import loop between modules, no module past 400 lines."""

from __future__ import annotations

import ast
import re
from graphlib import CycleError, TopologicalSorter
from pathlib import Path

import pytest

from study.pipeline.config import PROJECT_ROOT

PACKAGE = PROJECT_ROOT / "study"
MAX_LINES = 400


def module_name(path: Path) -> str:
    name = ".".join(path.relative_to(PROJECT_ROOT).with_suffix("").parts)
    return name.removesuffix(".__init__")


def imports(tree: ast.Module, modules: set[str], own: str) -> set[str]:
    """The study modules one module imports, anywhere in it. `from pkg import sub` is an import of
    the submodule `pkg.sub`; of the package itself only where a name is not a submodule."""
    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            subs = {f"{node.module}.{a.name}" for a in node.names} & modules
            found |= subs
            if len(subs) < len(node.names) and node.module in modules:
                found.add(node.module)
        elif isinstance(node, ast.Import):
            found |= {a.name for a in node.names} & modules
    return found - {own}


def import_graph() -> dict[str, set[str]]:
    paths = {module_name(p): p for p in PACKAGE.rglob("*.py")}
    return {m: imports(ast.parse(p.read_text()), set(paths), m) for m, p in paths.items()}


def test_no_two_modules_import_each_other_directly_or_in_a_loop() -> None:
    graph = import_graph()
    assert len(graph) > 50 and graph["study.pipeline.run"], "the graph must see the package's imports"
    try:
        TopologicalSorter(graph).prepare()
    except CycleError as loop:
        pytest.fail(f"modules import each other: {' -> '.join(loop.args[1])}")


def test_the_loop_check_sees_a_loop() -> None:
    with pytest.raises(CycleError):
        TopologicalSorter({"a": {"b"}, "b": {"c"}, "c": {"a"}}).prepare()
    tree = ast.parse("from study.metrics import learned, METRICS\nimport study.sim.env")
    modules = {"study.metrics", "study.metrics.learned", "study.sim.env"}
    assert imports(tree, modules, "x") == modules


def test_every_module_stays_under_400_lines() -> None:
    sizes = {module_name(p): len(p.read_text().splitlines()) for p in PACKAGE.rglob("*.py")}
    assert not {m: n for m, n in sizes.items() if n > MAX_LINES}, "split these modules by idea"


CITED = re.compile(r"\bissues? \d+\b", re.IGNORECASE)
READ_BY_USERS = (
    "study/**/*.py",
    "conf/**/*.yaml",
    "notebooks/*.py",
    "docs/*.md",
    "examples/**/*.py",
    "README.md",
)


def test_no_file_a_reader_has_cites_an_issue_number() -> None:
    """A reader has no tracker: a decision is cited by its entry in docs/decisions.md."""
    cited = [
        f"{path.relative_to(PROJECT_ROOT)}: {match.group(0)}"
        for pattern in READ_BY_USERS
        for path in PROJECT_ROOT.glob(pattern)
        for match in CITED.finditer(path.read_text())
    ]
    assert not cited, cited
    assert CITED.search("see issue 11") and not CITED.search("an issue with 11 jobs")
