"""The public API: importable from ``trackcore`` itself, imported lazily, documented in docs/api.md without drift."""

import ast
import importlib
import importlib.util
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

import trackcore
from conftest import require

ROOT = Path(__file__).resolve().parents[1]
HEAVY = ("numpy", "scipy", "matplotlib", "zmq", "pluggy", "msgpack", "aiohttp", "serial", "hid")


def test_every_public_name_is_the_object_of_the_module_that_defines_it():
    for module, names in trackcore._DEFINED_IN.items():
        for name in names:
            assert getattr(trackcore, name) is getattr(importlib.import_module(module), name), name
    for name in trackcore._MODULES:
        assert getattr(trackcore, name) is importlib.import_module(f"trackcore.{name}")
    assert sorted(trackcore.__all__) == sorted({*trackcore._SOURCE, *trackcore._MODULES})
    assert set(trackcore.__all__) <= set(dir(trackcore))
    with pytest.raises(AttributeError, match="has no attribute 'Sequense'"):
        trackcore.Sequense  # noqa: B018


def test_static_checkers_see_the_names_the_lazy_imports_give():
    tree = ast.parse(Path(trackcore.__file__).read_text())
    (block,) = [node for node in tree.body if isinstance(node, ast.If) and getattr(node.test, "id", "") == "TYPE_CHECKING"]
    seen = {alias.name: node.module for node in block.body for alias in node.names}
    assert seen == {**trackcore._SOURCE, **{name: "trackcore" for name in trackcore._MODULES}}


def test_import_trackcore_costs_no_dependency_until_a_name_is_used():
    code = ("import sys, trackcore; before = set(sys.modules); trackcore.Sequence; "
            "print(sorted(m for m in before if m.split('.')[0] in {heavy} or m.startswith('trackcore.'))); "
            "print('numpy' in sys.modules)").format(heavy=set(HEAVY))
    shown = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert shown.splitlines() == ["[]", "True"]


def test_the_example_in_the_package_docstring_runs_as_a_script(tmp_path, bvh_dir):
    shutil.copy(bvh_dir / "walk01_zxy.bvh", tmp_path / "walk.bvh")
    example = textwrap.dedent("\n".join(line for line in trackcore.__doc__.splitlines() if line.startswith("    ")))
    done = subprocess.run([sys.executable, "-c", example], cwd=tmp_path, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    before, after = trackcore.read(tmp_path / "walk.bvh"), trackcore.read(tmp_path / "walk.trk")
    assert after.hierarchy.dofs == before.hierarchy.dofs
    keys = lambda motion: sum(c.index.size for c in motion.sequence.channels.values())  # noqa: E731
    assert keys(after) < keys(before)


def test_docs_api_md_is_what_pdoc_writes_from_the_docstrings():
    require(importlib.util.find_spec("pdoc") is not None, "pdoc (in the test extra) writes docs/api.md")
    sys.path.insert(0, str(ROOT / "docs" / "pdoc"))
    try:
        from make_api import TARGET, render
    finally:
        sys.path.remove(str(ROOT / "docs" / "pdoc"))
    written = render()
    assert all(f"## {name}\n" in written for name in trackcore.__all__)
    assert TARGET.read_text(encoding="utf-8") == written, (
        "docs/api.md differs from the docstrings: run `python docs/pdoc/make_api.py` and commit docs/api.md")
