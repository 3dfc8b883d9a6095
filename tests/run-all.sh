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
if [ ${#need_apt[@]} -gt 0 ]; then
  echo "installing Debian packages: ${need_apt[*]}"
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${need_apt[@]}"
fi

# One build of everything (binaries, tests, benches compile-checked) in the release profile.
cargo build --release --workspace --bins
cargo test --release --workspace --no-run

log=$(mktemp)
trap 'rm -f "$log"' EXIT
cargo test --release --workspace 2>&1 | tee "$log"

read -r passed failed < <(awk '/^test result:/ {
  for (i = 1; i <= NF; i++) { if ($(i+1) ~ /^passed/) p += $i; if ($(i+1) ~ /^failed/) f += $i }
} END { print p + 0, f + 0 }' "$log")
echo
echo "rust: ${passed} passed, ${failed} failed"
