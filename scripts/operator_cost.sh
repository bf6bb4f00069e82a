#!/usr/bin/env bash
# Cost of the corrected operators against the standard ones (docs/corrected.md): Taylor–Green
# with moving particles, 3 steps, at N = 100 (1e4 particles) and N = 316 (1e5 particles).
#   scripts/operator_cost.sh [OUT]
set -uo pipefail
cd "$(dirname "$0")/.."
out="${1:-out/operator-cost}"
mkdir -p "$out"
cargo build --release -q
printf 'operators,n,n_particles,s_per_step,neighbours_s,assembly_s,viscous_s,pressure_s,position_s,mean_viscous_iterations,mean_pressure_iterations,mean_position_iterations\n'
for n in 100 316; do
  for ops in standard corrected; do
    dir="$out/$ops-$n"
    # three steps of the CFL step dt = 0.5 / n
    t_end=$(python3 -c "print(1.5 / $n)")
    target/release/isph run cases/taylor_green.toml --out "$dir" --set resolution.n=$n \
      --set kernel.operators=$ops --set time.t_end="$t_end" --set output.vtk=false >/dev/null
    python3 - "$dir/summary.json" "$ops" "$n" <<'PY'
import json, sys
s = json.load(open(sys.argv[1])); t = s["timings"]
steps = s["n_steps"]
print(",".join(str(x) for x in [sys.argv[2], sys.argv[3], s["n_particles"],
      round(s["wall_seconds"] / steps, 3), round(t["neighbours"] / steps, 3),
      round(t["assembly"] / steps, 3), round(t["viscous_solve"] / steps, 3),
      round(t["pressure_solve"] / steps, 3), round(t["position_update"] / steps, 3),
      round(s["mean_viscous_iterations"], 1), round(s["mean_pressure_iterations"], 1),
      round(s["mean_position_iterations"], 2)]))
PY
  done
done
