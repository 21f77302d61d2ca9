#!/usr/bin/env bash
# The unit tests that execute no notebook, on Python 3.13 (pyenv's, on the CI machine: the
# newest; 3.12, between it and the README's 3.11, is left out to keep CI within its 20 minutes), less the compiled backend's and the sweep engine's own suites (see below). The committed outputs are made, and nbval runs, on the README's Python (3.11):
# here nbval is off, and so is every test that starts a kernel (the report runner's tests,
# the chapters' short report runs, the README's commands), since those check printed text
# made on 3.11.
#
#   .ci/other_pythons.sh WORK      WORK: a folder for the venvs, caches and logs
#
# For each version: a fresh venv, `pip install -r environment.txt` (a pin that does not
# install on that version fails the run, and pip's message says which), then pytest over
# tests/ and smclab/ (doctests included). Exit status: 0 if every version passes, else 1.
set -uo pipefail

work="${1:?usage: .ci/other_pythons.sh WORK_FOLDER}"
mkdir -p "$work"
work="$(cd "$work" && pwd)"
cd "$(dirname "${BASH_SOURCE[0]}")/.."
start_all=$SECONDS

# What starts a kernel is deselected by .ci/no_kernels.py. The compiled backend's and the
# sweep engine's own suites are left out too: numba compiling every loop kind again, and
# Dask clusters, on each version would take CI past its 20 minutes; the compiled backend
# still runs here (test_law_kernels, test_signals, test_explorer), and both suites run on
# 3.11, on two CPUs.
skip_suites=(--ignore=tests/test_compiled.py --ignore=tests/test_sweep.py)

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
    if ! PYTHONPATH="$PWD/.ci" SMCLAB_CACHE="$work/cache-$version" MPLBACKEND=Agg \
            "$venv/bin/python" -m pytest -q -p no:cacheprovider -p no_kernels -p no:nbval \
            -o addopts="-ra --doctest-modules" "${skip_suites[@]}" tests smclab; then
        status=1
    fi
    echo "::: python $version: $((SECONDS - start)) s"
done
echo "::: other pythons: $((SECONDS - start_all)) s, status $status"
exit $status
