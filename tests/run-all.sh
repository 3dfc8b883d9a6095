#!/usr/bin/env bash
# The project's full test run: checks formatting, installs what it needs, compiles the workspace
# ONCE (one cargo invocation: every target of every package, release profile), lints it, packs
# the FMUs, runs every Rust test executable, the doc-tests and the FMU tests, builds and installs
# the Python package's wheel (maturin) and runs its tests, and prints the totals. Exits non-zero if anything fails. Usage: bash tests/run-all.sh
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)

cargo fmt --version >/dev/null 2>&1 || { echo "run-all: cargo fmt is missing (rustup component add rustfmt)" >&2; exit 1; }
cargo clippy --version >/dev/null 2>&1 || { echo "run-all: cargo clippy is missing (rustup component add clippy)" >&2; exit 1; }

echo "== cargo fmt --all --check"
cargo fmt --all --check || { echo "run-all: code is not formatted (run cargo fmt --all)" >&2; exit 1; }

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

work=$(mktemp -d)
trap '[ -z "${pip_pid:-}" ] || kill "$pip_pid" 2>/dev/null; rm -rf "$work"' EXIT

# The Python test environment installs (from pip's cache, mostly unpacking) while cargo builds;
# its log is shown only if it fails, and it is awaited before the first Python step.
[ -x .venv/bin/python ] || python3 -m venv .venv
.venv/bin/pip install -q --disable-pip-version-check -r requirements-test.txt >"$work/pip.log" 2>&1 &
pip_pid=$!

# The one build: libraries (with the FMU cdylib), binaries, unit and integration test
# executables, and the criterion benches (compile-checked here, never run). Everything below
# runs what this produced: no other cargo build/test/run (the doc-tests must find the libraries
# fresh, and maturin builds only the Python extension module). The build is also the lint:
# clippy-driver stands in for rustc on the workspace's own crates (what `cargo clippy` does
# under `cargo check`), so clippy's lints with -D warnings run while the code is compiled for
# real instead of in a second pass that checks every dependency again (~1 min on 2 cores).
# Both variables stay set for the doc-tests and maturin: they are part of cargo's fingerprint.
clippy_driver=$(dirname "$(rustup which rustc 2>/dev/null || command -v rustc)")/clippy-driver
[ -x "$clippy_driver" ] || clippy_driver=$(command -v clippy-driver || true)
[ -x "$clippy_driver" ] || { echo "run-all: clippy-driver is missing (rustup component add clippy)" >&2; exit 1; }
export RUSTC_WORKSPACE_WRAPPER="$clippy_driver"
export CLIPPY_ARGS="-D__CLIPPY_HACKERY__warnings__CLIPPY_HACKERY__"
echo "== cargo build --release --workspace --all-targets (linted by clippy -D warnings)"
cargo build --release --workspace --all-targets --message-format=json-render-diagnostics >"$work/build.json" ||
  { echo "run-all: the build or clippy failed (the errors are above)" >&2; exit 1; }

# The README's first command must have built every crate this build shares with it with the
# same features (workspace-features/Cargo.toml), so that this command after it rebuilds only
# what it must.
echo "== python3 tests/feature-sets.py"
python3 tests/feature-sets.py || { echo "run-all: tests/feature-sets.py failed (above)" >&2; exit 1; }

# The README's first command builds the processes without the two-host transport (the
# workspace build above has it, through the tests crate): lint that feature set too.
# Only libraries and binaries: the zenoh feature changes no test, bench or example of these
# crates (they were linted above against the same code), and their dev-dependencies stay
# unchecked here.
echo "== cargo clippy --release -p shared-io -p controller-service -p plant-service --lib --bins -- -D warnings"
cargo clippy --release -p shared-io -p controller-service -p plant-service --lib --bins -- -D warnings ||
  { echo "run-all: clippy found problems in the build without zenoh" >&2; exit 1; }

# From cargo's JSON: the test executables (unit tests of libs and bins, integration tests; not
# benches) in cargo test's order, with their package, and the workspace binaries.
cargo metadata --format-version 1 --no-deps >"$work/metadata.json"
python3 - "$work/build.json" "$work/metadata.json" >"$work/plan.tsv" <<'PY'
import json, os, sys
build, metadata = sys.argv[1], sys.argv[2]
packages = {p["manifest_path"]: p for p in json.load(open(metadata))["packages"]}
tests, bins, examples = {}, {}, {}
for line in open(build):
    m = json.loads(line)
    if m.get("reason") != "compiler-artifact" or not m.get("executable"):
        continue
    kinds, exe = m["target"]["kind"], m["executable"]
    if "bench" in kinds:
        continue
    pkg = packages[m["manifest_path"]]
    if m["profile"]["test"]:
        order = 0 if "lib" in kinds or "cdylib" in kinds or "rlib" in kinds else 1 if "bin" in kinds else 2
        label = ("unittests " if order < 2 else "") + os.path.relpath(m["target"]["src_path"], os.path.dirname(pkg["manifest_path"]))
        tests[exe] = (pkg["name"], order, m["target"]["name"], pkg["version"], pkg["manifest_path"], label)
    elif "bin" in kinds:
        bins[m["target"]["name"]] = exe
    elif "example" in kinds:
        examples[m["target"]["name"]] = (exe, pkg["manifest_path"])
for exe, (name, order, target, version, manifest, label) in sorted(tests.items(), key=lambda t: t[1][:3]):
    print("\t".join(["test", exe, name, version, manifest, label]))
for name, exe in sorted(bins.items()):
    print("\t".join(["bin", name, exe]))
for name, (exe, manifest) in sorted(examples.items()):
    print("\t".join(["example", name, exe, manifest]))
PY

fmu_package=$(awk -F'\t' '$1 == "bin" && $2 == "fmu-package" { print $3 }' "$work/plan.tsv")
[ -n "$fmu_package" ] || { echo "run-all: the build produced no fmu-package" >&2; exit 1; }
for b in plant-service controller-service ipc-test-peer; do
  grep -q "^bin	$b	" "$work/plan.tsv" || { echo "run-all: the build produced no $b" >&2; exit 1; }
done

echo "== $fmu_package"
"$fmu_package"

# Each test executable runs as `cargo test` would run it: no arguments (so the tests' own
# settings hold: ignored tests skipped, serial ones serialised by their own locks), working
# directory = its package's folder, CARGO_MANIFEST_DIR / CARGO_PKG_* set, the target's deps on
# LD_LIBRARY_PATH. CARGO is deliberately not set, so that nothing can fall back to building.
passed=0 failed=0
# tally LOG STATUS WHAT: adds LOG's "test result:" counts; a non-zero STATUS with no failed test
# (a crash, a panic outside a test) counts as one failure.
tally() {
  local p f
  read -r p f < <(awk '/^test result:/ {
    for (i = 1; i <= NF; i++) { if ($(i+1) ~ /^passed/) p += $i; if ($(i+1) ~ /^failed/) f += $i }
  } END { print p + 0, f + 0 }' "$1")
  if [ "$2" -ne 0 ] && [ "$f" -eq 0 ]; then
    echo "run-all: $3 exited with status $2 without a failed test: counted as 1 failed" >&2
    f=1
  fi
  passed=$((passed + p)) failed=$((failed + f))
}
while IFS=$'\t' read -r kind exe pkg version manifest label; do
  [ "$kind" = test ] || continue
  dir=$(dirname "$manifest")
  echo
  echo "     Running $label (${exe#"$root"/})"
  set +e
  (cd "$dir" && exec env CARGO_MANIFEST_DIR="$dir" CARGO_MANIFEST_PATH="$manifest" \
    CARGO_PKG_NAME="$pkg" CARGO_PKG_VERSION="$version" \
    LD_LIBRARY_PATH="$(dirname "$exe"):$(dirname "$(dirname "$exe")")${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}" \
    "$exe") 2>&1 | tee "$work/one.log"
  rc=${PIPESTATUS[0]}
  set -e
  tally "$work/one.log" "$rc" "${exe#"$root"/}"
done <"$work/plan.tsv"

# The Rust examples run as they stand (no arguments, from their package's folder): each is one
# test that passes when it exits 0. (write_seeds is the fuzz corpus tool, not an example: it
# would rewrite tests/fuzz/corpus.)
while IFS=$'\t' read -r kind name exe manifest; do
  [ "$kind" = example ] && [ "$name" != write_seeds ] || continue
  echo
  echo "     Running example $name (${exe#"$root"/})"
  set +e
  (cd "$(dirname "$manifest")" && exec "$exe") 2>&1 | tee "$work/one.log"
  rc=${PIPESTATUS[0]}
  set -e
  if [ "$rc" -eq 0 ]; then passed=$((passed + 1)); else
    echo "run-all: example $name exited with status $rc: counted as 1 failed" >&2
    failed=$((failed + 1))
  fi
done <"$work/plan.tsv"

# Doc-tests: rustdoc compiles each snippet against the libraries built above (same profile and
# features, so cargo only checks that they are fresh). Should cargo ever rebuild here, the run
# fails: the one build above must stay the only one.
echo
echo "== cargo test --release --workspace --doc"
set +e
cargo test --release --workspace --doc 2>&1 | tee "$work/doc.log"
rc=${PIPESTATUS[0]}
set -e
tally "$work/doc.log" "$rc" "cargo test --doc"
if grep -Eq '^ +Compiling ' "$work/doc.log"; then
  echo "run-all: cargo test --doc rebuilt part of the workspace (see above): counted as 1 failed" >&2
  failed=$((failed + 1))
fi

# FMU tests with fmpy (uses the FMUs and plant-service built above) and the MuJoCo checks of
# the URDF dynamics (uses urdf-dynamics built above).
wait "$pip_pid" && pip_pid= || { pip_pid=; cat "$work/pip.log" >&2; echo "run-all: pip install -r requirements-test.txt failed (above)" >&2; exit 1; }

# The Python package nncontrol: its wheel built once by maturin into the same target dir,
# installed into .venv for tests/python. maturin builds the one package alone, so cargo resolves
# its features alone: `workspace-build` asks for the features the workspace build unified (the
# process crates with zenoh), so that only the module and the crates maturin's interpreter
# settings change (pyo3, numpy) compile here. Anything else compiling means the feature sets
# drifted apart (a dependency's features changed): counted as a failure, like a doc-test rebuild.
echo "== maturin build --release --features workspace-build (python/)"
.venv/bin/maturin build --release --features workspace-build --manifest-path python/Cargo.toml \
  -i .venv/bin/python -o "$work/wheels" 2>&1 | tee "$work/maturin.log"
again=$(grep -Eo '^ +Compiling [^ ]+' "$work/maturin.log" | awk '{ print $2 }' |
  grep -Evx 'pyo3|pyo3-ffi|pyo3-build-config|pyo3-macros|pyo3-macros-backend|numpy|nncontrol-python' || true)
if [ -n "$again" ]; then
  echo "run-all: maturin compiled again what the workspace build had compiled (features differ): $(echo $again)" >&2
  failed=$((failed + 1))
fi
.venv/bin/pip install -q --disable-pip-version-check --force-reinstall --no-deps "$work"/wheels/nncontrol-*.whl

py_passed=0 py_failed=0
for suite in tests/fmu tests/python; do
  set +e
  .venv/bin/python -m pytest -q -p no:cacheprovider "$suite" 2>&1 | tee "$work/pytest.log"
  py_rc=${PIPESTATUS[0]}
  set -e
  # pytest's summary line, e.g. "2 failed, 61 passed, 1 error in 50.1s"
  summary=$(grep -E '^=* ?[0-9]+ (passed|failed|errors?|skipped|deselected)' "$work/pytest.log" | tail -1 || true)
  count() { grep -Eo "[0-9]+ $1" <<<"$summary" | grep -Eo '[0-9]+' || echo 0; }
  suite_failed=$(( $(count failed) + $(count 'errors?') )) # a test erroring in its fixture did not pass either
  if [ "$py_rc" -ne 0 ] && [ "$suite_failed" -eq 0 ]; then
    echo "run-all: pytest $suite exited with status $py_rc without a failed test: counted as 1 failed" >&2
    suite_failed=1
  fi
  py_passed=$((py_passed + $(count passed))) py_failed=$((py_failed + suite_failed))
done

echo
echo "rust: ${passed} passed, ${failed} failed; python: ${py_passed} passed, ${py_failed} failed"
echo "total: $((passed + py_passed)) passed, $((failed + py_failed)) failed"
[ $((failed + py_failed)) -eq 0 ]
