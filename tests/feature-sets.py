#!/usr/bin/env python3
"""Checks that the README's first command (`cargo run --release -p plant-service`) builds every
crate it shares with the test command (`cargo build --workspace --all-targets`) with the same
features, so that the test command after it rebuilds only the workspace's own crates and what
the first command does not build. Prints each crate whose features differ and what to add to
workspace-features/Cargo.toml; exits 1 then, 2 if cargo or rustc cannot answer. A drift costs
build time only, but it is caught here, where its cause is still one line in a manifest.
Reads `cargo tree` (no build; run it after one, which has fetched the crates).
Usage: python3 tests/feature-sets.py"""
import collections
import subprocess
import sys


def run(cmd):
    try:
        done = subprocess.run(cmd, capture_output=True, text=True)
    except FileNotFoundError:
        print(f"feature-sets: {cmd[0]} is not on PATH", file=sys.stderr)
        sys.exit(2)
    if done.returncode != 0:
        print(f"feature-sets: {' '.join(cmd)} failed:\n{done.stderr}", file=sys.stderr)
        sys.exit(2)
    return done.stdout


def host():
    for line in run(["rustc", "-vV"]).splitlines():
        if line.startswith("host: "):
            return line.split(": ", 1)[1]
    print("feature-sets: rustc -vV names no host triple", file=sys.stderr)
    sys.exit(2)


def feature_sets(args, target):
    """{'name vX.Y.Z': {feature set, ...}} of the registry crates (a crate built for the host
    and for the target, or with two sets, has two), workspace members left out."""
    out = run(["cargo", "tree", "--locked", *args, "--target", target, "--prefix", "none",
               "-f", "{p}|{f}"])
    sets = collections.defaultdict(set)
    for line in out.splitlines():
        if "|" not in line:
            continue
        package, features = line.replace(" (*)", "").split("|", 1)
        if "(/" in package:  # a path dependency: one of ours, rebuilt by the lint anyway
            continue
        sets[" ".join(package.split()[:2])].add(features.strip())
    if not sets:
        print(f"feature-sets: cargo tree {' '.join(args)} listed no crate", file=sys.stderr)
        sys.exit(2)
    return sets


def main():
    target = host()
    # What runs in the binaries (no build scripts, no proc macros): one feature set per crate,
    # which must be the same in both builds.
    first = feature_sets(["-p", "plant-service", "-e", "normal,no-proc-macro"], target)
    full = feature_sets(["--workspace", "-e", "normal,dev,no-proc-macro"], target)
    differ = {c: (first[c], full[c], "") for c in first if first[c] != full[c]}
    # With the build scripts' and proc macros' crates (compiled for the host): `cargo tree`
    # does not say which set is the host's, so each set of the first command must be one of
    # the test command's (a host set could match a target set: this half is approximate).
    first_all = feature_sets(["-p", "plant-service", "-e", "normal,build"], target)
    full_all = feature_sets(["--workspace", "-e", "normal,build,dev"], target)
    for c in first_all:
        if c not in differ and not first_all[c] <= full_all[c]:
            where = " ([build-dependencies]: a build script's or proc macro's crate)"
            differ[c] = (first_all[c] - full_all[c], full_all[c], where)
    for c, (mine, theirs, where) in sorted(differ.items()):
        print(f"feature-sets: {c}: the first command builds it with {sorted(mine)}, the test "
              f"command with {sorted(theirs)}: add the missing features to "
              f"workspace-features/Cargo.toml{where}", file=sys.stderr)
    print(f"feature-sets: {len(first_all)} crates of the first command, {len(differ)} with other "
          "features than in the test command's build")
    return 1 if differ else 0


if __name__ == "__main__":
    sys.exit(main())
