#!/usr/bin/env bash
# The project's full test run: installs what it needs, builds once (release profile), runs every
# Rust test, and prints one total line. Usage: bash tests/run-all.sh
set -euo pipefail
cd "$(dirname "$0")/.."

need_apt=()
command -v pkg-config >/dev/null 2>&1 || need_apt+=(pkg-config)
pkg-config --exists fontconfig 2>/dev/null || need_apt+=(libfontconfig1-dev)
pkg-config --exists freetype2 2>/dev/null || need_apt+=(libfreetype-dev)
fc-list 2>/dev/null | grep -qi . || need_apt+=(fonts-dejavu-core)
python3 -c 'import venv, ensurepip' 2>/dev/null || need_apt+=(python3-venv)
command -v nm >/dev/null 2>&1 || need_apt+=(binutils)
if [ ${#need_apt[@]} -gt 0 ]; then
  echo "installing Debian packages: ${need_apt[*]}"
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${need_apt[@]}"
fi

# One build of everything (binaries, tests, benches compile-checked) in the release profile.
cargo build --release --workspace
cargo test --release --workspace --no-run
cargo run --release -p fmi-wrapper --bin fmu-package

log=$(mktemp)
trap 'rm -f "$log"' EXIT
cargo test --release --workspace 2>&1 | tee "$log"

read -r passed failed < <(awk '/^test result:/ {
  for (i = 1; i <= NF; i++) { if ($(i+1) ~ /^passed/) p += $i; if ($(i+1) ~ /^failed/) f += $i }
} END { print p + 0, f + 0 }' "$log")

# FMU tests with fmpy (uses the FMUs and plant-service built above).
[ -x .venv/bin/python ] || python3 -m venv .venv
.venv/bin/pip install -q --disable-pip-version-check -r requirements-test.txt
pylog=$(mktemp)
trap 'rm -f "$log" "$pylog"' EXIT
.venv/bin/python -m pytest -q tests/fmu 2>&1 | tee "$pylog"
py_passed=$(grep -Eo '[0-9]+ passed' "$pylog" | tail -1 | grep -Eo '[0-9]+' || echo 0)
py_failed=$(grep -Eo '[0-9]+ failed' "$pylog" | tail -1 | grep -Eo '[0-9]+' || echo 0)

echo
echo "rust: ${passed} passed, ${failed} failed; python: ${py_passed} passed, ${py_failed} failed"
echo "total: $((passed + py_passed)) passed, $((failed + py_failed)) failed"
