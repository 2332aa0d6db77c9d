#!/usr/bin/env bash
# Fuzzes the product's parsers with cargo-fuzz (libFuzzer; release build with debug assertions and
# overflow checks):
#   joints_json  JointSequence::from_json (per-frame joints; HandFlow.fitJoints, fhf fit)
#   flow_json    HandFlow::from_json (HandFlow.fromJson, fhf sample/export), then sample + mesh
#   template     HandTemplate::from_bytes (the FHFT asset)
#   fit_joints   joints JSON → LPF fit → sample/mesh → HandFlow JSON → parse back
# Each target asserts no panic and a round trip (parse → write → parse gives the same value).
#
#   scripts/fuzz.sh [SECONDS]      seconds per target (default 30)
#   FHF_FUZZ_TARGETS="a b"         only these targets
#   FHF_FUZZ_SANITIZER=address     build with AddressSanitizer (default none: the parsers are safe
#                                  Rust, so panics and debug assertions are the oracle, and without
#                                  ASan a target runs ~6× more inputs and builds a third faster)
#
# Installs what is missing: the nightly toolchain (rustup, minimal profile) and cargo-fuzz
# (pinned). Builds into target/fuzz; corpora grow in target/fuzz/corpus/<target> (seeded from
# fuzz/seeds/<target> and the repository's real files); a crash is saved to
# target/fuzz/artifacts/<target>/ and fails the script, with the command that replays it.
# The Ψ model-bytes path (tract) is not fuzzed: tract is most of the crate's dependency tree and
# would multiply this build; corrupt and truncated model bytes are covered by
# tests/node/errors.test.mjs.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
export PATH="$HOME/.cargo/bin:$PATH"
# npm test lints through clippy-driver (stable) as the workspace wrapper: not for nightly builds
unset RUSTC_WORKSPACE_WRAPPER CLIPPY_ARGS

seconds="${1:-30}"
targets="${FHF_FUZZ_TARGETS:-joints_json flow_json template fit_joints}"
CARGO_FUZZ_VERSION=0.13.2
triple="$(rustc -vV | sed -n 's/^host: //p')"
sanitizer="${FHF_FUZZ_SANITIZER:-none}"
out=target/fuzz
build_dir="$out/build-$sanitizer"
bin_dir="$build_dir/$triple/release"

t_start=$(date +%s)
toolchains="$(rustup toolchain list)"   # read whole: `| grep -q` under pipefail races SIGPIPE
if grep -q '^nightly' <<<"$toolchains"; then
  echo "[fuzz] nightly toolchain: present ($(rustup run nightly rustc --version))"
else
  echo "[fuzz] rustup toolchain install nightly --profile minimal"
  rustup toolchain install nightly --profile minimal
fi
if [ "$(cargo fuzz --version 2>/dev/null | awk '{print $2}')" = "$CARGO_FUZZ_VERSION" ]; then
  echo "[fuzz] cargo-fuzz $CARGO_FUZZ_VERSION: present"
else
  echo "[fuzz] cargo install cargo-fuzz --locked --version $CARGO_FUZZ_VERSION"
  flock /tmp/cargo.lock cargo install cargo-fuzz --locked --version "$CARGO_FUZZ_VERSION"
fi
t_tools=$(date +%s)

echo "[fuzz] cargo +nightly fuzz build (sanitizer $sanitizer)"
flock /tmp/cargo.lock cargo +nightly fuzz build --fuzz-dir fuzz --target-dir "$build_dir" --sanitizer "$sanitizer" --codegen-units 16
t_build=$(date +%s)

# corpora: committed seeds plus the real assets (the joints sample is 392 kB, so its first frames
# are a committed seed instead: libFuzzer's max_len follows the largest seed)
seed() { # target, files...
  local t="$1"; shift
  mkdir -p "$out/corpus/$t"
  cp "$@" "$out/corpus/$t/"
}

summary=()
crashed=()
for t in $targets; do
  case "$t" in
    joints_json) seed "$t" fuzz/seeds/joints_json/*; dict=fuzz/dicts/json.dict ;;
    flow_json) seed "$t" fuzz/seeds/flow_json/*; dict=fuzz/dicts/json.dict ;;
    template) seed "$t" fuzz/seeds/template/* models/template/hand_template.fhft; dict=fuzz/dicts/template.dict ;;
    fit_joints) seed "$t" fuzz/seeds/joints_json/*; dict=fuzz/dicts/json.dict ;;
    *) echo "[fuzz] unknown target $t" >&2; exit 2 ;;
  esac
  mkdir -p "$out/artifacts/$t"
  log="$out/$t.log"
  echo "[fuzz] $t: ${seconds}s"
  set +e
  "$bin_dir/$t" "$out/corpus/$t" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -dict="$dict" \
    -artifact_prefix="$out/artifacts/$t/" -print_final_stats=1 >"$log" 2>&1
  rc=$?
  set -e
  execs="$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)"
  corpus="$(find "$out/corpus/$t" -type f | wc -l)"
  if [ "$rc" -ne 0 ]; then
    tail -40 "$log"
    artifact="$(grep -o "$out/artifacts/$t/[a-z-]*[0-9a-f]*" "$log" | tail -1)"
    echo "[fuzz] $t FAILED (exit $rc): replay with $bin_dir/$t ${artifact:-<artifact>}" >&2
    crashed+=("$t")
    summary+=("$t: CRASH after ${execs:-?} executions ($artifact)")
  else
    summary+=("$t: ${execs:-?} executions in ${seconds}s, corpus $corpus inputs, no crash")
  fi
done
t_end=$(date +%s)

echo "[fuzz] summary (tools $((t_tools - t_start))s, build $((t_build - t_tools))s, fuzzing $((t_end - t_build))s):"
printf '[fuzz]   %s\n' "${summary[@]}"
if [ "${#crashed[@]}" -gt 0 ]; then
  echo "[fuzz] crashes in: ${crashed[*]}" >&2
  exit 1
fi
