"""Formats bench/run.sh's measurements as BENCHMARKS.md (medians and ratios)."""
import json
import pathlib
import platform
import subprocess
import sys

d = pathlib.Path(sys.argv[1])
command = sys.argv[2]
nat = json.loads((d / "native.json").read_text().strip().splitlines()[-1])
ort = json.loads((d / "ort.json").read_text())
wasm = json.loads((d / "wasm.json").read_text().strip().splitlines()[-1])
flow = json.loads((d / "flow_native.json").read_text().strip().splitlines()[-1])
size = int((d / "wasm_bytes").read_text())
gz = int((d / "wasm_gz_bytes").read_text())
cpu = subprocess.run(["sh", "-c", "grep -m1 'model name' /proc/cpuinfo | cut -d: -f2"], capture_output=True, text=True).stdout.strip()
node = subprocess.run(["node", "--version"], capture_output=True, text=True).stdout.strip()

print("# Benchmarks\n")
print(f"Produced by `{command}` on {cpu} ({subprocess.run(['nproc'], capture_output=True, text=True).stdout.strip()} cores), "
      f"Node {node}, onnxruntime {ort['version']}, onnxruntime-web {wasm['ort_web_version']}. Medians in ms over the runs; "
      "every engine single-threaded, same ONNX files (models/psi). tract wasm is built with +simd128 (profile `wasm`).\n")
print("## Ψ models\n")
print("| model | tract native | onnxruntime | tract wasm (Node) | onnxruntime-web (Node) | tract-wasm / ort-web | tract native / onnxruntime |")
print("|---|---:|---:|---:|---:|---:|---:|")
for m in ["palm_detection_full", "palm_detection_lite", "hand_landmark_full", "hand_landmark_lite"]:
    a, b, c, e = nat[f"model/{m}"], ort[f"model/{m}"], wasm[f"tract_wasm/model/{m}"], wasm[f"ort_web/model/{m}"]
    print(f"| {m} | {a:.2f} | {b:.2f} | {c:.2f} | {e:.2f} | {c / e:.2f}× | {a / b:.2f}× |")
print("\n## Ψ per frame (photo 480×640, one hand)\n")
print("Detection frame = letterbox + palm model + NMS + ROI crop + landmark model (static mode); tracking frame = "
      "ROI from the previous landmarks + crop + landmark model (no palm model).\n")
print("| frame | tract native | tract wasm (Node) |")
print("|---|---:|---:|")
for v in ["full", "lite"]:
    for k in ["track", "detect"]:
        print(f"| {k} ({v}) | {nat[f'frame/{k}_{v}']:.2f} | {wasm[f'tract_wasm/frame/{k}_{v}']:.2f} |")
print("\n## Learned flow stages (one window of T = 17 samples; the shape flow over all template vertices)\n")
print("| stage | tract native | onnxruntime | tract wasm (Node) | onnxruntime-web (Node) | tract-wasm / ort-web |")
print("|---|---:|---:|---:|---:|---:|")
print(f"| joint flow network | {flow['window/joint_flow_ms']:.2f} | {ort['model/joint_flow']:.2f} | – | {wasm['ort_web/model/joint_flow']:.2f} | – |")
sw = wasm["tract_wasm/window/shape_flow"]
print(f"| shape flow network ({flow['sample/vertices']} vertices) | {flow['window/shape_flow_ms']:.2f} | {ort['model/shape_flow']:.2f} | "
      f"{sw:.2f} (incl. inputs) | {wasm['ort_web/model/shape_flow']:.2f} | {sw / wasm['ort_web/model/shape_flow']:.2f}× |")
print(f"| shape flow inputs (pose flow of the window, skinning 17 × {flow['sample/vertices']}) | {flow['window/shape_inputs_ms']:.2f} | – | – | – | – |")
print(f"\nWhole fits of the demo clip ({flow['clip/seconds']:.1f} s, {flow['clip/windows']} windows):\n")
print("| fit | tract native | tract wasm (Node) |")
print("|---|---:|---:|")
for k in ["lpf", "learned", "full"]:
    print(f"| {k} | {flow[f'fit/{k}_ms']:.1f} | {wasm[f'tract_wasm/fit/{k}']:.1f} |")
hop = flow["clip/window_hop_s"]
print(f"\nA window arrives every {hop:.2f} s of video (hop of the window layout on this clip); reconstructing one "
      f"(joint + shape flow) in tract-wasm takes {(wasm['tract_wasm/fit/full'] - wasm['tract_wasm/fit/lpf']) / max(flow['clip/windows'], 1) / 1e3:.3f} s "
      f"= {(wasm['tract_wasm/fit/full'] - wasm['tract_wasm/fit/lpf']) / max(flow['clip/windows'], 1) / 1e3 / hop * 100:.1f} % of that.\n")
print("## Sampling (CPU path)\n")
print(f"Skinned mesh with shape flow at an arbitrary t, {flow['sample/vertices']} vertices: native {flow['sample/mesh_cpu_ms'] * 1e3:.0f} µs "
      f"({flow['sample/vertex_samples_per_s'] / 1e6:.1f} M vertex-samples/s), wasm {wasm['tract_wasm/sample/mesh_cpu'] * 1e3:.0f} µs "
      f"({flow['sample/vertices'] / wasm['tract_wasm/sample/mesh_cpu'] / 1e3:.1f} M vertex-samples/s).")
print(f"\n## Sizes\n\nwasm (release profile `wasm`, with tract): {size / 1e6:.2f} MB raw, {gz / 1e6:.2f} MB gzipped (-9).")
print("\n## Against the targets\n")
tl = wasm["tract_wasm/frame/track_lite"]
tf = wasm["tract_wasm/frame/track_full"]
print(f"- Tracking frame in tract wasm: {tl:.1f} ms with the lite models ({'under' if tl < 33 else 'over'} the 33 ms target), "
      f"{tf:.1f} ms with the full ones. Of a lite tracking frame, the landmark model is "
      f"{wasm['tract_wasm/model/hand_landmark_lite']:.1f} ms; the rest is per-frame image work (RGBA → RGB → f32 "
      "conversion of the whole frame, then the 224² crop), which converting only the ROI's bounding box would cut.")
for m in ["hand_landmark_full", "hand_landmark_lite", "palm_detection_full", "palm_detection_lite"]:
    r = wasm[f"tract_wasm/model/{m}"] / wasm[f"ort_web/model/{m}"]
    print(f"- {m}: tract wasm / onnxruntime-web = {r:.2f}× ({'within' if r <= 1.5 else 'beyond'} the 1.5× target).")
print("- The palm models are where tract's wasm kernels lag onnxruntime-web (not profiled per operator yet); "
      "they run only on frames where fewer hands are tracked than asked for (max_hands).")
