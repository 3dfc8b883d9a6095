#!/usr/bin/env python3
"""Checks that the README's first command (`cargo run --release -p plant-service`) builds every
crate it shares with the test command (`cargo build --workspace --all-targets`) with the same
features, so that the test command after it rebuilds only the workspace's own crates and what
the first command does not build. Prints each crate whose features differ and what to add to
workspace-features/Cargo.toml; exits 1 then. Reads `cargo tree` (no build; run it after one, which has fetched the crates).
Usage: python3 tests/feature-sets.py"""
import collections
import subprocess
import sys


def host():
    out = subprocess.run(["rustc", "-vV"], capture_output=True, text=True, check=True).stdout
    return next(l.split(": ", 1)[1] for l in out.splitlines() if l.startswith("host: "))


def feature_sets(args, target):
    """{'name vX.Y.Z': {feature set, ...}} of the registry crates (a crate built for the host
    and for the target, or with two sets, has two), workspace members left out."""
    out = subprocess.run(
        ["cargo", "tree", "--locked", *args, "--target", target, "--prefix", "none",
         "-f", "{p}|{f}"],
        capture_output=True, text=True, check=True).stdout
    sets = collections.defaultdict(set)
    for line in out.splitlines():
        if "|" not in line:
            continue
        package, features = line.replace(" (*)", "").split("|", 1)
        if "(/" in package:  # a path dependency: one of ours, rebuilt by the lint anyway
            continue
        sets[" ".join(package.split()[:2])].add(features.strip())
    return sets


def main():
    target = host()
    first = feature_sets(["-p", "plant-service", "-e", "normal,build"], target)
    full = feature_sets(["--workspace", "-e", "normal,build,dev"], target)
    differ = [c for c in sorted(first) if not first[c] <= full[c]]
    for c in differ:
        print(f"feature-sets: {c}: the first command builds it with {sorted(first[c] - full[c])}, "
              f"the test command with {sorted(full[c])}: add the missing features to "
              "workspace-features/Cargo.toml ([build-dependencies] for a build script's or proc "
              "macro's crate)", file=sys.stderr)
    print(f"feature-sets: {len(first)} crates of the first command, {len(differ)} with other "
          "features than in the test command's build")
    return 1 if differ else 0


if __name__ == "__main__":
    sys.exit(main())
