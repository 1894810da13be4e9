#!/usr/bin/env bash
# The main job, end to end on a small embedded default (Lift / Panda, low-dim), on a fresh machine:
#   set-up -> collect mixed demos -> offline AWAC pretraining -> online fine-tuning -> stock lerobot-eval -> Hub export
# Usage: bash scripts/quickstart.sh   (OUT=outputs/quickstart-<time> unless OUT is set; QUICKSTART_TRAIN_FLAGS="--online_steps=..."
#        adds lerobot-awac train flags)
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
bash scripts/setup_env.sh
export HF_HUB_OFFLINE=1 MUJOCO_GL="${MUJOCO_GL:-egl}" PYOPENGL_PLATFORM="${PYOPENGL_PLATFORM:-egl}" WANDB_MODE=disabled
BIN="$ROOT/.venv/bin"
OUT="${OUT:-outputs/quickstart-$(date +%Y%m%d-%H%M%S)}"
if [ -e "$OUT/train" ]; then
    echo "error: $OUT/train already exists; choose another OUT=... (nothing was changed)" >&2
    exit 1
fi
mkdir -p "$OUT"
step() { echo; echo "=== [$(date +%H:%M:%S)] $*"; }

step "1/5 collect 25 expert + 100 suboptimal Lift episodes (LeRobotDataset v3 at $OUT/data)"
"$BIN/lerobot-awac" collect --env.task=Lift --dataset.repo_id=local/lift_quickstart --dataset.root="$OUT/data" \
    --expert_episodes=25 --suboptimal_episodes=100 --seed=0

step "2-3/5 offline AWAC pretraining, then online fine-tuning in robosuite (configs/quickstart.json)"
"$BIN/lerobot-awac" train --config_path=configs/quickstart.json --dataset.root="$OUT/data" \
    --output_dir="$OUT/train" ${QUICKSTART_TRAIN_FLAGS:-}

step "4/5 stock lerobot-eval of the final checkpoint (10 episodes)"
"$BIN/lerobot-eval" --policy.path="$OUT/train/checkpoints/last/pretrained_model" --env.type=robosuite \
    --env.task=Lift --eval.n_episodes=10 --eval.batch_size=1 --eval.use_async_envs=false \
    --output_dir="$OUT/eval" > "$OUT/eval.log" 2>&1 || { tail -40 "$OUT/eval.log"; exit 1; }

step "5/5 export the Hub layout (config.json + model.safetensors + processors + model card) to $OUT/hub"
"$BIN/lerobot-awac" export --policy.path="$OUT/train/checkpoints/last" --output_dir="$OUT/hub" \
    --eval_info="$OUT/eval/eval_info.json"

"$BIN/python" - "$OUT" <<'PY'
import json, sys
from pathlib import Path
out = Path(sys.argv[1])
rows = [json.loads(line) for line in (out / "train" / "curve.jsonl").read_text().splitlines()]
offline = [r for r in rows if r["phase"] == "offline"]
online = [r for r in rows if r["phase"] == "online"]
ev = json.loads((out / "eval" / "eval_info.json").read_text())
overall = ev.get("overall", ev.get("aggregated", {}))
print("\n=== quickstart results (Lift / Panda, deterministic policy)")
print(f"  after offline pretraining : {100 * offline[-1]['success_rate']:.0f}% of {offline[-1]['n_episodes']} episodes")
print(f"  after online fine-tuning  : {100 * online[-1]['success_rate']:.0f}% of {online[-1]['n_episodes']} episodes")
print(f"  stock lerobot-eval        : {overall['pc_success']:.0f}% of {overall.get('n_episodes', '?')} episodes")
print(f"  learning curve            : {out / 'train' / 'curve.png'}")
print(f"  Hub layout                : {out / 'hub'}  (push: lerobot-awac push --policy.path={out / 'hub'} --repo_id=you/name)")
PY
