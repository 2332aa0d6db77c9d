"""Formats bench/profile.sh's per-node profiles of the Ψ models (tract native and tract-wasm) as
bench/PROFILE.md: per model, the time per operator kind in both builds, the slowest nodes in wasm,
and plain-run totals of tract-wasm and onnxruntime-web; with a baseline (--baseline DIR), its
models side by side with the shipped ones."""
import collections
import json
import pathlib
import subprocess
import sys

d = pathlib.Path(sys.argv[1])
command = sys.argv[2]


def load(name):
    return json.loads(name.read_text().strip().splitlines()[-1])


native, wasm = load(d / "native.json"), load(d / "wasm.json")
runs = {label: (native[label], wasm[label]) for label in wasm}
cpu = subprocess.run(["sh", "-c", "grep -m1 'model name' /proc/cpuinfo | cut -d: -f2"], capture_output=True, text=True).stdout.strip()
node = subprocess.run(["node", "--version"], capture_output=True, text=True).stdout.strip()
cores = subprocess.run(["nproc"], capture_output=True, text=True).stdout.strip()


def by_op(nodes):
    agg = collections.defaultdict(lambda: [0.0, 0])
    for n in nodes:
        a = agg[n["op"]]
        a[0] += n["ms"]
        a[1] += 1
    return agg


def layout(n):
    """NHWC or NCHW from a 4-D input shape with square images: the channel axis is the odd one out."""
    s = n["input_shape"]
    if len(s) != 4 or s[1] == s[2] == s[3]:
        return "?"
    return "NHWC" if s[1] == s[2] else ("NCHW" if s[2] == s[3] else "?")


print("# Where Ψ's time goes in tract\n")
print(f"Produced by `{command}` on {cpu} ({cores} cores), Node {node}. Each node of tract's optimised plan is timed "
      "around its evaluation (`OnnxModel::profile`: `Instant` natively, `performance.now()` in wasm); ms are means per "
      "run. The clock calls add a little per node, so a profile's sum is slightly above a plain run. tract-wasm is the "
      "release build with +simd128 in Node; native is `cargo bench` (x86_64). \"Plain run\" is a median `run()` "
      "without the clock, beside onnxruntime-web (wasm backend, 1 thread, SIMD) on the same file in the same process.")
if "baseline" in runs:
    print(" *baseline* is the same models without `models/psi/rewrite.py` (tf2onnx's output as it was), measured in the same "
          "run, interleaved with the shipped ones run by run (this VM's speed drifts with steal time; only such side-by-side "
          "ratios are comparable).")
print()
keys = list(runs)
head = " | ".join(f"tract-wasm {k}" for k in keys)
print(f"| model | {head} | onnxruntime-web | tract-wasm shipped / ort-web | " + " | ".join(f"tract native {k}" for k in keys) + " |")
print("|---|" + "---:|" * (2 * len(keys) + 2))
for model in runs["shipped"][1]:
    w = [runs[k][1][model]["tract_wasm_ms"] for k in keys]
    n = [runs[k][0][model]["tract_ms"] for k in keys]
    o = runs["shipped"][1][model]["ort_web_ms"]
    print(f"| {model} | " + " | ".join(f"{x:.2f}" for x in w) + f" | {o:.2f} | {w[0] / o:.2f}× | " + " | ".join(f"{x:.2f}" for x in n) + " |")
print()
for model in runs["shipped"][1]:
    cols, labels = [], []
    for k in keys:
        cols.append(by_op(runs[k][1][model]["nodes"]))
        labels.append(f"wasm {k}")
    for k in keys:
        cols.append(by_op(runs[k][0][model]["nodes"]))
        labels.append(f"native {k}")
    tots = [sum(x[0] for x in c.values()) for c in cols]
    print(f"## {model}\n")
    print("ms per run by operator (share of the profile's sum):\n")
    print("| operator | nodes | " + " | ".join(labels) + " |")
    print("|---|---:|" + "---:|" * len(cols))
    ops = sorted(set().union(*[c.keys() for c in cols]), key=lambda op: -cols[0].get(op, [0.0])[0])
    rest = [0.0] * len(cols)
    for op in ops:
        vals = [c.get(op, [0.0, 0]) for c in cols]
        if max(v[0] / t for v, t in zip(vals, tots)) < 0.01:
            rest = [r + v[0] for r, v in zip(rest, vals)]
            continue
        counts = " / ".join(str(v[1]) for v in vals[: len(keys)])
        print(f"| {op} | {counts} | " + " | ".join(f"{v[0]:.2f} ({100 * v[0] / t:.0f} %)" for v, t in zip(vals, tots)) + " |")
    print("| (each below 1 %) | | " + " | ".join(f"{r:.2f}" for r in rest) + " |")
    print("| **sum** | | " + " | ".join(f"**{t:.2f}**" for t in tots) + " |")
    nodes = runs["shipped"][1][model]["nodes"]
    dw = [x for x in nodes if x["op"] == "DepthWiseConv"]
    kinds = dict(collections.Counter(layout(x) for x in dw))
    print(f"\nwasm (shipped): {len(dw)} depthwise convolutions, input layouts {kinds}; the slowest nodes:\n")
    print("| node | operator | input → output | ms |")
    print("|---|---|---|---:|")
    for x in sorted(nodes, key=lambda x: -x["ms"])[:6]:
        name = x["name"] if len(x["name"]) <= 60 else "…" + x["name"][-59:]
        print(f"| {x['id']} `{name}` | {x['op']} | {x['input_shape']} → {x['output_shape']} | {x['ms']:.2f} |")
    print()
