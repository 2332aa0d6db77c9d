"""Exact graph rewrites of the Ψ models for tract (issue #14), applied by convert.sh after tf2onnx.

tract imports ONNX PRelu(x, slope) as Greater + Iff + Mul: a boolean tensor and a generic select
per PRelu, 26 of them in each palm model, about a sixth of its time in tract (bench/PROFILE.md).
This writes PRelu as Max(x, 0) + Min(x, 0) · slope instead, which tract fuses into two
element-wise chains. The value is the same bit for bit (for x > 0: x + 0·slope = x; for x ≤ 0:
0 + x·slope), which the script checks in onnxruntime on random inputs before it writes the file.

The second rewrite halves the files: MediaPipe ships its models in float16, and tf2onnx writes the
weights out as float32, so every weight is a float16 value held in four bytes. Each float32
initializer whose values all survive float32 → float16 → float32 unchanged (all of them in the four
models; measured by bench/quantize.py) is stored as float16 with a Cast back to float32 in front of
its users. tract and onnxruntime fold the Cast at load, so the optimised graph and every output are
the same as before, bit for bit (checked here in onnxruntime; tests/psi.rs checks tract against the
goldens); a tensor that does not round-trip exactly keeps its float32 bytes. This is storage, not
float16 arithmetic (bench/QUANTIZE.md measures that and int8: neither is shipped).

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


F16_MIN_ELEMENTS = 16  # smaller tensors (scalars, shapes' companions) are not worth a Cast node


def store_f16(model):
    """float32 initializers that are exactly float16 → float16 + Cast; returns (tensors, bytes saved)."""
    g = model.graph
    kept, casts, count, saved = [], [], 0, 0
    for t in g.initializer:
        a = numpy_helper.to_array(t)
        if a.dtype != np.float32 or a.size < F16_MIN_ELEMENTS or not np.array_equal(a.astype(np.float16).astype(np.float32), a):
            kept.append(t)
            continue
        half = numpy_helper.from_array(a.astype(np.float16), f"{t.name}.f16")
        kept.append(half)
        casts.append(helper.make_node("Cast", [half.name], [t.name], to=onnx.TensorProto.FLOAT, name=f"{t.name}.cast"))
        count += 1
        saved += 2 * a.size
    if count:
        del g.initializer[:]
        g.initializer.extend(kept)
        nodes = casts + list(g.node)
        del g.node[:]
        g.node.extend(nodes)
    onnx.checker.check_model(model)
    return count, saved


def outputs(model_bytes, feeds):
    return ort.InferenceSession(model_bytes, providers=["CPUExecutionProvider"]).run(None, feeds)


def main():
    src, dst = sys.argv[1], sys.argv[2]
    with open(src, "rb") as f:
        original = f.read()
    after = onnx.load_from_string(original)
    count = rewrite(after)
    halves, saved = store_f16(after)
    if count or halves:
        inp = after.graph.input[0]
        shape = [d.dim_value for d in inp.type.tensor_type.shape.dim]
        rng = np.random.default_rng(0)
        for _ in range(3):
            feeds = {inp.name: rng.random(shape, dtype=np.float32)}
            for a, b in zip(outputs(original, feeds), outputs(after.SerializeToString(), feeds)):
                diff = float(np.abs(a - b).max())
                if diff > 0:
                    sys.exit(f"[rewrite] {src}: the rewritten model differs by {diff}")
    if count == 0 and halves == 0:
        # nothing to rewrite (already rewritten): the bytes stay as they are
        if dst != src:
            with open(dst, "wb") as f:
                f.write(original)
        print(f"[rewrite] {src}: nothing to rewrite, unchanged")
        return
    onnx.save(after, dst)
    done = [f"{count} PRelu as Max/Min/Mul/Add"] if count else []
    if halves:
        done.append(f"{halves} weight tensors stored as float16 ({saved / 1e6:.1f} MB less)")
    print(f"[rewrite] {src} → {dst}: {', '.join(done)} (outputs identical in onnxruntime)")


if __name__ == "__main__":
    main()
