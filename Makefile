# Each target sets up its own virtual environment, so a fresh machine needs
# nothing but Python 3.10+ and network access to PyPI.
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: demo test test-all bench venv clean

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

venv: $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/samara solve cases/seed001/acer_palmatum_printed.yaml
	@echo
	$(VENV)/bin/samara solve cases/seed001/acer_palmatum.yaml
	@echo
	$(VENV)/bin/samara solve cases/decelerator/test6.yaml
	@echo
	$(VENV)/bin/samara roots cases/spinning_airplane/model_a_tail3.yaml
	@echo
	$(VENV)/bin/samara kinematics cases/seed002/rabault_double_wing_seed_drop_example_trajectory.csv --mass "2.16 g"
	@echo
	@echo "samara is installed in $(VENV)/bin: run '. $(VENV)/bin/activate' (or call $(VENV)/bin/samara)"
	@echo "to use the README's examples; 'samara --help' lists the commands."

test: $(STAMP)
	$(PY) -m pytest -q

test-all: $(STAMP)
	$(PY) -m pytest -q -m ""

bench: $(STAMP)
	$(PY) benchmarks/startup.py --markdown
	$(PY) benchmarks/solve_seed001.py --markdown
	$(PY) benchmarks/solve_decelerator.py --markdown
	$(PY) benchmarks/continuation.py
	$(PY) benchmarks/sensitivity.py --markdown
	$(PY) benchmarks/sweep.py
	$(PY) benchmarks/optimize.py
	$(PY) benchmarks/simulate.py

clean:
	rm -rf $(VENV) build *.egg-info
