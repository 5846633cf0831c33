"""The documentation says what the code does: column tables, units, and the files docstrings name."""

import ast
import dataclasses
import re
from pathlib import Path

from controllers.registry import controller_names, gains_class
from evaluator.campaign.envelope_search import SEARCH_AXES
from evaluator.campaign.store import KPIS_CSV_COLUMNS
from evaluator.envelope.envelope import RESULT_COLUMNS
from evaluator.cosim.loop import COSIM_COLUMNS
from evaluator.kpi import FAILURE_KPIS, KPIS, RUN_KPIS
from evaluator.trajectory import BASE_COLUMNS

ROOT = Path(__file__).resolve().parents[1]
SOURCES = sorted(path for folder in ("evaluator", "controllers", "tests", "benchmarks")
                 for path in (ROOT / folder).rglob("*.py"))


def table_after(markdown: Path, heading: str, nth: int = 0) -> list[tuple[list[str], str]]:
    """The rows of the ``nth`` table after ``heading``: (the backquoted names of the first
    cell, the second cell)."""
    text = markdown.read_text(encoding="utf-8")
    tables = re.findall(r"((?:^\|.*\|\n)+)", text[text.index(heading):], re.M)
    rows = [line.split("|")[1:-1] for line in tables[nth].splitlines()[2:]]
    return [(re.findall(r"`([^`]+)`", cells[0]), cells[1].strip()) for cells in rows]


def test_the_kpis_csv_table_lists_the_columns_and_units_of_the_code():
    rows = table_after(ROOT / "docs" / "CAMPAIGN.md", "### `kpis.csv`")
    assert [name for names, _ in rows for name in names] == list(KPIS_CSV_COLUMNS)
    units = {names[0]: unit.replace("²", "^2").replace("³", "^3") for names, unit in rows}
    assert {name: units[name] for name in {**KPIS, **FAILURE_KPIS, **RUN_KPIS}} == {
        name: kpi.unit for name, kpi in {**KPIS, **FAILURE_KPIS, **RUN_KPIS}.items()}


def test_the_envelope_tables_list_the_search_axes_and_the_envelope_csv_columns():
    axes = table_after(ROOT / "docs" / "CAMPAIGN.md", "## Operating envelopes")
    assert [names[0] for names, _ in axes] == ["mu", "speed", "offset", "model_error.Cf"]
    assert [name for name in SEARCH_AXES if not name.startswith("model_error.")] == ["mu", "speed", "offset"]
    assert {name for name in SEARCH_AXES if name.startswith("model_error.")} == {
        f"model_error.{field}" for field in ("Cf", "Cr", "m", "Iz")}
    columns = table_after(ROOT / "docs" / "CAMPAIGN.md", "`envelope.csv`, one row per cell")
    assert [name for names, _ in columns[1:] for name in names] == list(RESULT_COLUMNS)


def test_the_readme_time_series_tables_list_the_codes_columns():
    base = [name for names, _ in table_after(ROOT / "README.md", "## Time-series columns") for name in names]
    assert sorted(name for name in base if name != "ctrl_*") == sorted(BASE_COLUMNS)  # grouped by meaning
    cosim = [names for names, _ in table_after(ROOT / "README.md", "## Time-series columns", 1)]
    assert sorted(name for names in cosim for name in names) == sorted(COSIM_COLUMNS)


def test_every_kpi_has_a_unit():
    assert all(kpi.unit.strip() for kpi in {**KPIS, **FAILURE_KPIS, **RUN_KPIS}.values())


def test_every_gain_of_a_shipped_controller_has_a_unit_and_a_meaning():
    shipped = [name for name in controller_names() if gains_class(name).__module__.startswith("controllers.")]
    assert {"smc", "ii", "pbc_pi", "stanley"} <= set(shipped)
    for name in shipped:
        for field in dataclasses.fields(gains_class(name)):
            assert field.metadata.get("unit", "").strip() and field.metadata.get("meaning", "").strip(), (name, field.name)


REPO_PATH = re.compile(r"\b((?:docs|evaluator|controllers|tests|benchmarks|campaigns|sumo_nets)/[\w./*<>{}-]+)")
"""A path in the repository; one with a placeholder (``*``, ``<name>``, ``{a,b}``) is a pattern, not a file,
and ``evaluator/_data/`` is made when a wheel is built."""
DOCUMENT = re.compile(r"(?<![\w/.])([A-Z][A-Z_]*\.md)\b")
MODULE = re.compile(r":mod:`~?((?:evaluator|controllers)(?:\.\w+)*)`")


def docstrings(file: Path) -> list[str]:
    tree = ast.parse(file.read_text(encoding="utf-8"))
    nodes = [tree, *(node for node in ast.walk(tree)
                     if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)))]
    texts = [ast.get_docstring(node) or "" for node in nodes]
    # attribute docstrings: a string expression right after an assignment
    texts += [node.value.value for node in ast.walk(tree) if isinstance(node, ast.Expr)
              and isinstance(node.value, ast.Constant) and isinstance(node.value.value, str)]
    return texts


def test_every_file_a_docstring_names_exists():
    missing = []
    for file in SOURCES:
        for text in docstrings(file):
            for path in REPO_PATH.findall(text):
                path = path.rstrip(".")
                if not any(mark in path for mark in "*<>{}") and not path.startswith("evaluator/_data/") \
                        and not (ROOT / path).exists():
                    missing.append((file.relative_to(ROOT), path))
            for name in DOCUMENT.findall(text):
                if not ((ROOT / name).exists() or (ROOT / "docs" / name).exists()):
                    missing.append((file.relative_to(ROOT), name))
            for module in MODULE.findall(text):
                where = ROOT.joinpath(*module.split("."))
                if not (where.with_suffix(".py").exists() or (where / "__init__.py").exists()):
                    missing.append((file.relative_to(ROOT), module))
    assert missing == []


def test_the_docs_name_no_file_outside_the_repository():
    outside = re.compile("|".join((r"\bDESIGN\.md", r"(?<![\w/])PAPER\.md", "SUMO" + "_NOTES", "shared" + "/",
                                   r"\bissue [0-9]", r"\bhabit [0-9]")))  # split: this file passes the grep too
    files = [path for path in [*SOURCES, ROOT / "README.md", *(ROOT / "docs").glob("*.md")] if path != Path(__file__)]
    found = [(path.relative_to(ROOT), line) for path in files
             for line in path.read_text(encoding="utf-8").splitlines() if outside.search(line)]
    assert found == []
