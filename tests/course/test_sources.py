"""The notebooks match their sources, carry correct nbgrader metadata, name the library
version they were written for, and call only what the library has."""

import ast
import importlib
import inspect
from pathlib import Path

import nbformat
import pytest
from IPython.core.inputtransformer2 import TransformerManager

import realant_edu
from realant_edu.course.check import get_exercise
from realant_edu.course.notebook_source import SourceError, build_all, parse, sources

ROOT = Path(__file__).resolve().parents[2]
NOTEBOOKS = ROOT / "notebooks"
PATHS = sorted(NOTEBOOKS.glob("[0-9][0-9]_*.ipynb"))


def test_every_lesson_has_a_source_and_a_notebook():
    stems = [p.stem for p in sources(NOTEBOOKS)]
    assert stems == [p.stem for p in PATHS]
    assert [s[:2] for s in stems][:1] == ["00"]


def test_committed_notebooks_match_their_sources():
    stale = build_all(NOTEBOOKS, check_only=True)
    assert not stale, f"run `realant course build`: {[p.name for p in stale]} differ from notebooks/src"


def test_parse_rejects_bad_markers_and_missing_solution_markers():
    with pytest.raises(SourceError, match="unknown cell marker"):
        parse("# %% sol x\npass\n", "x.py")
    with pytest.raises(SourceError, match="BEGIN SOLUTION"):
        parse("# %% solution l00_x\nx = 1\n", "x.py")


@pytest.mark.parametrize("path", PATHS, ids=[p.stem for p in PATHS])
def test_nbgrader_metadata_and_exercises(path):
    nb = nbformat.read(path, as_version=4)
    assert nb.metadata["realant_edu"]["written_for"] == realant_edu.__version__
    assert any("written_for(" in c.source for c in nb.cells if c.cell_type == "code")
    solutions, tests = [], []
    for cell in nb.cells:
        meta = cell.metadata.get("nbgrader")
        if not meta:
            continue
        assert meta["schema_version"] == 3
        if meta["solution"]:
            solutions.append(meta["grade_id"])
            assert "### BEGIN SOLUTION" in cell.source and "### END SOLUTION" in cell.source
        if meta["grade"]:
            tests.append(meta["grade_id"])
            assert meta["points"] > 0 and meta["locked"]
            assert "raises-exception" in cell.metadata["tags"]
            exercise = get_exercise(meta["grade_id"].removesuffix("_test"))
            assert meta["points"] == exercise.points, f"{meta['grade_id']}: points differ from the exercise's"
    # each solution has its autograded test, and each test its exercise
    assert sorted(s + "_test" for s in solutions) == sorted(tests)


def _code(nb) -> list[str]:
    tm = TransformerManager()
    return [tm.transform_cell(c.source) for c in nb.cells if c.cell_type == "code"]


def _resolve(module_name: str, chain: list[str]) -> str | None:
    """Walk ``module.a.b.c``; return an error text at the first name that does not exist."""
    obj = importlib.import_module(module_name)
    path = module_name
    for name in chain:
        if hasattr(obj, name):
            obj = getattr(obj, name)
        elif inspect.ismodule(obj):
            try:
                obj = importlib.import_module(f"{obj.__name__}.{name}")
            except ModuleNotFoundError:
                return f"{path}.{name} does not exist"
        else:
            return f"{path}.{name} does not exist"
        path = f"{path}.{name}"
        if not (inspect.ismodule(obj) or inspect.isclass(obj)):
            break  # past a function or value: further attributes are on runtime objects
    return None


def library_uses(source: str) -> list[tuple[str, list[str]]]:
    """(module, attribute chain) for every use of realant_edu in some code."""
    tree = ast.parse(source)
    aliases: dict[str, tuple[str, list[str]]] = {}
    uses: list[tuple[str, list[str]]] = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.name.split(".")[0] == "realant_edu":
                    uses.append((a.name, []))
                    if a.asname:
                        aliases[a.asname] = (a.name, [])
                    else:
                        aliases["realant_edu"] = ("realant_edu", [])
        elif isinstance(node, ast.ImportFrom) and node.module and node.module.split(".")[0] == "realant_edu":
            for a in node.names:
                uses.append((node.module, [a.name]))
                aliases[a.asname or a.name] = (node.module, [a.name])
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute):
            chain = []
            base = node
            while isinstance(base, ast.Attribute):
                chain.append(base.attr)
                base = base.value
            if isinstance(base, ast.Name) and base.id in aliases:
                module, prefix = aliases[base.id]
                uses.append((module, prefix + chain[::-1]))
    return uses


def test_library_uses_finds_stale_calls():
    code = "from realant_edu import robot\nimport realant_edu.course as c\nrobot.leg_points\nrobot.no_such\nc.check\n"
    problems = [p for m, ch in library_uses(code) if (p := _resolve(m, ch))]
    assert problems == ["realant_edu.robot.no_such does not exist"]


@pytest.mark.parametrize("path", PATHS, ids=[p.stem for p in PATHS])
def test_notebook_calls_only_what_the_library_has(path):
    nb = nbformat.read(path, as_version=4)
    problems = []
    for code in _code(nb):
        for module, chain in library_uses(code):
            err = _resolve(module, chain)
            if err:
                problems.append(err)
    assert not problems, f"{path.name} calls what realant_edu does not have: {sorted(set(problems))}"
