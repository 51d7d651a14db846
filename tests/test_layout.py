"""The package layout: every public name imports, and no module imports from a later stage.

The stages, in the order data moves (README "Package layout", CONTRIBUTING.md): a module may
import from its own stage and from the stages before it, never from a later one. Imports inside
functions and under ``if TYPE_CHECKING:`` count as well (they are still dependencies: an
annotation-only import circle is still a circle a reader has to untangle).

The limits of the layout (issue 19): no module over 500 lines; no function over 80 lines of code
without a stated reason; no ``_``-prefixed name imported from another module; no import cycle;
no block of more than 10 lines repeated in the package. Offenders under ``aerostate/lmi/`` wait
for its split in :data:`LMI_PENDING`; everything else passes without an allowlist.
"""

from __future__ import annotations

import ast
import importlib
import io
import pkgutil
import tokenize
from collections import defaultdict
from pathlib import Path

import pytest

import aerostate

ROOT = Path(aerostate.__file__).parent

#: Stage of every top-level module or subpackage, in the order of the data flow.
STAGES = {
    "errors": 0, "references": 0, "threads": 0, "checks": 0, "workers": 0, "compat": 0, "interpolation": 0,
    "sdp": 0,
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


def _imports(module: str, path: Path, text: str | None = None) -> list[str]:
    """Every aerostate module a file imports (relative imports resolved), at any depth of the code.

    ``from package import name`` counts as an import of ``package.name`` when that is a module of the
    package (``from . import feedback`` depends on the module ``feedback``, not only on the package).
    Imports under ``if TYPE_CHECKING:`` count.
    """
    tree = ast.parse(path.read_text() if text is None else text)
    package = module if path.name == "__init__.py" else module.rsplit(".", 1)[0]
    mods = _module_names()
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [a.name for a in node.names if a.name.startswith("aerostate")]
        elif isinstance(node, ast.ImportFrom):
            target = _from_target(package, node)
            if target.startswith("aerostate"):
                found.append(target)
                found += [f"{target}.{a.name}" for a in node.names if f"{target}.{a.name}" in mods]
    return found


def _from_target(package: str, node: ast.ImportFrom) -> str:
    """The absolute module a ``from ... import`` statement reads from."""
    if not node.level:
        return node.module or ""
    base = package.split(".")
    base = base[:len(base) - node.level + 1]
    return ".".join(base + ([node.module] if node.module else []))


def _module_names() -> set[str]:
    return {m for m, _ in _modules()}


def _import_graph(modules: dict[str, Path]) -> dict[str, set[str]]:
    """Module -> the modules it imports (a package's own ``__init__`` is a parent, not a peer)."""
    graph = {}
    for m, p in modules.items():
        targets = set()
        for t in _imports(m, p):
            while t not in modules and "." in t:      # "from pkg import name" names a module or an attribute
                t = t.rsplit(".", 1)[0]
            if t in modules and t != m and not (m.startswith(t + ".") or t == "aerostate"):
                targets.add(t)
        graph[m] = targets
    return graph


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """One cycle per strongly connected group of modules that import each other (empty: none)."""
    found, state = [], {}

    def visit(m: str, trail: list[str]) -> None:
        state[m] = 1
        for t in sorted(graph.get(m, ())):
            if state.get(t) == 1:
                found.append(trail[trail.index(t):] + [t])
            elif t not in state:
                visit(t, trail + [t])
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m, [m])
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
    cycles = [c for c in _cycles(_import_graph(dict(_modules())))
              if f"cycle:{' -> '.join(c)}" not in LMI_PENDING]
    assert not cycles, "import cycles: " + "; ".join(" -> ".join(c) for c in cycles)


def test_the_import_rules_see_what_they_check(tmp_path):
    """The detectors themselves: a ``from . import x`` edge, a TYPE_CHECKING import and a cycle are found."""
    code = ("from typing import TYPE_CHECKING\nfrom . import fe\nif TYPE_CHECKING:\n"
            "    from ..model import RateMatrices\n")
    found = _imports("aerostate.structure.modes", ROOT / "structure" / "modes.py", text=code)
    assert "aerostate.structure.fe" in found and "aerostate.model" in found
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c", "a"]]
    assert _cycles({"a": {"b"}, "b": set()}) == []
    pending = _private_imports("aerostate.aero.x", ROOT / "aero" / "x.py", "from .y import _hidden, shown\n")
    assert pending == ["_hidden from aerostate.aero.y"]


@pytest.mark.parametrize("package", ["aerostate"] + [f"aerostate.{p}" for p in SUBPACKAGES])
def test_every_public_name_imports(package):
    """Every name of ``__all__`` is defined and is aerostate's own (not a leaked numpy or typing name; a module
    listed, like ``aerostate.schedule``, is an aerostate module)."""
    import types

    mod = importlib.import_module(package)
    names = getattr(mod, "__all__", None)
    assert names, f"{package} must declare __all__"
    assert len(set(names)) == len(names), f"{package}.__all__ has duplicates"
    missing = [n for n in names if not hasattr(mod, n)]
    assert not missing, f"{package}.__all__ names what it does not define: {missing}"
    for name in names:
        obj = getattr(mod, name)
        if isinstance(obj, types.ModuleType):
            assert obj.__name__.startswith("aerostate."), f"{package}.{name} is the module {obj.__name__}"
        elif isinstance(obj, type) or callable(obj) and hasattr(obj, "__module__"):
            assert (obj.__module__ or "").startswith("aerostate"), \
                f"{package}.{name} is {obj.__module__}.{name}, not aerostate's own"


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
MODULE_LINES = 500
FUNCTION_CODE_LINES = 80

#: Offenders under aerostate/lmi/ that wait for its split (issue 19): ``"rule:where"``. Every entry must still
#: be an offence (test_lmi_pending_entries_are_still_offences), so the list only shrinks.
LMI_PENDING: set[str] = set()   # emptied by the split of lmi/ (issue 19): every limit holds package-wide


@pytest.mark.parametrize("module, path", _modules(), ids=[m for m, _ in _modules()])
def test_modules_and_functions_stay_small(module, path):
    text = path.read_text()
    if f"size:{module}" not in LMI_PENDING:
        assert text.count("\n") <= MODULE_LINES, \
            f"{module}: {text.count(chr(10))} lines; split it along responsibilities"
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            doc = ast.get_docstring(node) or ""
            n = node.end_lineno - node.lineno + 1
            if node.body and isinstance(node.body[0], ast.Expr) and isinstance(node.body[0].value, ast.Constant):
                n -= node.body[0].end_lineno - node.body[0].lineno + 1
            assert n <= FUNCTION_CODE_LINES or "Long because" in doc, \
                f"{module}.{node.name}: {n} lines of code; split it or say why in its docstring ('Long because ...')"


def _private_imports(module: str, path: Path, text: str | None = None) -> list[str]:
    """``_``-prefixed names a module imports from another aerostate module (``"_name from module"``)."""
    tree = ast.parse(path.read_text() if text is None else text)
    package = module if path.name == "__init__.py" else module.rsplit(".", 1)[0]
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            target = _from_target(package, node)
            if target.startswith("aerostate") and target != module:
                out += [f"{a.name} from {target}" for a in node.names
                        if a.name.startswith("_") and not (a.name.startswith("__") and a.name.endswith("__"))]
    return out


@pytest.mark.parametrize("module, path", _modules(), ids=[m for m, _ in _modules()])
def test_no_private_name_is_imported_from_another_module(module, path):
    """A name another module needs is public (in an internal module if it is not API), not ``_``-prefixed."""
    if f"private:{module}" in LMI_PENDING:
        return
    found = _private_imports(module, path)
    assert not found, f"{module} imports private names: {found}; make them public names of their module"


#: A block of more than this many code lines may not stand twice in the package.
REPEAT_LINES = 10


def _code_lines(path: Path) -> list[tuple[int, str]]:
    """``(line number, normalised text)`` of the code lines of a file: no blank lines, comments, docstrings or
    lines of brackets alone; white space folded to single spaces between tokens."""
    text = path.read_text()
    docstrings = set()
    for node in ast.walk(ast.parse(text)):
        body = getattr(node, "body", None)
        if isinstance(body, list):
            for stmt in body:
                if isinstance(stmt, ast.Expr) and isinstance(stmt.value, ast.Constant) \
                        and isinstance(stmt.value.value, str):
                    docstrings.update(range(stmt.lineno, stmt.end_lineno + 1))
    skip = {tokenize.COMMENT, tokenize.NL, tokenize.NEWLINE, tokenize.INDENT, tokenize.DEDENT,
            tokenize.ENDMARKER, tokenize.ENCODING}
    lines: dict[int, list[str]] = defaultdict(list)
    for tok in tokenize.generate_tokens(io.StringIO(text).readline):
        if tok.type in skip or tok.start[0] in docstrings:
            continue
        lines[tok.start[0]].append(tok.string)
    return [(n, " ".join(toks)) for n, toks in sorted(lines.items())
            if any(ch.isalnum() for ch in "".join(toks))]


def _repeats(files: dict[str, Path], window: int = REPEAT_LINES + 1) -> list[tuple[str, int, str, int]]:
    """Pairs of places ``(module, line, module, line)`` where ``window`` consecutive code lines are identical
    (one row per pair of modules, at the first such window; overlapping windows of one file do not count)."""
    seen: dict[tuple[str, ...], tuple[str, int, int]] = {}
    pairs: dict[tuple[str, str], tuple[str, int, str, int]] = {}
    for module, path in files.items():
        code = _code_lines(path)
        for i in range(len(code) - window + 1):
            key = tuple(t for _, t in code[i:i + window])
            if key in seen:
                m0, line0, i0 = seen[key]
                if m0 != module or i - i0 >= window:
                    pairs.setdefault((m0, module), (m0, line0, module, code[i][0]))
            else:
                seen[key] = (module, code[i][0], i)
    return list(pairs.values())


def test_no_block_of_more_than_ten_lines_is_repeated():
    rows = [r for r in _repeats(dict(_modules())) if f"repeat:{r[0]}~{r[2]}" not in LMI_PENDING]
    assert not rows, f"blocks of more than {REPEAT_LINES} identical code lines stand twice (write them once): " + \
        "; ".join(f"{a}:{la} ~ {b}:{lb}" for a, la, b, lb in rows)


def test_the_repeat_detector_finds_a_repeat_and_ignores_comments(tmp_path):
    block = "".join(f"x{i} = f({i}, y)\n" for i in range(11))
    one = tmp_path / "one.py"
    two = tmp_path / "two.py"
    short = tmp_path / "short.py"
    one.write_text('"""Doc."""\n' + block)
    two.write_text("def g():\n    '''Other doc.'''\n" + "".join(f"    {line}  # note\n\n" for line in block.splitlines()))
    short.write_text("".join(block.splitlines(keepends=True)[:10]))
    assert _repeats({"one": one, "two": two}) == [("one", 2, "two", 3)]
    assert _repeats({"one": one, "short": short}) == []


def test_lmi_pending_entries_are_still_offences():
    """The allowlist only shrinks: an entry that no longer offends must be removed."""
    mods = dict(_modules())
    offences = {f"size:{m}" for m, p in mods.items() if p.read_text().count("\n") > MODULE_LINES}
    offences |= {f"private:{m}" for m, p in mods.items() if _private_imports(m, p)}
    offences |= {f"cycle:{' -> '.join(c)}" for c in _cycles(_import_graph(mods))}
    offences |= {f"repeat:{a}~{b}" for a, _, b, _ in _repeats(mods)}
    assert all(e.split(":", 1)[1].startswith("aerostate.lmi") for e in LMI_PENDING), "LMI_PENDING is for lmi only"
    stale = sorted(LMI_PENDING - offences)
    assert not stale, f"remove from LMI_PENDING (fixed): {stale}"
