#!/usr/bin/env bash
# Trains a queue of configs, `--lanes` at a time, each into <runs>/<config stem>, resuming every
# run that has a checkpoint and skipping every run that has finished (its folder holds the
# policy.onnx a run exports when it ends: all updates done, or validation plateaued).
#
# A session's processes end with the session, but its run folders stay: start this again at the
# beginning of the next session and every run continues bit-exactly from its latest checkpoint
# (at most checkpoint_interval updates are redone). If the machine itself is lost, the same
# command retrains from the configs, which reproduce the runs bit for bit.
#
#   nohup nice -n 10 configs/recipe/queue.sh --runs /work/runs configs/recipe/queue.txt &
#   tail -f /work/runs/<name>.log        # one line per status; metrics in <name>/metrics.jsonl
#
# Options: --lanes N  runs at a time (default 2: two runs keep this 2-core machine busy; one
#                     alone leaves a core partly idle)
#          --runs DIR run folders (default runs/)
#          --bin PATH the trainer (default target/release/sasavan-train, built if absent)
#          --cli PATH the sasavan CLI, which fetches the real sound pack when it is missing
#                     (default target/release/sasavan, built if absent)
# Arguments: config files, or text files listing one config per line (# comments allowed),
# trained in the order given.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."

lanes=2
runs=runs
bin=target/release/sasavan-train
cli=target/release/sasavan
items=()
while (($#)); do
    case "$1" in
        --lanes) lanes="$2"; shift 2 ;;
        --runs) runs="$2"; shift 2 ;;
        --bin) bin="$2"; shift 2 ;;
        --cli) cli="$2"; shift 2 ;;
        -h|--help) sed -n '2,23p' "$0"; exit 0 ;;
        *.toml) items+=("$1"); shift ;;
        *) while read -r line; do
               line="${line%%#*}"; line="${line//[[:space:]]/}"
               [[ -n "$line" ]] && items+=("$line")
           done < "$1"; shift ;;
    esac
done
((${#items[@]})) || { echo "queue.sh: no configs given (see --help)" >&2; exit 2; }
for c in "${items[@]}"; do [[ -f "$c" ]] || { echo "queue.sh: config not found: $c" >&2; exit 2; }; done
[[ -x "$bin" ]] || cargo build --release -p sasavan-trainer
mkdir -p "$runs"
# The recipe trains on both sound banks: on a fresh machine, fetch the real pack first (once, from
# Debian's packages; a no-op when it is there), or every run would fail at its start.
if grep -qE '^sounds *= *"(both|real)"' "${items[@]}"; then
    [[ -x "$cli" ]] || cargo build --release -p sasavan-cli
    "$cli" sounds fetch
fi

train_one() {
    local config="$1" runs="$2" bin="$3"
    local name; name="$(basename "$config" .toml)"
    local out="$runs/$name" log="$runs/$name.log"
    if [[ -f "$out/policy.onnx" ]]; then
        echo "$(date -Is) $name: finished earlier, skipped" | tee -a "$log"
        return 0
    fi
    # One trainer per run folder: a second one (another queue, a hand-started run) would
    # interleave its checkpoints and metrics with the first's.
    local lock_fd
    exec {lock_fd}>"$runs/$name.lock"
    if ! flock -n "$lock_fd"; then
        echo "$(date -Is) $name: already training (held: $runs/$name.lock), skipped" | tee -a "$log"
        return 0
    fi
    local how=(--config "$config")
    [[ -f "$out/latest.ckpt" ]] && how=(--resume)
    echo "$(date -Is) $name: ${how[0]#--} → $out" | tee -a "$log"
    local status=0
    "$bin" train "${how[@]}" --out "$out" >>"$log" 2>&1 || status=$?
    if ((status == 0)); then
        echo "$(date -Is) $name: ended" | tee -a "$log"
    else
        echo "$(date -Is) $name: FAILED (exit $status), see $log" | tee -a "$log"
    fi
}
export -f train_one
printf '%s\n' "${items[@]}" | xargs -P "$lanes" -I{} bash -c 'train_one "$@"' _ {} "$runs" "$bin"
