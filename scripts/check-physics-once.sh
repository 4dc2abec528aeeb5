#!/usr/bin/env bash
# No physics equation written twice: the spring law (6.7) lives in engine/spring.cpp, the
# stator's equation of motion (6.1) with the end stops (6.2) in engine/stator.cpp; everything
# else calls them. Fails, printing each hit, when a library source outside those two files
# writes one again. Tests are not scanned (a test may spell out an equation as its oracle).
set -euo pipefail
cd "$(dirname "$0")/.."
# Patterns, each specific to one equation (comments spelling the law without '*' do not match):
#   tanh of a product minus       the spring law k = a - b tanh(c beta - d) (6.7); not the
#                                 orifice's tanh(x) of (3.19) nor the switches tanh(k x) of
#                                 (7.9) and (8.10)
#   b_L * sin(                    the spring length b_L sin beta + l_0, its compression (6.1)
#   0.97 * ... / k_stop * (       the branches of the end-stop moment M_st (6.2)
patterns=(
  'tanh\(\s*[A-Za-z0-9_.>\[\]-]+\s*\*[^)]*-'
  'b_L\s*\*\s*(std::)?sin\('
  '0\.97\s*\*'
  'k_stop\s*\*\s*\('
)
own=(engine/spring.cpp engine/stator.cpp)
# Known exceptions, each with the reason; none today.
exceptions=()
bad=0
dirs=()
for d in common solvers engine results fits control studies cli benchmarks; do [ -d "$d" ] && dirs+=("$d"); done
for pat in "${patterns[@]}"; do
  while IFS= read -r hit; do
    file=${hit%%:*}
    skip=0
    for f in "${own[@]}" "${exceptions[@]}"; do [ "$file" = "$f" ] && skip=1; done
    [ "$skip" -eq 1 ] && continue
    echo "$hit"
    bad=1
  done < <(grep -rnP "$pat" "${dirs[@]}" --include='*.hpp' --include='*.cpp' --include='*.h' \
    --include='*.cc' || true)
done
if [ "$bad" -eq 0 ]; then
  echo "physics written once: spring law in engine/spring.cpp, stator moment in engine/stator.cpp"
else
  echo "the lines above write the spring law or the stator moment again; call engine::SpringModel" \
    "/ engine::stator_moment (engine/spring.hpp, engine/stator.hpp) instead"
fi
exit "$bad"
