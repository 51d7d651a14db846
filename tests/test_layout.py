"""The package layout: every public name imports, and no module imports from a later stage.

The stages, in the order data moves (README "Package layout", CONTRIBUTING.md): a module may
import from its own stage and from the stages before it, never from a later one. Imports inside
functions count as well (they are still dependencies).
"""

from __future__ import annotations

import ast
import importlib
import pkgutil
from pathlib import Path

import pytest

import aerostate

ROOT = Path(aerostate.__file__).parent

#: Stage of every top-level module or subpackage, in the order of the data flow.
STAGES = {
    "errors": 0, "references": 0, "threads": 0, "checks": 0, "workers": 0, "interpolation": 0, "sdp": 0,
    "wing": 1, "schedule": 1, "specification": 1,
    "structure": 2,
    "aero": 3,
    "model": 4,
    "lti": 5,
    "stability": 6,
    "timedomain": 7,
    "lpvmodel": 8,
    "lmi": 9,
    "envelope": 10,
    "studies": 11,
    "report": 12,
    "cli": 13, "__main__": 13, "__init__": 13,
}

SUBPACKAGES = sorted(p.parent.name for p in ROOT.glob("*/__init__.py"))


def _modules() -> list[tuple[str, Path]]:
    out = []
    for path in sorted(ROOT.rglob("*.py")):
        rel = path.relative_to(ROOT).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts = parts[:-1] or ["__init__"]
        out.append((".".join(["aerostate", *parts]) if parts != ["__init__"] else "aerostate", path))
    return out


def _stage(module: str) -> int:
    parts = module.split(".")
    if parts == ["aerostate"]:
        return STAGES["__init__"]
    return STAGES[parts[1]]


def _imports(module: str, path: Path) -> list[str]:
    """Every aerostate module a file imports (relative imports resolved), at any depth of the code."""
    tree = ast.parse(path.read_text())
    package = module if path.name == "__init__.py" else module.rsplit(".", 1)[0]
    found = []
    typing_only = set()
    for node in ast.walk(tree):   # imports under "if TYPE_CHECKING:" are annotations, not dependencies
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            typing_only.update(id(n) for b in node.body for n in ast.walk(b))
    for node in ast.walk(tree):
        if id(node) in typing_only:
            continue
        if isinstance(node, ast.Import):
            found += [a.name for a in node.names if a.name.startswith("aerostate")]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.startswith("aerostate"):
                found.append(target)
    return found


def test_every_module_has_a_known_stage():
    unknown = [m for m, _ in _modules() if m != "aerostate" and m.split(".")[1] not in STAGES]
    assert not unknown, f"add these to STAGES (and to README's package layout): {unknown}"


@pytest.mark.parametrize("module, path", _modules(), ids=[m for m, _ in _modules()])
def test_no_module_imports_from_a_later_stage(module, path):
    mine = _stage(module)
    later = [t for t in _imports(module, path) if _stage(t) > mine]
    assert not later, f"{module} (stage {mine}) imports from later stages: {later}"


def test_no_import_cycles_between_modules():
    mods = dict(_modules())
    graph = {}
    for m, p in mods.items():
        targets = set()
        for t in _imports(m, p):
            while t not in mods and "." in t:      # "from pkg import name" names a module or an attribute
                t = t.rsplit(".", 1)[0]
            if t in mods and t != m and not (m.startswith(t + ".") or t == "aerostate"):
                targets.add(t)                      # a package's own __init__ is a parent, not a peer
        graph[m] = targets
    state: dict[str, int] = {}

    def visit(m: str, trail: list[str]) -> None:
        state[m] = 1
        for t in graph[m]:
            if state.get(t) == 1:
                raise AssertionError("import cycle: " + " -> ".join(trail[trail.index(t):] + [t]))
            if t not in state:
                visit(t, trail + [t])
        state[m] = 2

    for m in graph:
        if m not in state:
            visit(m, [m])


@pytest.mark.parametrize("package", ["aerostate"] + [f"aerostate.{p}" for p in SUBPACKAGES])
def test_every_public_name_imports(package):
    mod = importlib.import_module(package)
    names = getattr(mod, "__all__", None)
    assert names, f"{package} must declare __all__"
    for name in names:
        assert getattr(mod, name) is not None, f"{package}.{name}"
    assert len(set(names)) == len(names), f"{package}.__all__ has duplicates"


@pytest.mark.parametrize("package", SUBPACKAGES)
def test_every_subpackage_says_what_enters_and_what_leaves(package):
    doc = importlib.import_module(f"aerostate.{package}").__doc__ or ""
    if package == "cli":
        assert "aerostate" in doc
        return
    assert "enters" in doc and "leaves" in doc, f"aerostate.{package} docstring: say what enters and what leaves"


def test_every_module_imports():
    for info in pkgutil.walk_packages(aerostate.__path__, "aerostate."):
        if not info.name.endswith("__main__"):        # running it is the CLI
            importlib.import_module(info.name)


def test_public_functions_are_not_shadowed_by_modules():
    """``aerostate.lpv``, ``aerostate.simulate``, ``aerostate.modes`` ... stay the functions (no submodule of the name)."""
    import types

    for name in aerostate.__all__:
        obj = getattr(aerostate, name)
        if callable(obj) and not isinstance(obj, type):
            assert not isinstance(obj, types.ModuleType), name
            assert not (ROOT / name).is_dir() and not (ROOT / f"{name}.py").exists(), \
                f"a module aerostate/{name} would shadow the function aerostate.{name}"


#: Size limits of CONTRIBUTING.md: a module past this is asking to be split; a longer function says why.
MODULE_LINES = 600
FUNCTION_CODE_LINES = 80


@pytest.mark.parametrize("module, path", _modules(), ids=[m for m, _ in _modules()])
def test_modules_and_functions_stay_small(module, path):
    text = path.read_text()
    assert text.count("\n") <= MODULE_LINES, f"{module}: {text.count(chr(10))} lines; split it along responsibilities"
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            doc = ast.get_docstring(node) or ""
            n = node.end_lineno - node.lineno + 1
            if node.body and isinstance(node.body[0], ast.Expr) and isinstance(node.body[0].value, ast.Constant):
                n -= node.body[0].end_lineno - node.body[0].lineno + 1
            assert n <= FUNCTION_CODE_LINES or "Long because" in doc, \
                f"{module}.{node.name}: {n} lines of code; split it or say why in its docstring ('Long because ...')"
