#!/usr/bin/env bash
# Hand-made mutations of the solver core (issue 6 §5): each breaks one equation; the default
# test suite must fail on every one. Runs in a scratch git worktree; prints a table.
#   scripts/mutants.sh [WORKTREE_DIR] [NAME_REGEX [CARGO_TEST_ARGS...]]
# (a name filter runs only the matching mutations; test arguments narrow the suite, e.g.
#  scripts/mutants.sh /tmp/m 'surface|gravity' --test flows free_surface::)
set -uo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
work="${1:-/tmp/isph-mutants}"
filter="${2:-.}"
test_args=("${@:3}")
rm -rf "$work"; git -C "$repo" worktree prune
git -C "$repo" worktree add --detach "$work" HEAD >/dev/null
cd "$work"
# name | file | perl substitution (applied once per line that matches)
mutations=(
  "skip the phi solve (u^{n+1} = u*)|src/time/projection.rs|s/let vel = self.corrected_velocity\(&ustar\.comps, &phi, &phi_vals\)\?;/let vel = self.corrected_velocity(&ustar.comps, &vec![0.0; phi.len()], &phi_vals)?;/"
  "p^{n+1/2} = 0|src/time/projection.rs|s/let pressure = self.pressure\(start, &phi, &div\);/let pressure = vec![0.0; phi.len()];/"
  "PMII with q = 0|src/time/step_start.rs|s/\.map\(\|\(q, x\)\| q - self\.model\.gravity_pressure\(\*x\)\)/.map(|(q, _x)| 0.0 * q)/"
  "free surface: no Dirichlet rows (pinned instead)|src/time/projection.rs|s/\.map_or\(0, \|f\| matrix\.impose_dirichlet\(f, &mut rhs\)\);/.map_or(0, |_f| 0);/"
  "free surface: gravity left out of the pressure|src/time/projection.rs|s/big_p \+ m\.gravity_pressure\(pos\[i\]\)/big_p/"
  "free surface: p = 0 at the particle, not the fluid's edge|src/time/projection.rs|s/let delta = m\.free_surface\.map_or\(0\.0, \|f\| f\.offset\) \* m\.dx;/let delta = 0.0;/"
  "free surface: no umbrella scan|src/sph/free_surface.rs|s/umbrella_is_empty\(list, i, \*n, kernel\.h\(\)\)/true/"
  "free surface: positivity set not kept across outer iterations|src/time/projection.rs|s/self\.held_at_zero\[i\] = true;/();/"
  "free surface: shifting along the row's own normal|src/sph/free_surface.rs|s/match surface\.nearest_normal\(list, i\)/match normal(list, i)/"
  "shifting never towards a wall within the support|src/boundary/tangents.rs|s/let allowed = \(d - keep\)\.max\(0\.0\);/let allowed = 0.0;/"
  "drop the wall term dt dphi~/dtau (§8)|src/time/projection.rs|s/start\.dt_gphi\[p\]/Vec2::default()/"
  "one outer position iteration only|src/time/step.rs|s/if change <= self\.model\.params\.position_tolerance \* dx \{/if true {/"
  "PMII grad q on x^{n+1} only (no path midpoint)|src/time/projection.rs|s/\.map\(\|\(a, b\)\| Vec2::new\(0\.5 \* \(a\.x \+ b\.x\), 0\.5 \* \(a\.y \+ b\.y\)\)\)/.map(|(a, _b)| *a)/"
  "tangent images shared per parent, not per face (§7 step 5)|src/sph/image_filter.rs|s/\(self\.images\.parent\[m\], self\.walls\.face\[self\.images\.line\(m\)\]\)/(self.images.parent[m], 0)/"
  "no path test (§7 step 4)|src/sph/image_filter.rs|s/\.filter\(\|p\| \(p\.j as usize\) < n && hidden\(/.filter(|p| (p.j as usize) < n \&\& false \&\& hidden(/"
  "no marker-in-support filter (§7 step 4)|src/sph/image_filter.rs|s/in_support\(k\) && seen/seen/"
  "coupled system without its mixing terms|src/sph/assembly.rs|s/row\.push\(\(\(d \* n \+ parent\) as u32, w \* map\.m\[c\]\[d\]\)\);/row.push(((d * n + parent) as u32, if c == d { w * map.m[c][d] } else { 0.0 }));/"
  "wall motion ignored at the image foot point (§8)|src/boundary/conditions.rs|s/let mut value = motion\.velocity_at\(foot\);/let mut value = Vec2::default();/"
  "AMG without its coarse-grid correction|src/linalg/amg/mod.rs|s/x\.iter_mut\(\)\.zip\(&w\.residual\)\.for_each\(\|\(xi, c\)\| \*xi \+= c\);//"
  "AMG with the unsmoothed prolongator P = T|src/linalg/amg/aggregation.rs|s/let p = smoothed\(a, &tentative\(&agg, count\), omega, rho\);/let p = tentative(&agg, count);/"
  "memory re-sort leaves the velocities behind|src/sph/particles.rs|s/self\.vel = take\(&self\.vel, order\);//"
  "Verlet candidates ignore periodic jumps|src/sph/skin.rs|s/let shift = \[0, 1\]\.map\(\|a\| c\.shift\[a\] \+ jj\[a\] - ji\[a\]\);/let shift = c.shift;/"
  "Eulerian advection by forward Euler (no Adams-Bashforth)|src/time/advection.rs|s/if before\.len\(\) != now\.len\(\) \|\| dt_before <= 0\.0 \{/if true {/"
  "Eulerian particles without the advection term|src/time/advection.rs|s/Vec2::new\(u\.dot\(gx\), u\.dot\(gy\)\)/Vec2::ZERO/"
  "solve fallbacks skipped (a failed solve stops the run)|src/linalg/fallback.rs|s/    let error = match ladder\.with\(&factor\) \{/    return ladder.with(\&factor).map(|info| Solved { info, retries: 0, builds: 0, factor: None }).map_err(|error| Failed { error, retries: 0 });\n    let error = match ladder.with(\&factor) {/"
  "forcing not checked finite at each step|src/time/model.rs|s/None => Ok\(force\),/_ => Ok(force),/"
  "exact solution not checked finite when errors are taken|src/flows/metrics.rs|s/return Err\(not_finite\(\[\x22exact\.u\x22, \x22exact\.v\x22\]\[c\], t, \*x\)\);/let _ = c;/"
  "probes: points inside solids accepted|src/case/probes_reader.rs|s/check_near_fluid\(&sec, &points, cells, dx\)\?;/let _ = cells;/"
  "Eulerian advection central at the lid corners (no E.4)|src/time/advection.rs|s/let upwind = !singular \|\|/let upwind = true ||/"
  "kept matrices: image shift dropped|src/sph/assembly.rs|s/^ {16}shift -= w \* values\.offset\[j - n\];/                shift -= 0.0;/"
  "ALE positions by forward Euler (no Adams-Bashforth)|src/time/ale.rs|s/let v = extrapolated\(now, before, dt, dt_before\);/let v = now.to_vec();/"
  "divergence relaxation ignored (A.5)|src/time/projection.rs|s/Some\(kept\) => div\.iter\(\)\.zip\(kept\)\.map\(\|\(d, k\)\| d - k\)\.collect\(\),/Some(_kept) => div.clone(),/"
  "ALE without its correction ((u - v) . grad) u|src/time/step_start.rs|s/Some\(du\) if self\.model\.params\.shifting\.is_some\(\) => Some\(relative_velocity\(du\)\),/Some(du) if false => Some(relative_velocity(du)),/"
  "the checkpoint drops v^{n-1} on restore|src/io/checkpoint.rs|s/transport: self\.transport,/transport: Vec::new(),/"
  "pinned pressure row without the left-null-vector compatibility|src/time/projection.rs|s/left_null = self\.make_compatible\(&matrix, 0, l_guess, &mut rhs\)\?;/subtract_mean(\&mut rhs);/"
  "explicit Euler positions|src/time/position.rs|s/z - x - \(un \+ u \+ shift\) \* \(0\.5 \* traj\.dt\)/z - x - un * traj.dt/"
)
printf '| mutation | applied | suite | failing tests |\n|---|---|---|---|\n'
for m in "${mutations[@]}"; do
  IFS='|' read -r name file sub <<<"$m"
  grep -Eq "$filter" <<<"$name" || continue
  git checkout -q -- .
  before=$(md5sum "$file")
  perl -pi -e "$sub" "$file"
  if [ "$before" = "$(md5sum "$file")" ]; then
    printf '| %s | NO (pattern not found) | - | - |\n' "$name"; continue
  fi
  log=$(cargo test --release --no-fail-fast "${test_args[@]}" 2>&1)
  failed=$(grep -E '^test .* FAILED$' <<<"$log" | sed -E 's/^test (.*) \.\.\. FAILED$/\1/' | tr '\n' ' ')
  if grep -q "could not compile" <<<"$log"; then
    printf '| %s | yes | does not compile | - |\n' "$name"
  elif [ -n "$failed" ]; then
    printf '| %s | yes | FAILS (killed) | %s |\n' "$name" "$failed"
  else
    printf '| %s | yes | passes (SURVIVED) | - |\n' "$name"
  fi
done
git checkout -q -- .
cd "$repo"; git worktree remove --force "$work"
