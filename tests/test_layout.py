"""The house rules of the source tree (docs/design.md, "Layout"): no import cycle inside the
package, no source file over 500 lines and no function over 80 lines outside the tests."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "python" / "steingrasp"
#: Source folders held to the limits (tests and generated assets are not).
SOURCES = ("python", "rust", "benches", "scripts", "studies")
MAX_FILE_LINES = 500
MAX_FUNCTION_LINES = 80


def _sources(suffix: str) -> list[Path]:
    return sorted(p for d in SOURCES for p in (ROOT / d).rglob(f"*{suffix}") if p.is_file())


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(path: Path) -> set[str]:
    """The ``steingrasp`` modules that ``path`` imports, at module level or inside functions."""
    name = _module_name(path)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names if a.name.startswith("steingrasp")}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            if not mod.startswith("steingrasp"):
                continue
            found.add(mod)
            # `from . import x` names a submodule when x is one.
            found |= {f"{mod}.{a.name}" for a in node.names}
    return found


def _import_graph() -> dict[str, set[str]]:
    files = {_module_name(p): p for p in PACKAGE.rglob("*.py")}
    graph = {}
    for name, path in files.items():
        deps = {d for d in _imports(path) if d in files and d != name}
        # Importing a.b.c runs a and a.b first; a package's own __init__ is not a dependency of
        # its children here (every Python package imports its parent; that is not a cycle).
        graph[name] = {d for d in deps if not name.startswith(d + ".")}
    return graph


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One import cycle of ``graph``, or None."""
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(n: str) -> list[str] | None:
        state[n] = 1
        stack.append(n)
        for d in sorted(graph[n]):
            if state.get(d) == 1:
                return stack[stack.index(d) :] + [d]
            if d not in state and (found := visit(d)):
                return found
        stack.pop()
        state[n] = 2
        return None

    for n in sorted(graph):
        if n not in state and (found := visit(n)):
            return found
    return None


def test_the_cycle_finder_finds_a_cycle():
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert _cycle({"a": {"b"}, "b": set()}) is None


def test_no_import_cycle_in_the_package():
    graph = _import_graph()
    assert "steingrasp.planning" in graph and graph["steingrasp.planning"]
    assert _cycle(graph) is None, " -> ".join(_cycle(graph))


def test_no_source_file_over_the_limit():
    long = {
        str(p.relative_to(ROOT)): n
        for p in _sources(".py") + _sources(".rs")
        if (n := len(p.read_text().splitlines())) > MAX_FILE_LINES
    }
    assert not long, f"files over {MAX_FILE_LINES} lines: {long}"


def _python_functions(path: Path):
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            yield node.name, node.end_lineno - node.lineno + 1


_RUST_FN = re.compile(r"^(\s*)(?:pub(?:\([\w:]+\))?\s+)?(?:const\s+|unsafe\s+)*fn\s+(\w+)")


def _rust_functions(path: Path):
    """Each ``fn`` with its length: from its line to the closing brace at its indentation
    (rustfmt's layout)."""
    lines = path.read_text().splitlines()
    for i, line in enumerate(lines):
        m = _RUST_FN.match(line)
        if not m or line.rstrip().endswith(";"):
            continue
        close = m.group(1) + "}"
        end = next((j for j in range(i, len(lines)) if lines[j].rstrip() == close), i)
        if line.rstrip().endswith("}"):  # a one-line fn
            end = i
        yield m.group(2), end - i + 1


@pytest.mark.parametrize("suffix", [".py", ".rs"])
def test_no_function_over_the_limit(suffix):
    functions = _python_functions if suffix == ".py" else _rust_functions
    long = {
        f"{p.relative_to(ROOT)}::{name}": n
        for p in _sources(suffix)
        for name, n in functions(p)
        if n > MAX_FUNCTION_LINES
    }
    assert not long, f"functions over {MAX_FUNCTION_LINES} lines: {long}"


def test_the_rust_function_reader_measures_a_function():
    import tempfile

    src = "fn short() {}\n\npub(crate) fn long(x: f64) -> f64 {\n    let y = x;\n    y\n}\n"
    with tempfile.NamedTemporaryFile("w", suffix=".rs", delete=False) as f:
        f.write(src)
    assert dict(_rust_functions(Path(f.name))) == {"short": 1, "long": 4}


def test_every_referenced_doc_exists():
    """Each ``docs/NAME.md`` that the code or the documentation names is in the repository."""
    pattern = re.compile(r"docs/([\w.-]+\.md)")
    texts = _sources(".py") + _sources(".rs") + [ROOT / "README.md", *(ROOT / "docs").glob("*.md")]
    named = {m for p in texts for m in pattern.findall(p.read_text())}
    assert "design.md" in named
    missing = sorted(n for n in named if not (ROOT / "docs" / n).is_file())
    assert not missing, f"named but missing: {missing}"
