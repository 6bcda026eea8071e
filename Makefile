# Every target sets up .venv first (Python >= 3.11 as $(PYTHON)), so each one
# works on a fresh clone.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed-stamp

.PHONY: venv derive check-derive audit test test-fast lint format bench bench-smoke reproduce clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e ".[dev]"
	touch $(STAMP)

venv: $(STAMP)

## Regenerate generated/ and derivation/out/ from derivation/models/ (and the paper audit).
## The code generation runs in a second process while the audit's algebra runs.
derive: $(STAMP)
	$(PY) -m motoride.derivation.audit --generate

## Audit the paper's printed formulas: derivation/out/paper_audit.{md,json}.
audit: $(STAMP)
	$(PY) -m motoride.derivation.audit

## Fail if `make derive` would change or add a file that git tracks.
check-derive: derive
	@git diff --exit-code --stat -- generated derivation/out || \
		(echo "make derive changed committed files: commit its output" >&2; exit 1)
	@test -z "$$(git status --porcelain --untracked-files=all -- generated derivation/out)" || \
		(git status --short -- generated derivation/out; \
		 echo "make derive wrote files that are not committed" >&2; exit 1)

# The tests run on one worker per core, at most TEST_WORKERS (pytest-xdist; each worker
# one BLAS thread).  A file's tests stay on one worker, so that its module fixtures are
# built once.  `make test TEST_WORKERS=1` runs them on one worker.
TEST_WORKERS ?= 4
XDIST := -n auto --maxprocesses=$(TEST_WORKERS) --dist loadfile

## Run the test suite (includes the notebooks and a fresh non-editable install).
test: $(STAMP)
	$(PY) -m pytest $(XDIST)

## The quick loop: everything but the tests marked slow.
test-fast: $(STAMP)
	$(PY) -m pytest $(XDIST) -m "not slow"

lint: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .

format: $(STAMP)
	$(VENV)/bin/ruff format .

## Speed benchmarks against peers and baselines; writes benchmarks/results.md.
bench: $(STAMP)
	$(PY) benchmarks/run.py

## Every benchmark at a small size, nothing written (CI: the benchmarks keep working).
bench-smoke: $(STAMP)
	$(PY) benchmarks/run.py --smoke > /dev/null

## The paper's castor-angle study: tables, figures and report in results/.
reproduce: $(STAMP)
	$(VENV)/bin/motoride reproduce --out results

clean:
	rm -rf $(VENV) results .pytest_cache .ruff_cache .hypothesis
