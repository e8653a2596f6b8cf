#!/usr/bin/env bash
# Byte-identity check for refactoring commits: `save DIR` runs a fixed set of commands
# with the current release binary and keeps their outputs in DIR; `check DIR` runs them
# again and compares byte for byte (exit 1 on any difference).
# Commands: two simulate --json runs (knee-free with a τ, knee-locked passive), a
# checkpointed 2-seed training run, the same run killed after 0.15 s and resumed, and the custom-learner example (random search and a hill climber).
set -euo pipefail
mode=${1:?save|check}; dir=${2:?DIR}
cd "$(dirname "$0")/.."
cargo build --release -q -p qpdw-cli && cargo build --release -q --example custom_learner
q=target/release/qpdw
run() {
  local out=$1; shift
  rm -rf "$out"; mkdir -p "$out"
  "$q" --quiet simulate --variant free --theta 0.5236 --omega 1.1345 --tau 1.02,0.227,0.92,0.48 --max-steps 30 --json >"$out/sim_free.json"
  "$q" --quiet simulate --variant locked --theta 0.5236 --omega 1.1345 --max-steps 30 --json >"$out/sim_locked.json"
  "$q" --quiet --threads 2 train --out "$out/t" --seeds 2 --episodes 60 --json --checkpoint-every 20 >"$out/train.json"
  # Killed after 0.15 s (wherever it is then), resumed: the result is the uninterrupted one.
  timeout -s KILL 0.15 "$q" --quiet --threads 1 train --out "$out/r" --seeds 2 --episodes 60 --checkpoint-every 10 >/dev/null 2>&1 || true
  # (OutLock waits up to 1 s for a lock a just-killed run still holds.)
  "$q" --quiet --threads 1 train --out "$out/r" --seeds 2 --episodes 60 --json --checkpoint-every 10 --resume >"$out/resume.json"
  # The black-box learners (pg-rl's random search and the example's hill climber).
  cargo run --release -q --example custom_learner -- 40 3 >"$out/cma.json"
  # The checkpoints of the uninterrupted and the resumed runs hold the same learner.
  ( cd "$out/t" && find . -type f ! -name '*.svg' | sort | xargs sha256sum ) >"$out/t.sha"
}
case $mode in
  save) run "$dir" ;;
  check)
    tmp=$(mktemp -d); run "$tmp"
    status=0
    for f in sim_free.json sim_locked.json train.json resume.json cma.json t.sha; do
      if ! cmp -s "$dir/$f" "$tmp/$f"; then echo "DIFFERS: $f"; status=1; fi
    done
    [ $status -eq 0 ] && echo "byte-identical: all outputs match"
    exit $status ;;
  *) echo "usage: $0 save|check DIR" >&2; exit 2 ;;
esac
