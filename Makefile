# Two commands do all the set-up from a fresh clone:
#   make book   build the HTML book from the committed cache (book/_build/html... see README)
#   make test   run the test suite (what CI runs, via .ci/run)
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python

$(VENV)/.installed: requirements.txt pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -r requirements.txt
	$(PY) -m pip install --quiet --no-deps -e .
	$(PY) -m ipykernel install --sys-prefix --name python3 --display-name "Python 3 (frontal)" >/dev/null
	touch $@

.PHONY: install book test bench reproduce clean
install: $(VENV)/.installed

book: $(VENV)/.installed
	# --all: Sphinx would otherwise skip chapters whose notebook is unchanged although
	# frontal/ or data/ changed (neither Sphinx nor jupyter-cache sees those)
	$(VENV)/bin/jupyter-book build --all . --builder html

test: $(VENV)/.installed
	# the book from the committed caches: every chapter executed as a reader's kernel runs
	# it (a cell that raises fails the build); the browser test then reads this build
	$(VENV)/bin/jupyter-book build --all . --builder html
	# the suite on both cores, each test file in one worker (its module fixtures built once)
	FRONTAL_BOOK_HTML=$(CURDIR)/_build/html $(PY) -m pytest -q -n 2 --dist loadfile

bench: $(VENV)/.installed
	$(PY) benchmarks/bench_core.py

reproduce: $(VENV)/.installed
	$(PY) -m frontal reproduce --recompute

clean:
	rm -rf _build book/_build
