"""The house kept honest: docstrings match signatures, ``__all__`` matches the imports, nothing
exported is unused; and the checks themselves catch a deliberately broken package."""

from __future__ import annotations

import sys
import textwrap
from pathlib import Path

import pytest
from house_checks import all_problems, docstring_problems, module_files

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("stewart_pin", "controllers")


def _users() -> list[Path]:
    """Files outside the packages that use them: tests, benchmarks, examples, notebooks, docs."""
    files = []
    for folder in ("tests", "benchmarks", "examples"):
        files += [p for p in sorted((ROOT / folder).rglob("*.py")) if "house" not in p.parts]
    return files


def _mentions() -> list[Path]:
    files = [ROOT / "README.md", *sorted((ROOT / "notebooks").glob("*.ipynb"))]
    files += sorted((ROOT / "docs").rglob("*.md")) if (ROOT / "docs").is_dir() else []
    return [p for p in files if p.is_file()]


def test_every_documented_argument_is_in_the_signature_and_every_argument_is_documented():
    modules = [m for m in module_files(ROOT, PACKAGES) if not m.endswith("__main__")]
    assert docstring_problems(modules) == []


def test_every_all_names_its_module_and_lists_what_others_import_and_nothing_unused():
    problems = all_problems(ROOT, PACKAGES, _users())
    texts = "\n".join(p.read_text(encoding="utf-8") for p in _mentions())
    # a name mentioned by the README, a notebook or a doc page is used (by people)
    problems = [p for p in problems if not (
        "nothing else imports" in p and p.split("'")[1] in texts
    )]  # fmt: skip
    assert problems == []


@pytest.fixture
def broken_package(tmp_path):
    package = tmp_path / "broken_house"
    package.mkdir()
    (package / "__init__.py").write_text("from .core import add\n\n__all__ = ['add']\n")
    (package / "core.py").write_text(
        textwrap.dedent('''
        __all__ = ["add", "ghost"]


        def add(a, b):
            """Add.

            Args:
                a: one number.
                c: a third number the function does not take.
            """
            return a + b


        def helper(x):
            return x
        ''')
    )
    (package / "user.py").write_text("from .core import helper\n")
    (package / "unused.py").write_text("__all__ = ['lonely']\n\n\ndef lonely():\n    pass\n")
    sys.path.insert(0, str(tmp_path))
    yield tmp_path
    sys.path.remove(str(tmp_path))
    for name in [m for m in sys.modules if m.startswith("broken_house")]:
        del sys.modules[name]


def test_the_checks_catch_a_broken_package(broken_package):
    doc = docstring_problems(["broken_house.core"])
    assert any("documents ['c']" in p for p in doc), doc
    assert any("does not document ['b']" in p for p in doc), doc
    problems = all_problems(broken_package, ["broken_house"])
    assert any("lists 'ghost'" in p for p in problems), problems
    assert any("imports 'helper'" in p for p in problems), problems
    assert any("exports 'lonely'" in p for p in problems), problems
