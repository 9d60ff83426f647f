"""Build hook of the lqdg-tools package (pyproject.toml holds the metadata).

build_py also runs `lcm-gen -p` on the repository's lcm/*.lcm (the command of the CMake target
lqdg_lcm_python) and puts the generated package lqdg_lcm into the build, so the installed
package carries the message types of this checkout. lcm-gen is Debian's liblcm-bin
(tools/quickstart installs it). $LQDG_LCM_DIR names another directory of .lcm files (for a
build outside the repository); $LQDG_REPO, the checkout the package comes from, is written
into lqdg_log/_installed_from.py (where `lqdg-log record` looks for the C++ recorder).
"""
import os
import pathlib
import shutil
import subprocess
import sys

from setuptools import setup
from setuptools.command.build_py import build_py

HERE = pathlib.Path(__file__).resolve().parent


class build_py_with_lcm_types(build_py):
    def run(self):
        super().run()
        lcm_dir = pathlib.Path(os.environ.get("LQDG_LCM_DIR", HERE.parent.parent / "lcm"))
        files = sorted(str(p) for p in lcm_dir.glob("*.lcm"))
        if not files:
            sys.exit(f"lqdg-tools: no .lcm files in {lcm_dir} (set LQDG_LCM_DIR to the "
                     "repository's lcm/ directory)")
        gen = shutil.which("lcm-gen")
        if gen is None:
            sys.exit("lqdg-tools: lcm-gen not found: it generates the LCM Python types. "
                     "Install the Debian package liblcm-bin (tools/quickstart does).")
        out = pathlib.Path(self.build_lib)
        shutil.rmtree(out / "lqdg_lcm", ignore_errors=True)
        out.mkdir(parents=True, exist_ok=True)
        subprocess.run([gen, "-p", "--ppath", str(out), *files], check=True)
        # The checkout this package was installed from ($LQDG_REPO, set by venv.sh): where
        # `lqdg-log record` finds the C++ recorder (<repo>/build/*/bin/lqdg-log-record).
        repo = os.environ.get("LQDG_REPO")
        (out / "lqdg_log").mkdir(exist_ok=True)
        (out / "lqdg_log" / "_installed_from.py").write_text(
            "# Written by setup.py when the package was built.\n"
            f"REPO = {repo!r}\n", encoding="utf-8")


setup(cmdclass={"build_py": build_py_with_lcm_types})
