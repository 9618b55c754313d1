#!/bin/bash
# The replication's sweeps beyond the decisive run (docs/replication.md), one after the
# other, each resumed where it stopped: the decisive run's healthy experiment and G*
# (config_version 4, made again bit for bit), the damage-1 lead's declared test, the two
# contrasts and the three G*+ rate sweeps. A step whose summary.json exists is skipped,
# so the same command continues after any interruption. Hours of both cores: run it in
# the background, `nohup scripts/replication_sweeps.sh >> runs/sweeps.log 2>&1 &`.
set -u
cd "$(dirname "$0")/.."
S=${SNAKEGP:-.venv/bin/snakegp}
step() {  # step NAME DIR SUBCOMMAND ARGS...: start the experiment in DIR, or resume it
  local name=$1 dir=$2 sub=$3; shift 3
  if [ -f "$dir/summary.json" ]; then echo "$(date -Is) $name: done already"; return 0; fi
  echo "$(date -Is) $name: start"
  if [ -d "$dir" ]; then "$S" "$sub" --resume "$dir" --quiet; else "$S" "$sub" "$@" --out "$dir" --quiet; fi
  local rc=$?
  echo "$(date -Is) $name: exit $rc"
  return $rc
}
step healthy runs/paper/healthy evolve --config experiments/paper.yaml --set config_version=4 || exit 1
if [ ! -f runs/paper/healthy/grammar.json ]; then "$S" learn-grammar --from runs/paper/healthy || exit 1; fi
for name in confirm-damage1 contrast-no-champions contrast-mutation-only \
    online-rate-0.1-programs-1 online-rate-0.3-programs-1 online-rate-0.1-programs-5; do
  step "$name" "runs/$name" adapt --from runs/paper/healthy --config "experiments/$name.yaml" || exit 1
done
echo "$(date -Is) all done"
