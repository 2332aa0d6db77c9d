"""Exact graph rewrites of the Ψ models for tract (issue #14), applied by convert.sh after tf2onnx.

tract imports ONNX PRelu(x, slope) as Greater + Iff + Mul: a boolean tensor and a generic select
per PRelu, 26 of them in each palm model, about a sixth of its time in tract (bench/PROFILE.md).
This writes PRelu as Max(x, 0) + Min(x, 0) · slope instead, which tract fuses into two
element-wise chains. The value is the same bit for bit (for x > 0: x + 0·slope = x; for x ≤ 0:
0 + x·slope), which the script checks in onnxruntime on random inputs before it writes the file.

Usage: rewrite.py IN.onnx OUT.onnx   (IN and OUT may be the same file)
"""
import sys

import numpy as np
import onnx
import onnxruntime as ort
from onnx import helper, numpy_helper

ZERO = "fhf_prelu_zero"


def rewrite(model):
    g = model.graph
    nodes, count = [], 0
    for n in g.node:
        if n.op_type != "PRelu":
            nodes.append(n)
            continue
        x, slope = n.input
        y = n.output[0]
        nodes += [
            helper.make_node("Max", [x, ZERO], [f"{y}.pos"], name=f"{n.name}.pos"),
            helper.make_node("Min", [x, ZERO], [f"{y}.neg"], name=f"{n.name}.neg"),
            helper.make_node("Mul", [f"{y}.neg", slope], [f"{y}.neg_slope"], name=f"{n.name}.neg_slope"),
            helper.make_node("Add", [f"{y}.pos", f"{y}.neg_slope"], [y], name=n.name),
        ]
        count += 1
    if count:
        if not any(i.name == ZERO for i in g.initializer):
            g.initializer.append(numpy_helper.from_array(np.zeros((), np.float32), ZERO))
        del g.node[:]
        g.node.extend(nodes)
    onnx.checker.check_model(model)
    return count


def outputs(model_bytes, feeds):
    return ort.InferenceSession(model_bytes, providers=["CPUExecutionProvider"]).run(None, feeds)


def main():
    src, dst = sys.argv[1], sys.argv[2]
    with open(src, "rb") as f:
        original = f.read()
    after = onnx.load_from_string(original)
    count = rewrite(after)
    if count:
        inp = after.graph.input[0]
        shape = [d.dim_value for d in inp.type.tensor_type.shape.dim]
        rng = np.random.default_rng(0)
        for _ in range(3):
            feeds = {inp.name: rng.random(shape, dtype=np.float32)}
            for a, b in zip(outputs(original, feeds), outputs(after.SerializeToString(), feeds)):
                diff = float(np.abs(a - b).max())
                if diff > 0:
                    sys.exit(f"[rewrite] {src}: the rewritten model differs by {diff}")
    if count == 0:
        # nothing to rewrite (the landmark models have no PRelu): the bytes stay tf2onnx's
        if dst != src:
            with open(dst, "wb") as f:
                f.write(original)
        print(f"[rewrite] {src}: no PRelu, unchanged")
        return
    onnx.save(after, dst)
    print(f"[rewrite] {src} → {dst}: {count} PRelu as Max/Min/Mul/Add (outputs identical in onnxruntime)")


if __name__ == "__main__":
    main()
