# Sourced by scripts/reproduce and scripts/test: a project virtualenv with patchsort installed.
# Creates .venv on first use; later runs only re-check the install (fast).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
extras="${PATCHSORT_EXTRAS:-dev}"
python="${PYTHON:-python3}"
if [ ! -x .venv/bin/python ]; then
    echo "setting up .venv (first run only) ..." >&2
    "$python" -m venv .venv
fi
stamp=".venv/.installed-$extras"
if [ ! -f "$stamp" ] || [ pyproject.toml -nt "$stamp" ]; then
    .venv/bin/python -m pip install --quiet --upgrade pip >&2
    .venv/bin/python -m pip install --quiet -e ".[$extras]" >&2
    touch "$stamp"
fi
export PATH="$root/.venv/bin:$PATH"
