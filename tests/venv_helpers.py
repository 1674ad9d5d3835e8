"""Fresh virtual environments for the tests that install packages, and pip run into them.

A venv made with ``system_site_packages`` sees the *base* interpreter's site-packages, not those of
the venv the suite may itself run in, where trackcore, wheel and the other dependencies are. So a
fresh venv here gets a ``.pth`` file that adds the running interpreter's site directories (their
own ``.pth`` files included, such as an editable install's) after its own: the heavy dependencies
are not installed again, and whatever is installed into the fresh venv comes first on its path.
"""

import os
import site
import subprocess
import sys
import sysconfig
import venv
from pathlib import Path

QUIET_PIP = {"PIP_DISABLE_PIP_VERSION_CHECK": "1", "PIP_NO_INPUT": "1"}


def fresh_venv(root):
    """A new venv at ``root`` that also sees the running interpreter's packages; its python."""
    venv.create(root, with_pip=False)
    paths = {"base": str(root), "platbase": str(root)}
    own = Path(sysconfig.get_path("purelib", vars=paths))
    outer = [*site.getsitepackages(), *([site.getusersitepackages()] if site.ENABLE_USER_SITE else [])]
    (own / "_running_environment.pth").write_text(
        "".join(f"import site; site.addsitedir({path!r})\n" for path in outer if Path(path).is_dir()))
    return Path(root) / "bin" / "python"


def pip_install(python, *targets, cwd=None):
    """Install ``targets`` into the venv of ``python``, offline and without their dependencies."""
    command = [sys.executable, "-m", "pip", "--python", str(python), "install", "--quiet", "--no-deps",
               "--no-build-isolation", "--no-index", "--ignore-installed", *map(str, targets)]
    done = subprocess.run(command, cwd=cwd, env={**os.environ, **QUIET_PIP}, capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0, done.stderr

