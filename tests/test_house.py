"""House rules of the engine (issue 10), checked on the source so they cannot erode unnoticed:
no import cycle between framework modules, no function over 60 lines, no class over 200
(docstrings not counted)."""

import ast
from pathlib import Path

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
