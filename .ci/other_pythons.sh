#!/usr/bin/env bash
# The core of the unit tests, and the doctests, on Python 3.13 (pyenv's, on the CI machine:
# the newest; 3.12, between it and the README's 3.11, is left out to keep CI within its 20
# minutes). The committed outputs are made, and nbval and the whole suite run, on the
# README's Python (3.11); here nbval is off.
#
#   .ci/other_pythons.sh WORK      WORK: a folder for the venvs, caches and logs
#
# For each version: a fresh venv, `pip install -r environment.txt` (a pin that does not
# install on that version fails the run, and pip's message says which), then pytest over
# the modules below and smclab/ (doctests). Exit status: 0 if every version passes, else 1.
set -uo pipefail

work="${1:?usage: .ci/other_pythons.sh WORK_FOLDER}"
mkdir -p "$work"
work="$(cd "$work" && pwd)"
cd "$(dirname "${BASH_SOURCE[0]}")/.."
start_all=$SECONDS

# The doctests (every module of smclab imported) and the test modules of the package's
# core: packaging, data, models, canonical form, laws, simulator (numpy and compiled),
# sensors, metrics, robustness. The chapters' tests, the report machinery, the sweep
# engine and nbval run on 3.11 (the committed outputs are made there); on each further
# version they would take CI past its 20 minutes.
core=(test_install.py test_imports.py test_data.py test_gains.py test_models.py
      test_normal_form.py test_laws.py test_law_kernels.py test_simulate.py test_single_run.py
      test_signals.py test_sensors.py test_metrics.py test_stable.py test_robustness.py
      test_design_maps.py)

status=0
for version in 3.13; do
    python=$(ls -d /root/.pyenv/versions/"$version".*/bin/python 2>/dev/null | sort -V | tail -n 1)
    if [[ -z "$python" ]]; then
        echo "::: python $version: not installed under /root/.pyenv/versions"; status=1; continue
    fi
    venv="$work/venv-$version" start=$SECONDS
    echo "::: python $version ($python)"
    rm -rf "$venv"
    "$python" -m venv "$venv" || { status=1; continue; }
    if ! "$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r environment.txt \
            > "$work/pip-$version.log" 2>&1; then
        echo "::: python $version: pip install -r environment.txt failed:"; grep -v "^WARNING: Location" "$work/pip-$version.log" | tail -n 20
        status=1; continue
    fi
    echo "::: python $version: installed in $((SECONDS - start)) s"
    # addopts replaced: the same options without nbval; the plugin above deselects the rest.
    if ! SMCLAB_CACHE="$work/cache-$version" MPLBACKEND=Agg \
            "$venv/bin/python" -m pytest -q -p no:cacheprovider -p no:nbval \
            -o addopts="-ra --doctest-modules" "${core[@]/#/tests/}" smclab; then
        status=1
    fi
    echo "::: python $version: $((SECONDS - start)) s"
done
echo "::: other pythons: $((SECONDS - start_all)) s, status $status"
exit $status
