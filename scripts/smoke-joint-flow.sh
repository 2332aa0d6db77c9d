#!/usr/bin/env bash
# CI smoke test of the learned networks' whole path, joint flow then shape flow: a tiny synthetic
# data set from the Rust generator, a few training steps in PyTorch (--smoke), ONNX export, and
# `fhf fit --method learned|full` loading those ONNX files in tract and fitting the demo clip; then
# the image-hint probe's path (`fhf hint-probe` → models/joint_flow/hint_probe.py and hint_train.py --smoke)
# and `fhf psi-rendered`.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
export PATH="$HOME/.cargo/bin:$PATH"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
bash models/joint_flow/setup_venv.sh
# the test profile: `cargo test --all-targets` has built it already (the dev profile would rebuild every crate)
flock /tmp/cargo.lock cargo build --quiet --bin fhf --profile test
fhf=target/debug/fhf
"$fhf" dataset --out "$tmp/train" --sequences 6 --frames 120 --noise models/joint_flow/noise_model.json
"$fhf" dataset --out "$tmp/val" --sequences 2 --frames 120 --seed-base 900000 --noise models/joint_flow/noise_model.json
models/.venv-train/bin/python models/joint_flow/train.py --smoke --data "$tmp/train" --val "$tmp/val" --out "$tmp/net" --threads 2
"$fhf" fit --method learned --joint-flow "$tmp/net/joint_flow.onnx" --joints www/sample/joints.json --out "$tmp/flow.json"
grep -q '"method":"learned"' "$tmp/flow.json"
echo "[smoke] joint flow: generate → train → export → tract: ok"
# shape flow on the pose flow of the smoke joint flow network (frozen), as in training
"$fhf" shape-dataset --out "$tmp/strain" --sequences 6 --frames 120 --joint-flow "$tmp/net/joint_flow.onnx" --noise models/joint_flow/noise_model.json
"$fhf" shape-dataset --out "$tmp/sval" --sequences 2 --frames 120 --seed-base 910000 --joint-flow "$tmp/net/joint_flow.onnx" --noise models/joint_flow/noise_model.json
models/.venv-train/bin/python models/shape_flow/train.py --smoke --data "$tmp/strain" --val "$tmp/sval" --out "$tmp/snet" --threads 2
"$fhf" fit --method full --joint-flow "$tmp/net/joint_flow.onnx" --shape-flow "$tmp/snet/shape_flow.onnx" --joints www/sample/joints.json --out "$tmp/full.json"
grep -q '"method":"full"' "$tmp/full.json"
grep -q '"vertices":\[' "$tmp/full.json"
echo "[smoke] shape flow: generate → train → export → tract: ok"
# relayout.py (the shipped files' re-export in the layout train.py now writes): on a file already in that layout it
# reads the weights back by name and writes the same bytes
mkdir -p "$tmp/relayout"
models/.venv-train/bin/python models/joint_flow/relayout.py --onnx "$tmp/net/joint_flow.onnx" --out "$tmp/relayout/joint_flow.onnx" --val "$tmp/val" --residual-input 0 > "$tmp/relayout/jf.json"
cmp "$tmp/net/joint_flow.onnx" "$tmp/relayout/joint_flow.onnx"
models/.venv-train/bin/python models/shape_flow/relayout.py --onnx "$tmp/snet/shape_flow.onnx" --out "$tmp/relayout/shape_flow.onnx" --val "$tmp/sval" > "$tmp/relayout/sf.json"
cmp "$tmp/snet/shape_flow.onnx" "$tmp/relayout/shape_flow.onnx"
echo "[smoke] relayout: weights read back → the same file: ok"
# image hints, first question (models/joint_flow/hint_probe.py): Ψ on renders with the landmark
# model's feature map read in the same run, then every linear probe on those records
"$fhf" hint-probe --out "$tmp/hints" --sequences 2 --frames 60 --windows 4
# outputs go to a file before grep reads them: `cmd | grep -q` closes the pipe at the first match and
# the writer dies of SIGPIPE/BrokenPipeError, which pipefail reports as a failure, depending on timing
models/.venv-train/bin/python models/joint_flow/hint_probe.py "$tmp/hints" --smoke > "$tmp/probe.md"
grep -q '| + both |' "$tmp/probe.md"
echo "[smoke] hint probe: render → Ψ with its feature map → linear probes: ok"
# the joint flow fine-tuned on those windows of Ψ's own errors, with and without the hints (hint_train.py)
models/.venv-train/bin/python models/joint_flow/hint_train.py "$tmp/hints" --smoke --arms joints,hints,control > "$tmp/hint_train.md"
grep -q '^| hints | ' "$tmp/hint_train.md"
echo "[smoke] hint training: shipped weights read back → fine-tuned with and without hints: ok"
# Ψ itself on a rendered sequence with 3D truth, through LPF and the shipped network (fhf psi-rendered)
"$fhf" psi-rendered --sequences 1 --frames 60 > "$tmp/psi_rendered.md"
grep -q ' | learned (N = 6) | ' "$tmp/psi_rendered.md"
echo "[smoke] psi-rendered: render → Ψ → LPF and learned against the 3D truth: ok"
