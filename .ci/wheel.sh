#!/usr/bin/env bash
# The package as a user gets it: build the wheel, check it installs exactly one top-level package
# (sb3_hgat), install it in a fresh venv and run the README's commands in a folder outside the
# checkout (train, evaluate, tune with 2 trials, curriculum), at tiny budgets.
set -euo pipefail
cd "$(dirname "$0")/.."
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT  # its venv is 1.4 GB: fourteen CI runs filled this disk's /tmp
python -m build --wheel --outdir "$work/dist" . >/dev/null
wheel=$(ls "$work"/dist/*.whl)
python - "$wheel" <<'PY'
import sys, zipfile
names = zipfile.ZipFile(sys.argv[1]).namelist()
top = sorted({n.split("/")[0] for n in names if not n.split("/")[0].endswith((".dist-info", ".data"))})
assert top == ["sb3_hgat"], f"the wheel's top-level names are {top}, not only sb3_hgat"
for sub in ("sb3_hgat/envs/navigation.py", "sb3_hgat/tune/cli.py"):
    assert sub in names, f"the wheel lacks {sub}"
print(f"wheel: one top-level package, sb3_hgat ({len(names)} files)")
PY
python -m venv "$work/venv"
"$work/venv/bin/pip" install -q torch==2.13.0
"$work/venv/bin/pip" install -q "$wheel[tune]"
cd "$work"
export PATH="$work/venv/bin:$PATH"
python -c "import sb3_hgat, sys; assert 'site-packages' in sb3_hgat.__file__, sb3_hgat.__file__"
tiny=(--n-envs 2 --eval-episodes 4 --eval-freq 300)
sb3-hgat train --timesteps 600 "${tiny[@]}" --out run --no-progress-bar
sb3-hgat evaluate run/model.zip --episodes 4
sb3-hgat tune --task navigation --n-agents 3 --n-trials 2 --timesteps 300 --n-evaluations 1 --eval-episodes 2 \
  --storage study.db --study-name smoke
sb3-hgat tune report --storage study.db --study-name smoke --out report
sb3-hgat curriculum --task navigation --stages 2,3 --timesteps-per-stage 300 --eval-freq 300 --eval-episodes 2 \
  --out curriculum --no-progress-bar --no-compare
echo "wheel: the README's commands ran in $work (removed on exit)"
