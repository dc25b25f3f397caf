# Two commands for a new user (see README.md):
#   make repro   set everything up, then regenerate every result with `dvc repro`
#   make test    set everything up, then run the test suite
# Both install exactly the versions in requirements.lock into .venv; nothing else is needed.

VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: setup system-deps browser-deps vega repro pull test bench plots params exp-show clean-venv

setup: $(STAMP) system-deps vega

$(STAMP): requirements.lock pyproject.toml
	python3 -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -r requirements.lock
	$(PY) -m pip install --quiet --no-deps -e .
	touch $(STAMP)

# Mesa's EGL lets MiniWorld render without a screen (PYGLET_HEADLESS=true).
system-deps:
	@bash scripts/system-deps.sh

# The tests also open the DVC plots page in Debian's headless Chromium (Playwright drives it).
browser-deps:
	@bash scripts/system-deps.sh --browser

# Vega for the offline DVC plots pages, from the npm registry, once, into .cache/vega/.
vega:
	@bash scripts/vega.sh

params: setup
	$(PY) -m pipeline.config

# A dvc.lock cut short by a kill while DVC rewrote it is repaired first (pipeline/lockfile.py).
repro: setup
	$(PY) -m pipeline.lockfile
	PATH="$(abspath $(VENV))/bin:$$PATH" PYGLET_HEADLESS=true $(VENV)/bin/dvc repro

# The cached outputs of the committed dvc.lock from the `storage` remote (.dvc/config; README).
pull: setup
	$(VENV)/bin/dvc pull

# Two pytest-xdist workers, one file each at a time (--dist loadfile): the end-to-end file's module
# fixture (the smoke `dvc repro`) is built once, in one worker, while the other runs the unit tests.
test: setup browser-deps
	PATH="$(abspath $(VENV))/bin:$$PATH" PYGLET_HEADLESS=true $(PY) -m pytest -q -n 2 --dist loadfile --durations=15

bench: setup
	PATH="$(abspath $(VENV))/bin:$$PATH" PYGLET_HEADLESS=true $(PY) benchmarks/run_all.py

# Every DVC plot on one offline page: dvc_plots/index.html (Vega from .cache/vega, no CDN).
plots: setup
	DVC="$(abspath $(VENV))/bin/dvc" bash scripts/plots.sh

# `dvc exp show` with only the headline columns (hundreds otherwise: every run's training log):
# Table 1 averages, success rates and claims, the USV success rates, and the budgets.
EXP_KEEP := ^(claims_|table1_average_steps|success_rate|expert_success|.*_(IL|RL|BC)\.success$$|train\.(seeds|frames_per_unit|samples_per_unit|drl\.lr|bc\.lr)$$|splits\.num_train_targets$$|usv\.seeds$$)
exp-show: setup
	$(VENV)/bin/dvc exp show --drop '.*' --keep '$(EXP_KEEP)' $(ARGS)

clean-venv:
	rm -rf $(VENV)
