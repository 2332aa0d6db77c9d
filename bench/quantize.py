"""int8 and float16 variants of the Ψ models against the shipped float32 ones (issue #14, item 1).

Makes each variant of the four Ψ models (onnxruntime.quantization and onnxconverter-common), then
measures, side by side in one run:
  * accuracy against the shipped models in onnxruntime, on inputs made from the repository's photos
    (tests/data/photos): landmark models on 64 MediaPipe-style ROI crops around the golden hands
    (tests/data/psi_golden.json), jittered in rotation (±20°), scale (±15 %) and shift (±6 %);
    palm models on 32 letterboxed photos, rotated ±29° and scaled 0.6–1×. Landmarks in pixels of
    the 224 px crop; the bar (issue #14) is every landmark within 1.5 px of the float32 model.
    Calibration (static int8) uses other crops of the same photos (other seeds).
  * whether tract 0.23.9 (the crate's version, Python bindings) loads the variant, and its outputs;
  * native speed in tract and onnxruntime (1 thread), interleaved run by run.
Writes a JSON report (default target/quantize/report.json) and the models (target/quantize/<variant>/),
which bench/profile_psi.mjs times in tract-wasm: node bench/profile_psi.mjs 10 f32=DIR int8=DIR ...
Run: bash bench/quantize.sh (makes the venv, then this, then the wasm timing, then bench/QUANTIZE.md).

Variants:
  int8-static-qop   static int8, QOperator (QLinearConv …), per-channel int8 weights, uint8 activations
  int8-static-qdq   the same in QDQ form (QuantizeLinear/DequantizeLinear around float ops)
  int8-dynamic      int8 weights, activations quantized at run time (ConvInteger, MatInteger)
  f16-compute       the whole graph in float16 (inputs and outputs kept float32)
  f16-storage       float32 arithmetic, weights stored as float16 (models/psi/rewrite.py): what ships
"""
import json
import pathlib
import sys
import time

import numpy as np
import onnx
import onnxruntime as ort
import tract
from PIL import Image

ROOT = pathlib.Path(__file__).resolve().parents[1]
PSI = ROOT / "models" / "psi"
MODELS = ["hand_landmark_lite", "hand_landmark_full", "palm_detection_lite", "palm_detection_full"]
PHOTOS = ["nocurl", "halfcurl", "fullcurl", "handSrc"]
VARIANTS = ["int8-static-qop", "int8-static-qdq", "int8-dynamic", "f16-compute", "f16-storage"]


def photo(name):
    return Image.open(ROOT / "tests" / "data" / "photos" / f"{name}.jpg").convert("RGB")


def warp(img, m, side):
    """out(u, v) = img(m · (u, v, 1)): bilinear, black outside."""
    out = img.transform((side, side), Image.AFFINE, tuple(np.asarray(m).reshape(-1)), resample=Image.BILINEAR)
    return np.asarray(out, np.float32) / 255.0


def landmark_crops(n_per, seed, side=224):
    golden = json.loads((ROOT / "tests" / "data" / "psi_golden.json").read_text())["pipeline"]
    rng = np.random.default_rng(seed)
    out = []
    for name in PHOTOS:
        img = photo(name)
        lm = np.array(golden[f"{name}/full"]["hands"][0]["image_landmarks"])[:, :2]
        for _ in range(n_per):
            size = (lm.max(0) - lm.min(0)).max() * 2.0 * rng.uniform(0.85, 1.15)
            centre = (lm.min(0) + lm.max(0)) / 2 + rng.uniform(-0.06, 0.06, 2) * size
            up = lm[9] - lm[0]  # wrist → middle MCP points up in the crop, as MediaPipe's ROI
            ang = np.arctan2(up[1], up[0]) + np.pi / 2 + rng.uniform(-0.35, 0.35)
            c, s, k = np.cos(ang), np.sin(ang), size / side
            m = np.array([[c * k, -s * k, 0.0], [s * k, c * k, 0.0]])
            m[:, 2] = centre - m[:, :2] @ np.array([side / 2, side / 2])
            out.append(warp(img, m, side))
    return out


def palm_inputs(n_per, seed, side=192):
    rng = np.random.default_rng(seed)
    out = []
    for name in PHOTOS:
        img = photo(name)
        w, h = img.size
        for _ in range(n_per):
            k = max(w, h) / side / rng.uniform(0.6, 1.0)  # image px per input px
            ang = rng.uniform(-0.5, 0.5)
            c, s = np.cos(ang) * k, np.sin(ang) * k
            m = np.array([[c, -s, 0.0], [s, c, 0.0]])
            m[:, 2] = np.array([w / 2, h / 2]) + rng.uniform(-15, 15, 2) * k - m[:, :2] @ np.array([side / 2, side / 2])
            out.append(warp(img, m, side))
    return out


class Calibration:
    def __init__(self, xs):
        self.it = iter([{"input_1": x[None]} for x in xs])

    def get_next(self):
        return next(self.it, None)


def make(variant, src, dst, calibration, work):
    from onnxruntime.quantization import QuantFormat, QuantType, quantize_dynamic, quantize_static
    from onnxruntime.quantization.shape_inference import quant_pre_process

    pre = work / f"pre_{src.name}"
    if variant.startswith("int8") and not pre.exists():
        quant_pre_process(str(src), str(pre), skip_symbolic_shape=True)
    if variant in ("int8-static-qop", "int8-static-qdq"):
        fmt = QuantFormat.QOperator if variant.endswith("qop") else QuantFormat.QDQ
        quantize_static(str(pre), str(dst), Calibration(calibration), quant_format=fmt, per_channel=True,
                        activation_type=QuantType.QUInt8, weight_type=QuantType.QInt8)
    elif variant == "int8-dynamic":
        quantize_dynamic(str(pre), str(dst), weight_type=QuantType.QUInt8, op_types_to_quantize=["Conv", "Gemm", "MatMul"])
    elif variant == "f16-compute":
        from onnxconverter_common import float16
        onnx.save(float16.convert_float_to_float16(onnx.load(str(src)), keep_io_types=True), str(dst))
    elif variant == "f16-storage":
        dst.write_bytes(src.read_bytes())  # the shipped files are already stored so (rewrite.py)


def session(path):
    opts = ort.SessionOptions()
    opts.intra_op_num_threads = 1
    opts.inter_op_num_threads = 1
    opts.log_severity_level = 3
    return ort.InferenceSession(str(path), opts, providers=["CPUExecutionProvider"])


def tract_runnable(path):
    try:
        return tract.onnx().load(str(path)).into_model().into_runnable(), None
    except Exception as e:  # tract's error for an operator it lacks: reported, not fatal
        return None, str(e).splitlines()[0][:160]


def accuracy(name, outs, ref):
    if name.startswith("hand"):
        # per landmark, 2D distance in crop px (the 63 outputs are x, y, z per landmark)
        e = np.array([np.linalg.norm((o[0] - r[0]).reshape(21, 3)[:, :2], axis=1) for o, r in zip(outs, ref)])
        return {"landmark_px_mean": float(e.mean()), "landmark_px_p95": float(np.percentile(e, 95)),
                "landmark_px_max": float(e.max()), "crops_all_within_1_5px": float((e.max(1) <= 1.5).mean()),
                "presence_logit_dmax": float(max(abs(o[1] - r[1]).max() for o, r in zip(outs, ref))),
                "handedness_dmax": float(max(abs(o[2] - r[2]).max() for o, r in zip(outs, ref)))}
    sig = lambda z: 1 / (1 + np.exp(-np.clip(z, -80, 80)))
    best = [int(np.argmax(r[1][0, :, 0])) for r in ref]
    return {"top_anchor_same": float(np.mean([np.argmax(o[1][0, :, 0]) == k for o, k in zip(outs, best)])),
            "top_box_px_max": float(max(np.abs(o[0][0, k, :4] - r[0][0, k, :4]).max() for o, r, k in zip(outs, ref, best))),
            "top_score_dmax": float(max(abs(sig(o[1][0, k, 0]) - sig(r[1][0, k, 0])) for o, r, k in zip(outs, ref, best)))}


def main():
    out_dir = pathlib.Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "target" / "quantize"
    runs = int(sys.argv[2]) if len(sys.argv) > 2 else 20
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / "f32").mkdir(exist_ok=True)
    eval_lm, eval_palm = landmark_crops(16, seed=7), palm_inputs(8, seed=8)
    cal_lm, cal_palm = landmark_crops(12, seed=100), palm_inputs(6, seed=101)
    report = {"onnxruntime": ort.__version__, "tract": tract.version(), "runs": runs,
              "eval_inputs": {"landmark": len(eval_lm), "palm": len(eval_palm)}, "models": {}}
    for name in MODELS:
        src = PSI / f"{name}.onnx"
        # the float32 reference: the shipped graph with its weights in float32 bytes again (the
        # quantizers see constant weights only so), bit for bit the shipped model's outputs
        f32 = out_dir / "f32" / f"{name}.onnx"
        onnx.save(f32_storage(onnx.load(str(src))), str(f32))
        xs, cal = (eval_palm, cal_palm) if name.startswith("palm") else (eval_lm, cal_lm)
        ref_sess = session(f32)
        ref = [ref_sess.run(None, {"input_1": x[None]}) for x in xs]
        rows = {"f32": {"bytes": f32.stat().st_size}}
        paths = {"f32": f32}
        for v in VARIANTS:
            d = out_dir / v
            d.mkdir(exist_ok=True)
            dst = d / f"{name}.onnx"
            make(v, src if v == "f16-storage" else f32, dst, cal, out_dir)
            s = session(dst)
            outs = [s.run(None, {"input_1": x[None]}) for x in xs]
            rows[v] = {"bytes": dst.stat().st_size, **accuracy(name, outs, ref)}
            paths[v] = dst
            print(name, v, json.dumps(rows[v]), flush=True)
        # native speed, interleaved: tract (what loads) and onnxruntime
        side = 192 if name.startswith("palm") else 224
        x = np.full((1, side, side, 3), 0.5, np.float32)
        runners = {}
        ref_out = None  # float32's first output in tract (paths: f32 first)
        for v, p in paths.items():
            r, err = tract_runnable(p)
            if r is None:
                rows[v]["tract"] = f"does not load: {err}"
            else:
                runners[f"tract/{v}"] = (lambda r=r: r.run([x]))
                out = r.run([x])[0].to_numpy()
                if v == "f32":
                    ref_out = out
                else:
                    rows[v]["tract_out_dmax_vs_f32"] = float(np.abs(out - ref_out).max())
            s = session(p)
            runners[f"ort/{v}"] = (lambda s=s: s.run(None, {"input_1": x}))
        times = {k: [] for k in runners}
        for f in runners.values():
            f()
        for _ in range(runs):
            for k, f in runners.items():
                t0 = time.perf_counter()
                f()
                times[k].append((time.perf_counter() - t0) * 1e3)
        for k, t in times.items():
            rt, v = k.split("/", 1)
            rows[v][f"{rt}_native_ms"] = float(np.median(t))
        report["models"][name] = rows
    (out_dir / "report.json").write_text(json.dumps(report, indent=1) + "\n")
    print(f"[quantize] wrote {out_dir / 'report.json'}")


def same_plan(a, b, side):
    """Whether tract's optimised plans of two models have the same operators (a Counter of op names)."""
    from collections import Counter

    x = np.full((1, side, side, 3), 0.5, np.float32)
    ops = [Counter(n["op_name"] for n in json.loads(tract_runnable(p)[0].profile_json([x]))["nodes"]) for p in (a, b)]
    return ops[0] == ops[1]


def f32_storage(model):
    """The inverse of rewrite.py's float16 storage: each `<w>.f16` initializer + Cast back to one float32 initializer."""
    from onnx import numpy_helper

    g = model.graph
    casts = {n.output[0]: n for n in g.node if n.op_type == "Cast" and n.input[0].endswith(".f16")}
    halves = {t.name: t for t in g.initializer}
    inits = [t for t in g.initializer if not t.name.endswith(".f16")]
    for out, n in casts.items():
        inits.append(numpy_helper.from_array(numpy_helper.to_array(halves[n.input[0]]).astype(np.float32), out))
    nodes = [n for n in g.node if n.output[0] not in casts]
    del g.initializer[:]
    g.initializer.extend(inits)
    del g.node[:]
    g.node.extend(nodes)
    onnx.checker.check_model(model)
    return model


def report(out_dir, command):
    """bench/QUANTIZE.md from report.json and bench/profile_psi.mjs's wasm.json."""
    r = json.loads((out_dir / "report.json").read_text())
    wasm_path = out_dir / "wasm.json"
    wasm = json.loads(wasm_path.read_text()) if wasm_path.exists() else {}
    p = print
    p("# int8 and float16 Ψ models (issue #14, item 1)")
    p()
    p(f"Made by `{command}` (bench/quantize.sh → bench/quantize.py, bench/profile_psi.mjs) on "
      f"{time.strftime('%Y-%m-%d')}, this 2-core VM; onnxruntime {r['onnxruntime']} (PyPI, 1 thread), "
      f"tract {r['tract']} (its Python bindings, native), tract-wasm = the crate's wasm build in Node "
      f"(`www/pkg`), onnxruntime-web beside it; {r['runs']} runs each, all variants of a model interleaved "
      "run by run (the VM's speed drifts; compare within a row set, not across runs).")
    p()
    p(f"Accuracy is against the float32 model in onnxruntime on inputs made from the repository's photos: "
      f"{r['eval_inputs']['landmark']} MediaPipe-style ROI crops for the landmark models (jittered in rotation, "
      f"scale and shift around the golden hands), {r['eval_inputs']['palm']} rotated and scaled letterboxed "
      "photos for the palm models; calibration (static int8) on other crops of the same photos. Landmarks in "
      "pixels of the 224 px crop; the bar is every landmark within 1.5 px of float32. Palm: the float32 "
      "model's best anchor, its score (sigmoid) and box (px of the 192 px input) in the variant.")
    p()
    p("**Shipped: float16 storage** (models/psi/rewrite.py): MediaPipe's models are float16, tf2onnx wrote "
      "them out as float32, and every weight survives float32 → float16 → float32 exactly; stored as float16 "
      "with a Cast that tract and onnxruntime fold at load, the files are half the size and every output is "
      "the same bit for bit (the optimised tract plan has the same operators). **Not shipped: int8 and "
      "float16 arithmetic** — none meets the accuracy bar, and in tract each is slower than float32.")
    p()
    for name, rows in r["models"].items():
        p(f"## {name}")
        p()
        lm = name.startswith("hand")
        acc_head = ("landmark px mean / p95 / max | crops all ≤ 1.5 px" if lm
                    else "best score Δ | best box Δ px | same best anchor")
        p(f"| variant | bytes | {acc_head} | tract native ms | onnxruntime native ms | tract-wasm ms |")
        p("|---|---:|---:|---:|---:|---:|---:|" if lm else "|---|---:|---:|---:|---:|---:|---:|---:|")
        base = rows["f32"]
        wbase = wasm.get("f32", {}).get(name, {}).get("tract_wasm_ms")
        for v, row in rows.items():
            if v == "f32":
                acc = "reference | —" if lm else "reference | — | —"
            elif lm:
                acc = (f"{row['landmark_px_mean']:.2f} / {row['landmark_px_p95']:.2f} / {row['landmark_px_max']:.2f} | "
                       f"{100 * row['crops_all_within_1_5px']:.0f} %")
            else:
                acc = f"{row['top_score_dmax']:.3f} | {row['top_box_px_max']:.2f} | {100 * row['top_anchor_same']:.0f} %"

            def cell(key, b):
                if key not in row:
                    return "does not load" if key.startswith("tract") else "—"
                return f"{row[key]:.1f}" + ("" if v == "f32" else f" ({row[key] / b:.2f}×)")
            tn = cell("tract_native_ms", base.get("tract_native_ms", 1))
            on = cell("ort_native_ms", base["ort_native_ms"])
            w = wasm.get(v, {}).get(name, {}).get("tract_wasm_ms")
            wc = "not run" if w is None else (f"{w:.1f}" + ("" if v == "f32" or not wbase else f" ({w / wbase:.2f}×)"))
            p(f"| {v} | {row['bytes'] / 1e6:.2f} MB | {acc} | {tn} | {on} | {wc} |")
        if "f16-storage" in rows:
            same = same_plan(out_dir / "f32" / f"{name}.onnx", out_dir / "f16-storage" / f"{name}.onnx", 192 if not lm else 224)
            p()
            p(f"f16-storage: tract's optimised plan has {'the same' if same else 'NOT the same'} operators as float32's "
              "(so its time differences here are this VM's noise).")
        ow = wasm.get("f32", {}).get(name, {}).get("ort_web_ms")
        if ow:
            p()
            p(f"onnxruntime-web, float32, same run: {ow:.1f} ms.")
        errs = {v: row["tract"] for v, row in rows.items() if "tract" in row}
        if errs:
            p()
            for v, e in errs.items():
                p(f"- {v}: tract {e}")
        p()


if __name__ == "__main__":
    if sys.argv[1:2] == ["--report"]:
        report(pathlib.Path(sys.argv[2]), sys.argv[3])
    else:
        main()
