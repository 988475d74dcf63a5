# Sourced by tests/run. The tests' virtualenv (.venv): the pinned importers and tools of
# tests/requirements.txt and the project's Python package (harness/python, `secure_caev`).
# The package's build packs the FMU it carries (`caev pack --platforms linux64`, harness/python/
# build_data.py) as a user's `pip install ./harness/python` does; the Python tests load that FMU
# (CAEV_FMU in tests/run). It also builds the package's native extension (secure_caev._native,
# harness/python/native, by setuptools-rust: cargo in the workspace's target/, incremental).
if [ ! -x .venv/bin/python ]; then
  echo "== setup: python3 -m venv .venv"
  python3 -m venv .venv
fi
echo "== setup: pip install -r tests/requirements.txt (into .venv)"
.venv/bin/python -m pip install -q --disable-pip-version-check -r tests/requirements.txt
echo "== setup: pip install ./harness/python (into .venv; its build runs caev pack and builds the extension)"
env -u CAEV_FMU .venv/bin/python -m pip install -q --disable-pip-version-check --no-deps --force-reinstall \
  ./harness/python
