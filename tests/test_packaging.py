"""The distribution's package list: every folder of Python code is installed, under the project's names."""

import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_every_package_folder_is_listed_in_pyproject():
    setuptools = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    folders = {name: Path(folder) for name, folder in setuptools["package-dir"].items()}
    found = set()
    for name, folder in folders.items():
        for init in (ROOT / folder).rglob("__init__.py"):
            relative = init.parent.relative_to(ROOT / folder).parts
            found.add(".".join((name, *relative)))
    assert found == set(setuptools["packages"])


def test_built_in_plugins_install_under_the_projects_own_names():
    import trackcore_devices
    import trackcore_generators

    assert Path(trackcore_generators.__file__).parent == ROOT / "generators"
    assert Path(trackcore_devices.__file__).parent == ROOT / "devices"
