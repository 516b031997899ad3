#!/usr/bin/env bash
# The noise table (the paper's Table III analogue): evaluates each model on the test split's
# heard and unheard sounds (every test sound), clean and with audio noise at 50 / 40 / 30 / 20 dB
# SNR, each without and with depth noise. A model is a policy (.onnx or .ckpt) or a Direction
# Follower folder (`sasavan-train df train --out`). One report per cell in <out>/<model>/<cell>.json, then
# configs/noise/table.py renders the table.
#
#   configs/noise/run.sh --out runs/noise --limit 100 models/apartment/av_nav.onnx models/apartment/sa2_av_nav.onnx
#   configs/noise/run.sh --out runs/noise --limit 100 runs/df_apartment_v2     # a Direction Follower folder
#   python3 configs/noise/table.py runs/noise > docs/noise/README-table.md
#
# Options: --out DIR    reports (default runs/noise); a cell whose report exists is skipped,
#                       so an interrupted run continues where it stopped
#          --limit N    the first N episodes of each test set (default 300)
#          --bin PATH   the trainer (default target/release/sasavan-train)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
out=runs/noise; limit=300; bin=target/release/sasavan-train; models=()
while (($#)); do
    case "$1" in
        --out) out="$2"; shift 2 ;;
        --limit) limit="$2"; shift 2 ;;
        --bin) bin="$2"; shift 2 ;;
        -h|--help) sed -n '2,15p' "$0"; exit 0 ;;
        *) models+=("$1"); shift ;;
    esac
done
((${#models[@]})) || { echo "run.sh: no models given (see --help)" >&2; exit 2; }
[[ -x "$bin" ]] || cargo build --release -p sasavan-trainer
for model in "${models[@]}"; do
    if [[ -f "$model/direction_follower.json" ]]; then
        # A Direction Follower: its folder's name (e.g. df_apartment_v2).
        name="$(basename "$model")"; what=(--df "$model")
    elif [[ -f "$model" ]]; then
        name="$(basename "$(dirname "$model")")_$(basename "$model" .onnx)"; what=(--model "$model")
    else
        echo "run.sh: model not found: $model" >&2; exit 2
    fi
    mkdir -p "$out/$name"
    for snr in clean 50 40 30 20; do
        for depth in off on; do
            for sounds in heard unheard; do
                cell="snr-${snr}_depth-${depth}_${sounds}"
                report="$out/$name/$cell.json"
                [[ -f "$report" ]] && continue
                args=(eval "${what[@]}" --split test --sounds "$sounds" --limit "$limit" --out "$report.part")
                [[ $snr != clean ]] && args+=(--snr-db "$snr")
                [[ $depth == on ]] && args+=(--depth-noise)
                echo "$(date +%T) $name $cell"
                "$bin" "${args[@]}" > "$out/$name/$cell.log" 2>&1
                mv "$report.part" "$report"
            done
        done
    done
done
