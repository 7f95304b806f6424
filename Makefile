# Two commands on a fresh machine: `make run` and `make test` (see README).
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
# One BLAS / OpenMP thread per process: the machine has 2 cores that behave like one under
# load, and oversubscribed threads made basis learning ~10x slower.
export OMP_NUM_THREADS := 1
export OPENBLAS_NUM_THREADS := 1
export MKL_NUM_THREADS := 1

.PHONY: run test lint format reproduce reproduce-quick bench clean chromium

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

run: $(STAMP)
	$(BIN)/alts-pin plan --urdf ur5 --via 1.5

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/deptry .

format: $(STAMP)
	$(BIN)/ruff format .
	$(BIN)/ruff check --fix .

# The browser test (tests/test_browser.py) needs Debian's chromium; it skips where this fails.
chromium:
	@command -v chromium >/dev/null || (apt-get update && apt-get install -y --no-install-recommends chromium) || true

test: $(STAMP) lint chromium
	$(BIN)/python -m pytest -q

# The paper's Sec. V (docs/reproduction.md): 3 robots × 15 via times × 30 seeds × 4 methods,
# the two-via tasks and the Γ sweeps, ~2.5 CPU-hours. Unattended and resumable: every finished
# run is in docs/results/*/runs.jsonl; after an interruption `make reproduce` goes on from there.
RESULTS   := docs/results
REPRODUCE := $(BIN)/alts-pin reproduce --quiet
GAMMAS    := 4,5,6,10,15

reproduce: $(STAMP)
	$(REPRODUCE) --robot scara    --out $(RESULTS)/scara
	$(REPRODUCE) --robot planar10 --out $(RESULTS)/planar10
	$(REPRODUCE) --robot ur5      --out $(RESULTS)/ur5
	$(REPRODUCE) --robot scara    --task two-via --out $(RESULTS)/scara-two-via
	$(REPRODUCE) --robot planar10 --task two-via --out $(RESULTS)/planar10-two-via
	$(REPRODUCE) --robot scara    --task two-via --basis-counts $(GAMMAS) --out $(RESULTS)/scara-gamma
	$(REPRODUCE) --robot planar10 --task two-via --basis-counts $(GAMMAS) --out $(RESULTS)/planar10-gamma

# The same with --quick (a few minutes): the numbers docs/reproduction.md shows until the full run.
reproduce-quick: $(STAMP)
	$(REPRODUCE) --quick --robot scara    --out $(RESULTS)/quick/scara
	$(REPRODUCE) --quick --robot planar10 --out $(RESULTS)/quick/planar10
	$(REPRODUCE) --quick --robot ur5      --out $(RESULTS)/quick/ur5
	$(REPRODUCE) --quick --robot scara    --task two-via --out $(RESULTS)/quick/scara-two-via
	$(REPRODUCE) --quick --robot planar10 --task two-via --out $(RESULTS)/quick/planar10-two-via
	$(REPRODUCE) --quick --robot scara    --task two-via --basis-counts $(GAMMAS) --out $(RESULTS)/quick/scara-gamma
	$(REPRODUCE) --quick --robot planar10 --task two-via --basis-counts $(GAMMAS) --out $(RESULTS)/quick/planar10-gamma

bench: $(STAMP)
	$(BIN)/python benchmarks/run.py $(BENCH_ARGS)

clean:
	rm -rf $(VENV) build *.egg-info
