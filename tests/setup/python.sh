# Sourced by tests/run. The tests' virtualenv (.venv): the pinned importers and tools of
# tests/requirements.txt and the project's Python package (harness/python, `secure_caev`).
# The package carries the FMU: it is packed once here into dist/SecureCaev.fmu (the FMU the
# Python tests load, CAEV_FMU in tests/run) and the package's build copies it (CAEV_FMU).
if [ ! -x .venv/bin/python ]; then
  echo "== setup: python3 -m venv .venv"
  python3 -m venv .venv
fi
echo "== setup: pip install -r tests/requirements.txt (into .venv)"
.venv/bin/python -m pip install -q --disable-pip-version-check -r tests/requirements.txt
echo "== setup: caev pack --out dist/SecureCaev.fmu"
cargo run --release -q -p caev-harness -- pack --out dist/SecureCaev.fmu
echo "== setup: pip install ./harness/python with that FMU (into .venv)"
CAEV_FMU="$PWD/dist/SecureCaev.fmu" .venv/bin/python -m pip install -q --disable-pip-version-check --no-deps \
  --force-reinstall ./harness/python
