# One-command set-up and runs on a machine with only Python 3.11 and make.
PYTHON ?= python3.11
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
OUT    ?= report

.PHONY: setup report report-quick test test-slow test-all docs docs-quick docs-check benchmark clean

$(STAMP): pyproject.toml requirements.lock
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip==26.3
	$(BIN)/pip install --quiet -r requirements.lock
	$(BIN)/pip install --quiet --no-deps -e .
	touch $(STAMP)

setup: $(STAMP)

report: $(STAMP)
	MPLBACKEND=Agg $(BIN)/dribble report --out $(OUT)

report-quick: $(STAMP)
	MPLBACKEND=Agg $(BIN)/dribble report --quick --out $(OUT)

# The fast tier (every module, a few minutes); the slow tier; both. CI runs
# all of them (.ci/run), the slow tier on the quick report it builds once.
test: $(STAMP)
	MPLBACKEND=Agg $(BIN)/python -m pytest -m "not slow and not docs"

test-slow: $(STAMP)
	MPLBACKEND=Agg $(BIN)/python -m pytest -m "slow and not docs"

test-all: test test-slow

# The documentation site (docs/, Sphinx), offline, warnings as errors; the
# quick build executes only the fast tutorials (1-3), as the quick report.
DOCS_OUT  ?= docs/_build/html
DOCS_OPTS ?= -W --keep-going -q

docs: $(STAMP)
	MPLBACKEND=Agg $(BIN)/python -m sphinx -b html $(DOCS_OPTS) docs $(DOCS_OUT)

docs-quick: $(STAMP)
	DOCS_QUICK=1 MPLBACKEND=Agg $(BIN)/python -m sphinx -b html $(DOCS_OPTS) docs $(DOCS_OUT)

# The full site, then the checks of tests/test_docs.py on it (CI).
docs-check: docs
	DOCS_SITE=$(DOCS_OUT) MPLBACKEND=Agg $(BIN)/python -m pytest -m docs tests/test_docs.py

benchmark: $(STAMP)
	$(BIN)/dribble benchmark
	$(BIN)/dribble benchmark --map
	$(BIN)/dribble benchmark --optimize
	$(BIN)/dribble benchmark --simulate
	$(BIN)/dribble benchmark --region 100

clean:
	rm -rf $(VENV) $(OUT) .pytest_cache docs/_build docs/api/packages docs/api/generated docs/auto_tutorials docs/sg_execution_times.rst
