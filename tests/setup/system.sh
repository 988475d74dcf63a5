# Sourced by tests/run. System packages the tests need, installed through apt when this runs
# as root and they are missing (on another system, or without root, say what is missing):
#   libclang-dev  bindgen in the `fmi` crate (harness feature fmi-crate, the third-party Rust
#                 importer test); the `caev` command itself needs no libclang
#   libtbb12      the Ecos importer (ecospy)
#   zip, unzip    inspecting and repacking FMUs in the tests
#   python3-venv  the tests' virtualenv (ensurepip)
need=()
for p in libclang-dev libtbb12 zip unzip python3-venv; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || need+=("$p")
done
if [ ${#need[@]} -gt 0 ]; then
  if command -v apt-get >/dev/null 2>&1 && [ "$(id -u)" -eq 0 ]; then
    echo "== setup: apt-get install ${need[*]}"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq --no-install-recommends "${need[@]}" >/dev/null
  else
    echo "== setup: missing system packages: ${need[*]} (install them, e.g. sudo apt-get install ${need[*]})" >&2
    exit 1
  fi
fi
unset need p
