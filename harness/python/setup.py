"""Build script of the `secure_caev` wheel (metadata in pyproject.toml): the Python modules plus
``secure_caev/_data/`` with the FMU for this platform, the scenario files and the golden cases
(``secure_caev.files.CONTENTS``), so that the installed package works from any directory.
build_data.py says where the FMU comes from: ``$CAEV_FMU`` if set, else ``caev pack`` in the
workspace this folder sits in (cargo's incremental build), else the ``_data/`` of an sdist.

The native extension ``secure_caev._native`` (the batched environment's plants and the
trainer's episode drawing, the crate ``native/``, a member of the project's Cargo workspace) is
built by setuptools-rust with cargo's release profile into the workspace's ``target/`` (so a
rebuild in a checkout is incremental). setuptools-rust rather than maturin: the build already
is setuptools' (the FMU and data staging below), and setuptools-rust slots an extension into
it. The wheel is then tagged for this Python and platform (``cp311-cp311-linux_x86_64``).
"""

import sys
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py
from setuptools_rust import Binding, RustExtension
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


NATIVE = RustExtension("secure_caev._native", path="native/Cargo.toml", binding=Binding.PyO3,
                       features=["python"], debug=False)


if __name__ == "__main__":  # setuptools' build backend runs this file as __main__
    setup(cmdclass={"build_py": BuildPyWithData, "sdist": SdistWithData}, rust_extensions=[NATIVE], zip_safe=False)
