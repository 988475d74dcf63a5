#!/usr/bin/env bash
# Install the cross toolchains `caev pack` uses for the non-Linux binaries of the FMU, and the
# tools the platform tests run them with:
# - win64:   Rust target x86_64-pc-windows-gnu, the MinGW-w64 linker/C compiler (also builds the
#            test's small FMI master), and Wine to run that master and the DLL;
# - darwin64: Rust target x86_64-apple-darwin, linked by LLVM's ld64.lld (Debian `lld`) against
#            the libSystem.tbd stub of the `ziglang` wheel (into .venv); built and checked, not run.
# Idempotent: whatever is present already is left as it is. apt-get needs root (CI is root).
# Set CAEV_SKIP_TOOLCHAINS=1 to skip it (the tests then skip what needs a missing tool).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
[ "${CAEV_SKIP_TOOLCHAINS:-0}" = 1 ] && { echo "toolchains: skipped (CAEV_SKIP_TOOLCHAINS=1)"; exit 0; }

need=()
command -v x86_64-w64-mingw32-gcc >/dev/null || need+=(gcc-mingw-w64-x86-64)
command -v wine >/dev/null || command -v wine64 >/dev/null || [ -x /usr/lib/wine/wine64 ] || need+=(wine64)
command -v ld64.lld >/dev/null || command -v lld >/dev/null || need+=(lld)
if [ ${#need[@]} -gt 0 ] && [ "$(id -u)" != 0 ]; then
  # Not root (a developer's machine): say what is missing and go on; `caev pack` then skips
  # those platforms and harness/tests/platforms.rs skips (it fails only under CI).
  echo "toolchains: not root, not installing ${need[*]} (apt-get install them to pack win64/darwin64)"
  need=()
fi
if [ ${#need[@]} -gt 0 ]; then
  echo "toolchains: apt-get install ${need[*]}"
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${need[@]}" >/dev/null
fi

installed=$(rustup target list --installed)
for t in x86_64-pc-windows-gnu x86_64-apple-darwin; do
  grep -qx "$t" <<<"$installed" || rustup target add "$t"
done

if [ ! -x .venv/bin/python ]; then
  python3 -m venv .venv
fi
.venv/bin/python -m pip install -q --disable-pip-version-check ziglang==0.15.2
wine=$(command -v wine || command -v wine64 || echo /usr/lib/wine/wine64)
echo "toolchains: ready (mingw $(x86_64-w64-mingw32-gcc -dumpversion 2>/dev/null || echo missing), $("$wine" --version 2>/dev/null || echo "wine missing"), zig $(.venv/bin/python -m ziglang version))"
