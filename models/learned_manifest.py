"""Writes the models/MANIFEST.json entry of a trained network from its ONNX file and metrics.json.

    models/.venv-train/bin/python models/learned_manifest.py shape_flow

Keeps every other entry as it is. The entry records the sha256, size, input/output shapes (read from
the ONNX graph), the training configuration and the validation metrics, so the file is reproducible by
re-running the recorded command on the recorded data seeds.
"""
import hashlib
import json
import pathlib
import sys

import onnx

ROOT = pathlib.Path(__file__).resolve().parent
WHAT = {
    "joint_flow": "joint flow network (graph conv + temporal conv + MLP refining each window's LPF Fourier coefficients)",
    "shape_flow": "shape flow network (per-vertex query encoder + temporal conv to 39 Fourier coefficients of a displacement flow added to the pose flow)",
}
DATA = {
    "joint_flow": "fine-tuned (train.py --init, 25 min) from the 64-wide network of sha256 "
                  "b702140422e66c2da038adc0e9d419aa147a549d81d18cff0680c1e09cdcac37 (shipped 2026-12-24/25, trained 40 min on "
                  "fhf dataset --wide, noise level x0.1-2, data/train and data/val) on fhf dataset --wide --min-level 0.02 "
                  "(dataset::Scenario::wide_levels: 15-60 fps, 0.5-2x motion, hand scale 0.75-1.25, 0.2-1.5 m, white or AR(1) rho "
                  "0.3-0.8 noise, bias x0.5-2, noise level x0.02-2; the same sequences as data/train, only the noise levels differ): "
                  "data/train_lo = 1500 sequences, seeds 0..1499; data/val_lo = 60 sequences, seeds 900000..900059; noise model "
                  "models/joint_flow/noise_model.json",
    "shape_flow": "fhf shape-dataset --wide (the joint flow's wide distribution) with the frozen joint flow network "
                  "of sha256 910ba330c0b7a77e87f8fd24f1596b5a55d5aa4368b9c14848b132ca597ee141 (64 wide, shipped since "
                  "2026-12-24; exported joint-major since 2026-12-25, the same network: models/joint_flow/relayout.py): data/shape_train = 2000 sequences, seeds 500000..501999; "
                  "data/shape_val = 60 sequences, seeds 910000..910059; noise model models/joint_flow/noise_model.json",
}


def dims(value_info):
    return [d.dim_param if d.dim_param else d.dim_value for d in value_info.type.tensor_type.shape.dim]


def main(name: str) -> None:
    onnx_path = ROOT / name / f"{name}.onnx"
    metrics = json.loads((ROOT / name / "metrics.json").read_text())
    graph = onnx.load(str(onnx_path)).graph
    data = onnx_path.read_bytes()
    cfg = metrics["config"]
    cmd = f"models/{name}/train.py --data {cfg['data']} --val {cfg['val']} --out models/{name} --max-minutes {cfg['max_minutes']:g} --threads {cfg['threads']} --seed {cfg['seed']}"
    # the options that change what is trained, where they differ from train.py's defaults
    for key, default in (("residual_input", 0), ("global_context", 0), ("convs_per_block", 1), ("w_rel", 1.0), ("w_abs", 1.0), ("aug_rot_deg", 0.0),
                         ("translation", "fit"), ("window_weight", "inverse"), ("hidden", 128), ("mlp", 256)):
        if key in cfg and cfg[key] != default:
            cmd += f" --{key.replace('_', '-')} {cfg[key]:g}" if isinstance(default, float | int) else f" --{key.replace('_', '-')} {cfg[key]}"
    if "relayout" in metrics:  # the trained file exported again joint-major / channels-last (models/NAME/relayout.py)
        r = metrics["relayout"]
        form = "joint-major" if name == "joint_flow" else "channels-last"
        cmd += f"; then models/{name}/relayout.py --val {cfg['val']} (the same weights exported {form}: sha256 {r['from_sha256']} before)"
    entry = {
        "file": f"{name}/{name}.onnx",
        "what": WHAT[name],
        "sha256": hashlib.sha256(data).hexdigest(),
        "bytes": len(data),
        "source": {
            "trained_by": f"models/{name}/train.py (this repository)",
            "licence": "MIT OR Apache-2.0 (the project's)",
            "data": DATA.get(name, cfg["data"]),
            "training_seed": cfg["seed"],
            "config": cfg,
            "model_config": metrics["model_config"],
        },
        "metrics": {k: metrics[k] for k in metrics if k.startswith("val_")}
        | {k: metrics[k] for k in ("epochs_run", "best_epoch", "train_seconds", "parameters") if k in metrics},
        "inputs": [{"name": i.name, "shape": dims(i)} for i in graph.input],
        "outputs": [{"name": o.name, "shape": dims(o)} for o in graph.output],
        "made_by": cmd,
    }
    path = ROOT / "MANIFEST.json"
    manifest = json.loads(path.read_text())
    assets = [a for a in manifest["assets"] if a["file"] != entry["file"]]
    assets.append(entry)
    manifest["assets"] = assets
    path.write_text(json.dumps(manifest, indent=2) + "\n")
    print(f"{entry['file']}: {entry['bytes']} bytes, sha256 {entry['sha256'][:16]}…")


if __name__ == "__main__":
    main(sys.argv[1])
