# Sourced by tests/run. The tests' virtualenv (.venv): the pinned importers and tools of
# tests/requirements.txt and the project's Python package (harness/python, `secure_caev`).
if [ ! -x .venv/bin/python ]; then
  echo "== setup: python3 -m venv .venv"
  python3 -m venv .venv
fi
echo "== setup: pip install -r tests/requirements.txt ./harness/python (into .venv)"
.venv/bin/python -m pip install -q --disable-pip-version-check -r tests/requirements.txt
.venv/bin/python -m pip install -q --disable-pip-version-check --no-deps --force-reinstall ./harness/python
