# Sourced by scripts/reproduce and scripts/test: a project virtualenv with patchsort installed.
# Creates .venv on first use and installs the locked versions (requirements/lock.txt, as pip
# constraints); later runs only re-check that pyproject and the lock are unchanged (fast).
# PATCHSORT_LATEST=1 (scripts/test --latest) uses .venv-latest instead, upgraded on every run
# to the newest versions pyproject allows (requirements/holds.txt still holds), so that drift
# is found on purpose, not by a newcomer.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
extras="${PATCHSORT_EXTRAS:-dev}"
python="${PYTHON:-python3}"
if [ "${PATCHSORT_LATEST:-0}" = 1 ]; then
    venv=.venv-latest pins=requirements/holds.txt
else
    venv=.venv pins=requirements/lock.txt
fi
if [ ! -x "$venv/bin/python" ]; then
    echo "setting up $venv (first run only) ..." >&2
    "$python" -m venv "$venv"
fi
stamp="$venv/.installed-$extras"
if [ "$venv" = .venv-latest ]; then
    echo "upgrading $venv to the newest allowed versions ..." >&2
    "$venv/bin/python" -m pip install --quiet --upgrade pip >&2
    "$venv/bin/python" -m pip install --quiet --upgrade --upgrade-strategy eager -c "$pins" \
        -e ".[$extras]" >&2
    "$venv/bin/python" -m pip list --format=freeze > "$venv/versions.txt"
elif [ ! -f "$stamp" ] || [ pyproject.toml -nt "$stamp" ] || [ "$pins" -nt "$stamp" ]; then
    echo "installing the locked versions into $venv ..." >&2
    "$venv/bin/python" -m pip install --quiet -c "$pins" pip >&2
    "$venv/bin/python" -m pip install --quiet -c "$pins" -e ".[$extras]" >&2
    touch "$stamp"
fi
export PATH="$root/$venv/bin:$PATH"
