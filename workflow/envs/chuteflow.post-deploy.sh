#!/usr/bin/env bash
# Run by Snakemake, inside the new conda environment, right after it creates the environment of
# chuteflow.yaml: install chuteflow itself from this checkout (editable, so engine and analysis
# edits need no rebuild; no dependencies: they are pinned in chuteflow.yaml).
# For a local workflow $0 is this file in the checkout; otherwise (a workflow used as a remote
# module) Snakemake runs a temporary copy, and the checkout is the working directory.
set -euo pipefail
repo="$(cd "$(dirname "$0")/../.." && pwd)"
[[ -f "$repo/pyproject.toml" ]] || repo="$PWD"
[[ -f "$repo/pyproject.toml" ]] || { echo "chuteflow.post-deploy.sh: no pyproject.toml in $repo" >&2; exit 1; }
python -m pip install --no-deps --no-build-isolation -e "$repo"
