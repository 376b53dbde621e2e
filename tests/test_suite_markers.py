"""The fast suite (`python -m pytest -m "not slow"`) reaches every test module: each tests/test_*.py
keeps at least one test not marked slow, unless it is listed in WHOLE_SLOW_MODULES (an inherently
slow end-to-end file). The full suite, with no -m, is the CI gate and runs the slow tests too.

The check reads the test files' source (it is instant, unlike a second collection): a test is slow
when its function or class is decorated with the slow mark, or its module's `pytestmark` holds it,
directly or through a module-level alias (`slow = pytest.mark.slow`). A parametrized test whose
cases are marked one by one (`pytest.param(..., marks=pytest.mark.slow)`) still counts as fast;
the slow test at the end asks pytest's own collection that the reading matches."""

from __future__ import annotations

import ast
import re
import subprocess
import sys
from pathlib import Path

import pytest

TESTS = Path(__file__).resolve().parent

# exactly the modules whose every test is slow (listing one that keeps a fast test is an error too)
WHOLE_SLOW_MODULES: frozenset[str] = frozenset()


def _is_slow_mark(node: ast.expr, aliases: set[str]) -> bool:
    """`pytest.mark.slow`, `pytest.mark.slow(...)`, or a module-level alias of it."""
    if isinstance(node, ast.Call):
        node = node.func
    if isinstance(node, ast.Name):
        return node.id in aliases
    return (isinstance(node, ast.Attribute) and node.attr == "slow"
            and isinstance(node.value, ast.Attribute) and node.value.attr == "mark"
            and isinstance(node.value.value, ast.Name) and node.value.value.id == "pytest")


def _holds_slow(node: ast.expr | None, aliases: set[str]) -> bool:
    """A `pytestmark` value: the mark itself, or a list/tuple holding it."""
    if node is None:
        return False
    if isinstance(node, (ast.List, ast.Tuple)):
        return any(_is_slow_mark(e, aliases) for e in node.elts)
    return _is_slow_mark(node, aliases)


def _pytestmark(body: list[ast.stmt], aliases: set[str]) -> bool:
    for stmt in body:
        if isinstance(stmt, ast.Assign) and any(
                isinstance(t, ast.Name) and t.id == "pytestmark" for t in stmt.targets):
            if _holds_slow(stmt.value, aliases):
                return True
        elif (isinstance(stmt, ast.AnnAssign) and isinstance(stmt.target, ast.Name)
              and stmt.target.id == "pytestmark" and _holds_slow(stmt.value, aliases)):
            return True
    return False


def fast_and_slow_tests(source: str) -> tuple[list[str], list[str]]:
    """(names of the tests not marked slow, names of those marked slow) in one test module's
    source, by pytest's default discovery: `test*` functions and `test*` methods of `Test*`
    classes."""
    tree = ast.parse(source)
    aliases = {t.id for s in tree.body if isinstance(s, ast.Assign)
               and _is_slow_mark(s.value, set()) for t in s.targets if isinstance(t, ast.Name)}
    module_slow = _pytestmark(tree.body, aliases)
    fast: list[str] = []
    slow: list[str] = []

    def add(name: str, decorators: list[ast.expr], inherited: bool) -> None:
        marked = inherited or any(_is_slow_mark(d, aliases) for d in decorators)
        (slow if marked else fast).append(name)

    functions = (ast.FunctionDef, ast.AsyncFunctionDef)
    for node in tree.body:
        if isinstance(node, functions) and node.name.startswith("test"):
            add(node.name, node.decorator_list, module_slow)
        elif isinstance(node, ast.ClassDef) and node.name.startswith("Test"):
            class_slow = (module_slow or _pytestmark(node.body, aliases)
                          or any(_is_slow_mark(d, aliases) for d in node.decorator_list))
            for item in node.body:
                if isinstance(item, functions) and item.name.startswith("test"):
                    add(f"{node.name}.{item.name}", item.decorator_list, class_slow)
    return fast, slow


def modules_out_of_the_fast_suite(sources: dict[str, str],
                                  whole_slow: frozenset[str]) -> list[str]:
    """What is wrong with these test modules (file name -> source) for the fast suite: a module
    with tests all slow that is not in whole_slow, or a module in whole_slow that is not."""
    problems = []
    for name, source in sorted(sources.items()):
        fast, slow = fast_and_slow_tests(source)
        if not fast and slow and name not in whole_slow:
            problems.append(f"{name}: every test is marked slow; keep one fast test or add it "
                            "to WHOLE_SLOW_MODULES")
        if name in whole_slow and fast:
            problems.append(f"{name}: listed as whole-slow but {fast[0]} is not marked slow")
    problems += [f"{name}: listed as whole-slow but there is no such test module"
                 for name in sorted(whole_slow - set(sources))]
    return problems


def _test_modules() -> dict[str, str]:
    return {p.name: p.read_text(encoding="utf-8") for p in sorted(TESTS.glob("test_*.py"))}


def test_every_test_module_keeps_a_fast_test_or_is_listed_whole_slow():
    assert modules_out_of_the_fast_suite(_test_modules(), WHOLE_SLOW_MODULES) == []


def test_the_fast_suite_check_trips():
    all_slow = ("import pytest\n\n"
                "@pytest.mark.slow\n"
                "@pytest.mark.parametrize('x', [1, 2])\n"
                "def test_a(x):\n    pass\n\n"
                "@pytest.mark.slow\n"
                "class TestB:\n    def test_b(self):\n        pass\n")
    module_slow = "import pytest\n\npytestmark = [pytest.mark.slow]\n\ndef test_a():\n    pass\n"
    alias_slow = ("import pytest\n\nslow = pytest.mark.slow\n\n"
                  "@slow\ndef test_a():\n    pass\n\ndef helper():\n    pass\n")
    one_fast = ("import pytest\n\n@pytest.mark.slow\ndef test_a():\n    pass\n\n"
                "@pytest.mark.parametrize('x', [pytest.param(1, marks=pytest.mark.slow), 2])\n"
                "def test_b(x):\n    pass\n")
    sources = {"test_all.py": all_slow, "test_module.py": module_slow,
               "test_alias.py": alias_slow, "test_one_fast.py": one_fast}
    problems = modules_out_of_the_fast_suite(sources, frozenset())
    assert [p.split(":")[0] for p in problems] == ["test_alias.py", "test_all.py",
                                                   "test_module.py"]
    assert fast_and_slow_tests(one_fast) == (["test_b"], ["test_a"])
    # listed whole-slow: fine; listed but keeps a fast test, or listed and absent: both errors
    whole = frozenset({"test_all.py", "test_module.py", "test_alias.py"})
    assert modules_out_of_the_fast_suite(sources, whole) == []
    problems = modules_out_of_the_fast_suite(sources, whole | {"test_one_fast.py", "test_gone.py"})
    assert problems == ["test_one_fast.py: listed as whole-slow but test_b is not marked slow",
                        "test_gone.py: listed as whole-slow but there is no such test module"]


@pytest.mark.slow  # a second collection of the whole suite in a fresh process
def test_the_source_reading_agrees_with_pytest_collection():
    """The modules pytest itself selects under -m "not slow" are the ones the reading above
    calls fast (with -m slow: those with a slow test), so the check cannot drift from pytest."""
    def selected(expr: str) -> set[str]:
        res = subprocess.run(
            [sys.executable, "-m", "pytest", "--co", "-qq", "-o", "addopts=", "--strict-markers",
             "-p", "no:cacheprovider", "-m", expr, str(TESTS)],
            capture_output=True, text=True, cwd=TESTS.parent, timeout=600)
        assert res.returncode in (0, 5), res.stdout[-2000:] + res.stderr[-2000:]
        return {Path(m).name for m in re.findall(r"^(\S+\.py): \d+$", res.stdout, re.M)}

    read = {name: fast_and_slow_tests(source) for name, source in _test_modules().items()}
    assert selected("not slow") == {name for name, (fast, _) in read.items() if fast}
    assert selected("slow") >= {name for name, (_, slow) in read.items() if slow}
