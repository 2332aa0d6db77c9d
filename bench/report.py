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
br = json.loads((d / "browser.json").read_text())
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
jw = wasm["tract_wasm/window/joint_flow"]
print(f"| joint flow network | {flow['window/joint_flow_ms']:.2f} | {ort['model/joint_flow']:.2f} | {jw:.2f} (learned − LPF fit, per window) | "
      f"{wasm['ort_web/model/joint_flow']:.2f} | {jw / wasm['ort_web/model/joint_flow']:.2f}× |")
sw = wasm["tract_wasm/window/shape_flow"]
print(f"| shape flow network ({flow['sample/vertices']} vertices) | {flow['window/shape_flow_ms']:.2f} | {ort['model/shape_flow']:.2f} | "
      f"{sw:.2f} (incl. inputs) | {wasm['ort_web/model/shape_flow']:.2f} | {sw / wasm['ort_web/model/shape_flow']:.2f}× |")
print(f"| shape flow inputs (pose flow of the window, skinning 17 × {flow['sample/vertices']}) | {flow['window/shape_inputs_ms']:.2f} | – | – | – | – |")
print(f"\nWhole fits of the demo clip ({flow['clip/seconds']:.1f} s, {flow['clip/windows']} windows):\n")
print("| fit | tract native | tract wasm (Node) |")
print("|---|---:|---:|")
for k in ["lpf", "lpf_auto", "learned", "full"]:
    name = "lpf, stride chosen per input (auto)" if k == "lpf_auto" else k
    print(f"| {name} | {flow[f'fit/{k}_ms']:.1f} | {wasm[f'tract_wasm/fit/{k}']:.1f} |")
hop = flow["clip/window_hop_s"]
print(f"\nA window arrives every {hop:.2f} s of video (hop of the window layout on this clip); reconstructing one "
      f"(joint + shape flow) in tract-wasm takes {(wasm['tract_wasm/fit/full'] - wasm['tract_wasm/fit/lpf']) / max(flow['clip/windows'], 1) / 1e3:.3f} s "
      f"= {(wasm['tract_wasm/fit/full'] - wasm['tract_wasm/fit/lpf']) / max(flow['clip/windows'], 1) / 1e3 / hop * 100:.1f} % of that.\n")
print("## Sampling (CPU path)\n")
print(f"Skinned mesh with shape flow at an arbitrary t, {flow['sample/vertices']} vertices: native {flow['sample/mesh_cpu_ms'] * 1e3:.0f} µs "
      f"({flow['sample/vertex_samples_per_s'] / 1e6:.1f} M vertex-samples/s), wasm {wasm['tract_wasm/sample/mesh_cpu'] * 1e3:.0f} µs "
      f"({flow['sample/vertices'] / wasm['tract_wasm/sample/mesh_cpu'] / 1e3:.1f} M vertex-samples/s).")
bound = flow["sample/bandwidth_bound_vertex_samples_per_s"]
print(f"\nThe memory-bandwidth bound: a 64 MiB copy runs at {flow['memory/copy_gb_s']:.1f} GB/s natively "
      f"({wasm['js/copy_gb_s']:.1f} GB/s as a typed-array copy in Node); a vertex-sample must read at least one window's "
      f"shape-flow coefficients and write its position ({flow['sample/min_bytes_per_vertex']} B), so at most "
      f"{bound / 1e6:.0f} M vertex-samples/s: the CPU path reaches {flow['sample/vertex_samples_per_s'] / bound * 100:.1f} % of it "
      "natively (it is compute-bound: skinning, two windows blended at seams, the cos/sin basis per sample).")
pb = br["playback"]
lv = br.get("live", {})
ld = br["load"]
print("\n## The demo in headless Chromium\n")
print(f"Chromium {br['chromium']}, WebGL2 on {br['gpu'].get('renderer')} ({br['gpu'].get('note')}); canvas {pb['canvas']}, "
      f"{pb['vertices']} vertices per hand, {'4× MSAA' if br['gpu'].get('demo_antialias') else 'no MSAA (the demo turns it off on software WebGL)'}; flags lift the 60 fps cap ({pb['raf_per_s_paused']} animation frames/s while paused); "
      f"host load {br['host']['loadavg_1m']} → {br['host']['loadavg_1m_end']} (1-min average, start → end).\n")
print("| playback (sample, both hands) | frames/s | draw ms (median) | draw + finish ms (median) | vertex-samples/s (GPU path, waited for) |")
print("|---|---:|---:|---:|---:|")
for k, name in [("full", "full (shape flow in the vertex shader), plot on"), ("lpf", "LPF, plot on"), ("lpf_plot_off", "LPF, plot off")]:
    p = pb.get(k, {})
    if "fps" not in p:
        print(f"| {name} | {p.get('error', '–')} | | | |")
        continue
    print(f"| {name} | {p['fps']:.1f} | {p['draw_ms_median']:.2f} | {p['draw_sync_ms_median']:.2f} | {p['vertex_samples_per_s_sync'] / 1e6:.2f} M |")
print(f"\nLoad: first frame of the sample drawn {ld['first_draw_ms']:.0f} ms after navigation (on screen at {ld['first_frame_ms']:.0f} ms); "
      f"the wasm ({ld['wasm_bytes'] / 1e6:.1f} MB from a local server) took {ld['wasm_fetch_ms']:.0f} ms to fetch.\n")
if "tracker_fps" in lv:
    print(f"Live (a second browser without the frame-rate flags, animation frames at the display rate; fake webcam at {lv['camera_fps']} fps, {lv['frame']}, {lv['variant']} models, Ψ {'in its worker' if lv['in_worker'] else 'on the main thread'}): "
          f"{lv['tracker_fps']:.1f} tracked frames/s, Ψ {lv['psi_ms_median']:.1f} ms per frame (median; {lv['psi_ms_min']:.1f}–{lv['psi_ms_max']:.1f}), "
          f"capture → hands {lv['latency_ms_median']:.1f} ms, fit {lv['fit_ms_median']:.2f} ms; the main thread drew the live hand "
          f"{lv['draws_per_s']:.1f} times/s (up to {lv['lead_ms']:.0f} ms past the newest frame).")
    print("\nPer lead (after 1 s to settle): Ψ results and live draws (the display clock draws the hand on every animation "
          "frame between results), and the end-to-end latency, frame capture → the drawn mesh (medians over the live draws): "
          "the newest frame's age when drawn, and how far the drawn hand is behind real time (the display delay).\n")
    print("| lead | Ψ results/s | live draws | draws per Ψ result | animation frames: moving / held by a late result | frame age at draw (ms) | drawn hand behind now (ms) |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for r in lv.get("latency_by_lead", []):
        dpr = r.get('draws_per_result')
        print(f"| {r['lead_ms']:.0f} ms | {r.get('psi_per_s', float('nan')):.1f} | {r['draws']} | {'–' if dpr is None else f'{dpr:.1f}'} | {r.get('moving_frames', '–')} / {r.get('late_frames', '–')} of {r.get('animation_frames', '–')} | {r['age_ms_median']:.1f} | {r['behind_ms_median']:.1f} |")
else:
    print(f"Live: {lv.get('error', 'not measured')}")
tr_path = d / "live_trace.json"
if tr_path.exists():
    tr = json.loads(tr_path.read_text())
    ip = tr["in_page"]
    print(f"\nWhere the time goes while live (`node bench/live_trace.mjs`: a Chromium trace of {ip['seconds']:.2f} s live, fake webcam at "
          f"{tr['camera_fps']} fps, lead {tr['lead_ms']:.0f} ms{', compare view on' if tr.get('compare') else ''}): {ip['animation_frames']} animation frames, "
          f"{ip['live_draws']} live draws, {ip['psi_results']} Ψ results (Ψ {ip['psi_ms']:.0f} ms in its worker, capture → hands {ip['latency_ms']:.0f} ms). "
          "CPU time per thread in that window:\n")
    print("| process | thread | busy (ms) |")
    print("|---|---|---:|")
    for t in tr["trace"]["threads"][:10]:
        print(f"| {t['process']} | {t['thread']} | {t['busy_ms']:.1f} |")
    print("\nThe page's main thread, by kind of work (ms; kinds overlap where one nests in another):\n")
    print("| work | ms |")
    print("|---|---:|")
    for k, v in tr["trace"]["main"].items():
        print(f"| {k} | {v:.1f} |")
    secs = tr["trace"].get("sections", {})
    if secs:
        print("\nThe demo's own sections on the main thread (performance.measure spans under `?trace`):\n")
        print("| section | ms | count |")
        print("|---|---:|---:|")
        for k, v in secs.items():
            print(f"| `{k}` | {v['ms']:.2f} | {v['count']} |")
print(f"\n## Sizes\n\nwasm (release profile `wasm`, with tract): {size / 1e6:.2f} MB raw, {gz / 1e6:.2f} MB gzipped (-9).")
print("\n## Against the targets\n")
tl = wasm["tract_wasm/frame/track_lite"]
tf = wasm["tract_wasm/frame/track_full"]
print(f"- Tracking frame in tract wasm: {tl:.1f} ms with the lite models ({'within' if tl <= 20 else 'over'} issue #14's 20 ms target), "
      f"{tf:.1f} ms with the full ones. Of a lite tracking frame, the landmark model is "
      f"{wasm['tract_wasm/model/hand_landmark_lite']:.1f} ms; the rest is per-frame image work (the rotated 224² warp "
      "of the 8-bit frame into the model's f32 input) and the landmark decoding"
      + (f" (natively the lite tracking frame is {nat['frame/track_lite']:.2f} ms, its landmark model "
         f"{nat['model/hand_landmark_lite']:.2f} ms and its crop alone, `frame/crop`, {nat['frame/crop']:.2f} ms)"
         if "frame/crop" in nat else "") + ".")
for v in ["full", "lite"]:
    h = nat.get(f"hints/hand_landmark_{v}")
    if h:
        print(f"- Image hints (issue #11; natively): the {v} landmark model with its feature map and pooled vector read in the same run, "
              f"{h['with_hints_ms']:.2f} ms against {h['plain_ms']:.2f} ms plain ({h['ratio']:.2f}×, interleaved run by run).")
ratios = {m: wasm[f"tract_wasm/model/{m}"] / wasm[f"ort_web/model/{m}"]
          for m in ["hand_landmark_full", "hand_landmark_lite", "palm_detection_full", "palm_detection_lite"]}
for m, r in ratios.items():
    print(f"- {m}: tract wasm / onnxruntime-web = {r:.2f}× ({'within' if r <= 1.2 else 'beyond'} issue #14's 1.2× target).")
if "fps" in pb.get("full", {}):
    print(f"- Playback ≥ 120 FPS: {pb['full']['fps']:.0f} FPS with the shape flow, {pb['lpf_plot_off']['fps']:.0f} FPS LPF without the plot "
          f"({'met' if pb['full']['fps'] >= 120 else 'not met'}; in SwiftShader, i.e. rasterised on this CPU).")
lead150 = next((r for r in lv.get("latency_by_lead", []) if round(r["lead_ms"]) == 150), None)
if lead150 and lead150.get("draws_per_result") is not None:
    print(f"- Live draws ≥ 2× Ψ results at lead 150 ms: {lead150['draws_per_result']:.1f}× (Ψ {lead150['psi_per_s']:.1f} results/s; "
          f"{'met' if lead150['draws_per_result'] >= 2 else 'not met'}).")
if "tracker_fps" in lv:
    print(f"- 30 FPS live tracking: {lv['tracker_fps']:.1f} FPS from a 30 fps camera ({'met' if lv['tracker_fps'] >= 29 else 'not met'}).")
print(f"- wasm ≤ 3 MB gzipped (issue 6's goal): {gz / 1e6:.2f} MB ({'met' if gz <= 3e6 else 'not met'}; the profile `wasm` "
      "builds this crate, tract-linalg and tract-core at opt-level 3 for speed, `WASM_PROFILE=wasm-small` all size-optimised: "
      "README, \"Sizes\").")
worst = max(ratios, key=ratios.get)
print(f"- Where tract-wasm is furthest from onnxruntime-web: {worst} ({ratios[worst]:.2f}×; per operator: bench/PROFILE.md). "
      "The palm models run only on frames where fewer hands are tracked than asked for (max_hands), and then, while a hand is "
      "tracked, on every redetectEvery-th frame (4 in the npm package and the demo's webcam; 1, MediaPipe's, for uploads).")
live_txt = d / "live.txt"
if live_txt.exists():
    print("\n## `node bench/live.mjs` (issue #14's live benchmark, same run)\n")
    print("```")
    print(live_txt.read_text().strip())
    print("```")
# measurements made on their own (before / after comparisons of earlier changes), kept across runs
notes = pathlib.Path(__file__).with_name("BENCHMARKS-separate.md")
if notes.exists():
    print("\n" + notes.read_text().strip())
