#!/usr/bin/env python3
"""Renders the noise table from configs/noise/run.sh's reports: one row per model and depth
setting, SR / SPL / SNA per audio condition, over every test sound (the heard and unheard test
sets pooled, as many episodes of each), as the paper's Table III reports AV-WaN.
Usage: python3 configs/noise/table.py runs/noise"""
import json, pathlib, sys

root = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "runs/noise")
snrs = ["clean", "50", "40", "30", "20"]
print("| model | depth noise | " + " | ".join("clean" if s == "clean" else f"{s} dB" for s in snrs) + " |")
print("| --- | --- | " + " | ".join("---" for _ in snrs) + " |")
for model in sorted(p for p in root.iterdir() if p.is_dir()):
    for depth in ["off", "on"]:
        cells = []
        for snr in snrs:
            total, sums = 0, {"success": 0.0, "spl": 0.0, "sna": 0.0}
            for sounds in ["heard", "unheard"]:
                f = model / f"snr-{snr}_depth-{depth}_{sounds}.json"
                if not f.exists():
                    total = None
                    break
                report = json.loads(f.read_text())
                n = report["episodes"]
                total += n
                for k in sums:
                    sums[k] += report["mean"][k] * n
            cells.append("—" if not total else " / ".join(f"{sums[k] / total:.3f}" for k in ["success", "spl", "sna"]))
        print(f"| `{model.name}` | {depth} | " + " | ".join(cells) + " |")
