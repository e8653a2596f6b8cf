#!/usr/bin/env python3
"""Mutation score of one self-contained source file against its own unit tests.

cargo-mutants rebuilds the crate and its test binaries for every mutant; for a file
whose unit tests need nothing outside the file (no `crate::` or external-crate items),
compiling the file alone with `rustc --test` is much faster. This script lists the
file's mutants with `cargo mutants --list --diff --json`, applies each diff to a copy
of the file, compiles it with `rustc --test --edition 2024 -O` and runs the tests with
a kill timeout. Outcomes as in cargo-mutants: unviable (does not compile), caught
(a test fails or the binary crashes), timeout (counted as caught in the score), missed.

Usage (from the workspace root):

    scripts/mutants-rustc.py crates/hybrid-ode/src/locate.rs [--re REGEX] [--timeout 20]

Prints one line per mutant and a summary; writes missed.txt, caught.txt, unviable.txt
and timeout.txt to --out (default /tmp/mutants-rustc). Runs one mutant at a time.
"""

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile


def compile_and_run(src, workdir, timeout):
    """Compile `src` as a test binary and run it; returns the outcome."""
    binary = os.path.join(workdir, "t")
    build = subprocess.run(
        ["rustc", "--test", "--edition", "2024", "-O", "--cap-lints", "allow",
         "-o", binary, src],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    if build.returncode != 0:
        return "unviable"
    try:
        run = subprocess.run([binary, "-q"], stdout=subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL, timeout=timeout)
    except subprocess.TimeoutExpired:
        return "timeout"
    return "missed" if run.returncode == 0 else "caught"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("file")
    ap.add_argument("--re", default=None, help="only mutants whose name matches")
    ap.add_argument("--timeout", type=float, default=20.0)
    ap.add_argument("--out", default="/tmp/mutants-rustc")
    args = ap.parse_args()

    listing = subprocess.run(
        ["cargo", "mutants", "--list", "--diff", "--json", "--workspace", "-f", args.file],
        check=True, capture_output=True, text=True).stdout
    mutants = json.loads(listing)
    if args.re:
        mutants = [m for m in mutants if re.search(args.re, m["name"])]

    results = {k: [] for k in ("caught", "missed", "unviable", "timeout")}
    with tempfile.TemporaryDirectory() as work:
        base = os.path.join(work, "base.rs")
        shutil.copy(args.file, base)
        if compile_and_run(base, work, args.timeout) != "missed":
            sys.exit("baseline: the unmutated file's tests do not pass")
        for n, m in enumerate(mutants, 1):
            patch = os.path.join(work, "m.patch")
            with open(patch, "w") as f:
                f.write(m["diff"])
            mutated = os.path.join(work, "m.rs")
            subprocess.run(["patch", "--quiet", "-o", mutated, base, patch], check=True)
            outcome = compile_and_run(mutated, work, args.timeout)
            results[outcome].append(m["name"])
            print(f"[{n}/{len(mutants)}] {outcome:8} {m['name']}", flush=True)

    os.makedirs(args.out, exist_ok=True)
    for k, names in results.items():
        with open(os.path.join(args.out, f"{k}.txt"), "w") as f:
            f.write("".join(x + "\n" for x in names))
    viable = len(mutants) - len(results["unviable"])
    killed = len(results["caught"]) + len(results["timeout"])
    score = 100.0 * killed / viable if viable else float("nan")
    print(f"tested {len(mutants)}, caught {len(results['caught'])}, "
          f"missed {len(results['missed'])}, unviable {len(results['unviable'])}, "
          f"timeouts {len(results['timeout'])}; score {killed}/{viable} = {score:.1f} %")


if __name__ == "__main__":
    main()
