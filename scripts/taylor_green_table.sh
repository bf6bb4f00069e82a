#!/usr/bin/env bash
# The Taylor–Green table of docs/taylor-green.md: PMIII and PMII, shifting off and on,
# N = 25, 50, 100, moving particles, t = 2. Each run's summary.json is kept under OUT.
#   scripts/taylor_green_table.sh [OUT] [extra --set ...]
set -uo pipefail
cd "$(dirname "$0")/.."
out="${1:-out/taylor-green-table}"; shift || true
mkdir -p "$out"
bin=target/release/isph
cargo build --release -q
printf 'scheme,shifting,n,n_steps,velocity_error_rms_relative,pressure_error_rms,pressure_error_rms_relative,max_divergence,wall_seconds,mean_viscous_iterations,mean_pressure_iterations,mean_position_iterations,status\n'
for scheme in pmiii pmii; do
  for shift in none fickian; do
    for n in 25 50 100; do
      dir="$out/$scheme-$shift-$n"
      if $bin run cases/taylor_green.toml --out "$dir" --set resolution.n=$n \
          --set time.scheme=$scheme --set particles.shifting=$shift --set output.vtk=false \
          --set kernel.operators=standard \
          "$@" >/dev/null 2>"$dir.err"; then status=ok; else status="failed: $(tail -1 "$dir.err" | tr ',' ';')"; fi
      python3 - "$dir/summary.json" "$scheme" "$shift" "$n" "$status" <<'PY'
import json, sys
path, scheme, shift, n, status = sys.argv[1:]
try:
    s = json.load(open(path))
except OSError:
    print(f"{scheme},{shift},{n},,,,,,,,,,{status}"); sys.exit()
print(",".join(str(x) for x in [scheme, shift, n, s["n_steps"], s["velocity_error_rms_relative"],
      s["pressure_error_rms"], s["pressure_error_rms_relative"], s["max_divergence"],
      round(s["wall_seconds"], 1),
      round(s["mean_viscous_iterations"], 1), round(s["mean_pressure_iterations"], 1),
      round(s["mean_position_iterations"], 2), status]))
PY
    done
  done
done
