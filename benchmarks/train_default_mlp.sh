#!/bin/bash
# Train the default MLP (models/policies/mlp_walking, session 20) within the ~2 h CPU budget
# and print the wall times: DAgger from the walking expert on a 2 ms training plant with
# 2.5 s command holds, stopped after the iteration past which another would end beyond
# BUDGET seconds (default 6000), then two warm refits on the run's whole aggregate.
#
#     bash benchmarks/train_default_mlp.sh [RUN_DIR] [SEED] [BUDGET_S]
#
# Session 20 ran these flags, watcher and refits with runs/s20_2ms_hold25, seed 23, 6000 s on 2 idle cores:
# 43 iterations, 942.8 k states, 6404 s end to end. It ends by printing the ship command.
# Rerunning with the same RUN_DIR resumes an interrupted DAgger run (not the timing).
set -u
RUN=${1:-runs/train_default_mlp}
SEED=${2:-23}
BUDGET=${3:-6000}
mkdir -p "$RUN"
LOG=$RUN/wall_times.log
START=$(date +%s)
echo "start $(date)" | tee -a "$LOG"
setsid python -m drake_cassie.learning.train --expert walking --architecture mlp --run-dir "$RUN" \
    --iterations 80 --expert-rollouts 32 --rollouts-per-iteration 24 --rollout-duration 30 \
    --command-hold 2.5 --command-low -0.5 -0.3 0.8 -0.6 --command-high 1.0 0.3 1.0 0.6 \
    --command-edge-share 0.25 --excitation-share 0.5 --expert-share-start 0.5 \
    --expert-share-iterations 2 --gradient-steps 3000 --batch-size 1024 --learning-rate 1e-3 \
    --learning-rate-schedule cosine --workers 2 --training-threads 2 --seed "$SEED" \
    --time-step 0.002 > "$RUN/train.log" 2>&1 &
PID=$!
LAST_N=0
LAST_T=$START
while kill -0 $PID 2>/dev/null; do
  sleep 10
  N=$(python -c "import json; print(len(json.load(open('$RUN/progress.json'))['iterations']))" \
      2>/dev/null || echo 0)
  NOW=$(date +%s)
  if [ "$N" != "$LAST_N" ]; then
    DURATION=$((NOW - LAST_T)); LAST_T=$NOW; LAST_N=$N
    ELAPSED=$((NOW - START))
    echo "iterations $N elapsed_s $ELAPSED last_s $DURATION" | tee -a "$LOG"
    if [ $((ELAPSED + DURATION * 105 / 100)) -gt "$BUDGET" ]; then
      echo "budget stop elapsed_s $ELAPSED" | tee -a "$LOG"
      kill -- -$PID
      break
    fi
  fi
done
wait $PID 2>/dev/null
echo "dagger_end elapsed_s $(( $(date +%s) - START ))" | tee -a "$LOG"
python -m drake_cassie.learning.refit --run-dir "$RUN" --steps 15000 --batch-size 1024 \
    --learning-rate 3e-4 --threads 2 > "$RUN/refit1.log" 2>&1 || exit 1
echo "refit1_end elapsed_s $(( $(date +%s) - START ))" | tee -a "$LOG"
# refits.json lists the run's refits, newest last, with their checkpoint names.
last_refit() { python -c "import json; print(json.load(open('$RUN/refits.json'))[-1]['checkpoint'])"; }
FIRST=$(last_refit)
python -m drake_cassie.learning.refit --run-dir "$RUN" --steps 15000 --batch-size 1024 \
    --learning-rate 1e-4 --threads 2 --from-policy "$RUN/$FIRST" > "$RUN/refit2.log" 2>&1 || exit 1
echo "refit2_end elapsed_s $(( $(date +%s) - START ))" | tee -a "$LOG"
echo "ship: python -m drake_cassie.learning.ship --run-dir $RUN --name mlp_walking" \
     "--plant-time-step 0.0005 --refit $(last_refit)"
