"""Build script of the `secure_caev` wheel (metadata in pyproject.toml): the Python modules plus
``secure_caev/_data/`` with the FMU for this platform, the scenario files and the golden cases
(``secure_caev.files.CONTENTS``), so that the installed package works from any directory.
build_data.py says where the FMU comes from: ``$CAEV_FMU`` if set, else ``caev pack`` in the
workspace this folder sits in (cargo's incremental build), else the ``_data/`` of an sdist.

The wheel is tagged ``py3-none-<platform>``: pure Python, but the FMU's binary is this
platform's. A native extension (setuptools-rust's ``RustExtension``) slots into ``setup()``
below beside these commands.
"""

import sys
from pathlib import Path

from setuptools import setup
from setuptools.command.bdist_wheel import bdist_wheel
from setuptools.command.build_py import build_py
from setuptools.command.sdist import sdist

sys.path.insert(0, str(Path(__file__).resolve().parent))
from build_data import stage  # noqa: E402


class BuildPyWithData(build_py):
    def run(self):
        super().run()
        # An editable install imports from the checkout, whose files secure_caev.paths() finds.
        if not getattr(self, "editable_mode", False):
            stage(Path(self.build_lib) / "secure_caev" / "_data")


class SdistWithData(sdist):
    def make_release_tree(self, base_dir, files):
        super().make_release_tree(base_dir, files)
        stage(Path(base_dir) / "secure_caev" / "_data")


class PlatformWheel(bdist_wheel):
    def finalize_options(self):
        super().finalize_options()
        self.root_is_pure = False

    def get_tag(self):
        return ("py3", "none", super().get_tag()[2])


if __name__ == "__main__":  # setuptools' build backend runs this file as __main__
    setup(cmdclass={"build_py": BuildPyWithData, "sdist": SdistWithData, "bdist_wheel": PlatformWheel})
