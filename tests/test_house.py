"""House rules of the engine (issue 10), checked on the source so they cannot erode unnoticed:
no import cycle between framework modules, no function over 60 lines, no class over 200
(docstrings not counted); the wings of the framework (issue 20) and the layers they keep; every
import path the docs name works."""

import ast
import importlib
import re
import subprocess
import sys
from pathlib import Path

import pytest

import hydrosph

FRAMEWORK = Path(hydrosph.__file__).parent
MAX_FUNCTION, MAX_CLASS = 60, 200


def modules():
    for path in sorted(FRAMEWORK.rglob("*.py")):
        rel = path.relative_to(FRAMEWORK).with_suffix("")
        parts = [p for p in rel.parts if p != "__init__"]
        yield ".".join(["hydrosph", *parts]), path, ast.parse(path.read_text())


def imports(name: str, tree: ast.Module, is_package: bool, known=()) -> set[str]:
    """Framework modules imported anywhere in a module (also inside functions). ``from X import
    y`` imports module ``X.y`` when that is a module (``known``), else module X."""
    package = name if is_package else name.rsplit(".", 1)[0]
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            base = package
            for _ in range(max(node.level - 1, 0)):
                base = base.rsplit(".", 1)[0]
            mod = (f"{base}.{node.module}" if node.module else base) if node.level else node.module
            if mod and mod.startswith("hydrosph") and not mod.startswith("hydrosph.plugins"):
                subs = {f"{mod}.{a.name}" for a in node.names} & set(known)
                out |= subs if len(subs) == len(node.names) else subs | {mod}
        elif isinstance(node, ast.Import):
            out.update(a.name for a in node.names if a.name.startswith("hydrosph."))
    return out


def test_no_import_cycle_in_the_framework():
    mods = {name: (path, tree) for name, path, tree in modules()}
    graph = {name: {m for m in imports(name, tree, path.name == "__init__.py", mods)
                    if m in mods and m != name and m != "hydrosph"}
             for name, (path, tree) in mods.items()}
    import graphlib

    try:
        list(graphlib.TopologicalSorter(graph).static_order())
    except graphlib.CycleError as exc:
        raise AssertionError(f"import cycle: {' -> '.join(exc.args[1])}") from None


def test_functions_and_classes_stay_small():
    too_long = []
    for name, path, tree in modules():
        for node in ast.walk(tree):
            limit = MAX_CLASS if isinstance(node, ast.ClassDef) else MAX_FUNCTION
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                length = node.end_lineno - node.lineno + 1 - _docstring_lines(node)
                if length > limit:
                    too_long.append(f"{path.relative_to(FRAMEWORK)}:{node.lineno} {node.name}: "
                                    f"{length} lines (limit {limit})")
    assert not too_long, "\n".join(too_long)


def _docstring_lines(node) -> int:
    """Docstrings do not count: numpydoc parameter lists are wanted, not a sign of size."""
    first = node.body[0] if node.body else None
    if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant) \
            and isinstance(first.value.value, str):
        return first.end_lineno - first.lineno + 1
    return 0


def test_the_rules_see_a_real_cycle(tmp_path):
    """The cycle check would catch one (two modules importing each other)."""
    a = ast.parse("from .b import x\n")
    b = ast.parse("def f():\n    from .a import y\n")
    assert imports("hydrosph.a", a, False) >= {"hydrosph.b"}
    assert imports("hydrosph.b", b, False) >= {"hydrosph.a"}


# --------------------------------------------------------------------------- the wings
#: the plugin contract at the top level; each wing imports only the layers before it. The
#: package's __init__ (the Python API), __main__ and the command line are the front door and
#: may import anything; hydrosph.testing, shipped for plugin authors, sits beside them.
LAYERS = ("contract", "geometry", "engine", "runs", "results", "studies")
CONTRACT = {"hookspecs", "pluginmanager", "registry", "terms", "kinds", "params", "fields",
            "errors", "config"}
FRONT = {"hydrosph", "hydrosph.__main__", "hydrosph.cli"}


def _layer(name: str) -> str | None:
    parts = name.split(".")[1:]
    if not parts or name in FRONT or parts[0] == "testing":
        return None
    return parts[0] if parts[0] in hydrosph.WINGS else "contract"


def test_the_framework_folder_shows_its_wings():
    top = {p.stem for p in FRAMEWORK.glob("*.py")} - {"__init__", "__main__", "cli"}
    assert top == CONTRACT, f"top-level modules beside the contract: {sorted(top - CONTRACT)}"
    for wing, members in hydrosph.WINGS.items():
        on_disk = {p.stem for p in (FRAMEWORK / wing).glob("*.py")} - {"__init__"}
        assert on_disk == set(members), (wing, sorted(on_disk ^ set(members)))


def test_each_wing_imports_only_the_layers_before_it():
    mods = {name: (path, tree) for name, path, tree in modules()}
    upward = []
    for name, (path, tree) in mods.items():
        mine = _layer(name)
        if mine is None:
            continue
        for dep in imports(name, tree, path.name == "__init__.py", mods):
            theirs = _layer(dep) if dep in mods else None
            if dep == "hydrosph" or theirs is None:
                if dep != "hydrosph" and dep in mods:
                    upward.append(f"{name} -> {dep} (the front door)")
                continue
            if LAYERS.index(theirs) > LAYERS.index(mine):
                upward.append(f"{name} ({mine}) -> {dep} ({theirs})")
    assert not upward, "imports against the layers:\n" + "\n".join(sorted(upward))


def test_the_layer_rule_sees_an_upward_import():
    tree = ast.parse("from ..runs.simulation import Simulation\n")
    deps = imports("hydrosph.engine.passes", tree, False, {"hydrosph.runs.simulation"})
    assert deps == {"hydrosph.runs.simulation"}
    assert LAYERS.index(_layer("hydrosph.runs.simulation")) > LAYERS.index(
        _layer("hydrosph.engine.passes"))


def _documented_paths() -> set[str]:
    """Every ``hydrosph.x.y`` a doc, the README, a plugin or a docs/benchmarks script names
    (imports, prose, code blocks), file names (``hydrosph.lock``) aside."""
    root = Path(__file__).resolve().parents[1]
    files = [root / "README.md", *(root / "docs").rglob("*.md"), *(root / "docs").rglob("*.py"),
             *(root / "benchmarks").glob("*.py"), *(root / "plugins").rglob("*.py"),
             *(root / "tests" / "sample_plugin").rglob("*.py")]
    texts = [p.read_text() for p in files]
    found = set()
    for text in texts:
        found |= set(re.findall(r"(?<![\w/.])hydrosph(?:\.[a-z_]\w*)+"
                                r"(?![\w.]*\.(?:py|yaml|nc|md|png)\b)", text))
    return {f for f in found if "__main__" not in f}


def test_every_documented_import_path_works():
    broken = []
    for path in sorted(_documented_paths()):
        head, parts = path, []
        while True:  # a module, or a module's attribute (hydrosph.testing.check_term)
            try:
                obj = importlib.import_module(head)
                break
            except ModuleNotFoundError:
                head, _, last = head.rpartition(".")
                parts.insert(0, last)
                if head == "":
                    obj = None
                    break
        for attr in parts:
            obj = getattr(obj, attr, None)
        if obj is None:
            broken.append(path)
    assert len(_documented_paths()) > 60
    assert not broken, f"documented but not importable: {broken}"


@pytest.mark.parametrize("old, new", [("hydrosph.simulation", "hydrosph.runs.simulation"),
                                      ("hydrosph.jit", "hydrosph.engine.jit"),
                                      ("hydrosph.particles", "hydrosph.runs.particles"),
                                      ("hydrosph.references", "hydrosph.results.references"),
                                      ("hydrosph.studyresult", "hydrosph.studies.studyresult")])
def test_an_old_path_is_the_same_module(old, new):
    """Aliases, not copies: a class imported both ways is one class, and the module keeps its
    own name (what pickle, numba's cache and tracebacks see)."""
    assert importlib.import_module(old) is importlib.import_module(new)
    assert importlib.import_module(old).__spec__.name == new


def test_import_hydrosph_is_light():
    """The command line's first line comes before numba, xarray or netCDF4 are imported."""
    code = ("import sys, hydrosph, hydrosph.cli; "
            "print(sorted(m for m in ('numba', 'xarray', 'netCDF4', 'pydantic', 'dask') "
            "if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]", out.stdout
