# shellcheck shell=bash
# Sourced by .ci/run and bench/run_all.sh: find_loopmap_data NAME exports
# LOOPMAP_DATA, the folder of the real datasets (docs/DESIGN.md §8), or says
# it cannot and returns 1. A LOOPMAP_DATA already set wins; otherwise the
# datasets are looked for where this project's machines keep them: beside
# the checkout, then /work/shared/data. The programs themselves have no
# fallback (tests/testing/real_data.h), so this is the one place that guesses.
find_loopmap_data() {
  local name=$1
  local repo
  repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
  if [[ -z "${LOOPMAP_DATA:-}" ]]; then
    local candidate
    for candidate in "$repo/../shared/data" /work/shared/data; do
      if [[ -d "$candidate" ]]; then
        LOOPMAP_DATA="$(cd "$candidate" && pwd)"
        break
      fi
    done
  fi
  if [[ ! -d "${LOOPMAP_DATA:-}" ]]; then
    echo "$name: no evaluation datasets; set LOOPMAP_DATA to their folder (docs/DESIGN.md §8)" >&2
    return 1
  fi
  export LOOPMAP_DATA
}
