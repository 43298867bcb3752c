# Two commands on a fresh machine: `make demo` and `make test`.
PYTHON ?= python3.11
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
ISOLATE := $(PY) -m snn_nav.isolation --
PYTEST_ARGS ?=

.PHONY: demo test install bench clean

install: $(STAMP)

# Reinstall only when a dependency file changed.
$(STAMP): requirements.txt constraints.txt setup.py setup.cfg package.xml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip==26.3
	$(PY) -m pip install --quiet -c constraints.txt -r requirements.txt
	$(PY) -m pip install --quiet --no-deps --no-build-isolation -e .
	touch $(STAMP)

# S4 on scenario 1 over ROS 2 (paper's trial counts), recorded; isolated where possible.
demo: $(STAMP)
	$(PY) launch_scripts/run_experiment.py --method S4 --scenario 1 --seed 0 \
		--out runs/demo --isolated --record bags/demo.mcap

test: $(STAMP)
	$(ISOLATE) $(PY) -m pytest tests $(PYTEST_ARGS)

clean:
	rm -rf $(VENV) build install log *.egg-info
