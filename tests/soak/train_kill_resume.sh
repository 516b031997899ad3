#!/usr/bin/env bash
# Soak (issue 23, item 5): a training run killed with SIGKILL at random moments resumes to the
# bit-identical learning curve. Trains a tiny config (configs/learn_tiny.toml with a checkpoint
# every 5 updates) once straight through, then once more killed `--kills` times at random
# moments (seeded) and resumed with `train --resume` after each kill, and compares the two
# runs' metrics.jsonl (every field but the wall-clock ones) and final checkpoints' weights.
#
#   tests/soak/train_kill_resume.sh [--bin target/release/sasavan-train] [--kills 10] [--seed 1]
#
# Needs python3 (to compare the JSON lines). Takes about 2-4 minutes on 2 cores.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."

bin=target/release/sasavan-train
kills=10
seed=1
updates=60
while (($#)); do
    case "$1" in
        --bin) bin="$2"; shift 2 ;;
        --kills) kills="$2"; shift 2 ;;
        --seed) seed="$2"; shift 2 ;;
        --updates) updates="$2"; shift 2 ;;
        -h|--help) sed -n '2,10p' "$0"; exit 0 ;;
        *) echo "train_kill_resume.sh: unknown argument $1 (see --help)" >&2; exit 2 ;;
    esac
done
[[ -x "$bin" ]] || { echo "no trainer at $bin: cargo build --release -p sasavan-trainer" >&2; exit 2; }

work=$(mktemp -d "${TMPDIR:-/tmp}/soak-train.XXXXXX")
trap 'rm -rf "$work"' EXIT
config="$work/config.toml"
sed -e "s/^num_updates = .*/num_updates = $updates/" -e 's/^checkpoint_interval = .*/checkpoint_interval = 5/' \
    configs/learn_tiny.toml > "$config"
grep -q "^checkpoint_interval = 5" "$config" || { echo "could not set checkpoint_interval in $config" >&2; exit 1; }

echo "straight run: $updates updates"
start=$SECONDS
"$bin" train --config "$config" --out "$work/straight" > "$work/straight.log" 2>&1
straight_s=$((SECONDS - start))
echo "  took ${straight_s} s"

RANDOM=$seed
echo "killed run: $kills SIGKILLs at random moments, resumed after each"
"$bin" train --config "$config" --out "$work/killed" > "$work/killed.log" 2>&1 &
pid=$!
for ((k = 1; k <= kills; k++)); do
    # A moment in (0.2 s, 0.2 s + 2 × the straight run's length / kills), so that all the kills
    # fit in one run's length: some land before a first checkpoint, some mid-update, some while
    # a checkpoint is written.
    span=$((2 * straight_s * 1000 / kills))
    ms=$((200 + RANDOM % (span > 200 ? span : 200)))
    sleep "$(printf '%d.%03d' $((ms / 1000)) $((ms % 1000)))"
    if ! kill -0 "$pid" 2> /dev/null; then
        echo "  kill $k: the run had already finished"
        break
    fi
    kill -9 "$pid"
    wait "$pid" 2> /dev/null || true
    last=$(python3 -c "import json,sys; l=[json.loads(x) for x in open(sys.argv[1])]; print(l[-1]['update'] if l else 0)" \
        "$work/killed/metrics.jsonl" 2> /dev/null || echo 0)
    echo "  kill $k after ${ms} ms (metrics up to update $last)"
    if [[ -f "$work/killed/latest.ckpt" ]]; then
        "$bin" train --resume --out "$work/killed" >> "$work/killed.log" 2>&1 &
    else
        "$bin" train --config "$config" --out "$work/killed" >> "$work/killed.log" 2>&1 &
    fi
    pid=$!
done
wait "$pid"

python3 - "$work/straight" "$work/killed" << 'PY'
import json, sys
def curve(run):
    rows = [json.loads(l) for l in open(f"{run}/metrics.jsonl")]
    def strip(v):
        if isinstance(v, dict):
            return {k: strip(x) for k, x in v.items() if k not in ("wall_clock_s", "steps_per_s", "times")}
        return v
    return [strip(r) for r in rows]
a, b = curve(sys.argv[1]), curve(sys.argv[2])
if len(a) != len(b):
    sys.exit(f"FAILED: {len(a)} metrics lines straight, {len(b)} after the kills")
for i, (x, y) in enumerate(zip(a, b)):
    if x != y:
        sys.exit(f"FAILED: update {x.get('update')} differs after the kills:\n  straight {x}\n  killed   {y}")
cards = []
for run in sys.argv[1:]:
    card = json.load(open(f"{run}/policy.model_card.json"))
    cards.append(card["graph_sha256"])
if cards[0] != cards[1]:
    sys.exit(f"FAILED: the exported policies differ (graph_sha256 {cards[0]} straight, {cards[1]} killed)")
print(f"passed: the killed run's {len(b)} metrics lines equal the straight run's (wall-clock fields aside),")
print(f"        and so does its exported policy (graph_sha256 {cards[0][:16]}...)")
PY
