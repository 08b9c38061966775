# agwo_planner: every target does its own set-up on a fresh machine.
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
OUT ?= out
# Folder of ChrismasTerrain.tif (the real DEM of the Christmas scenario); an AGWO_DATA_DIR
# set in the environment wins.
DATA_DIR ?= $(abspath ../shared/data)

.PHONY: all install demo test lint bench results clean

all: test

$(STAMP): setup.py package.xml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[ros,test,bench,dask]'
	touch $(STAMP)

install: $(STAMP)

demo: $(STAMP)
	$(BIN)/agwo demo --out $(OUT)
	$(BIN)/agwo ros-demo

test: $(STAMP)
	$(BIN)/python -m pytest -q test

# ament_flake8 and ament_pep257 with the project's settings (what CI checks), copyright headers
lint: $(STAMP)
	$(BIN)/python -m pytest -q test/test_flake8.py test/test_pep257.py test/test_copyright.py

bench: $(STAMP)
	$(BIN)/python scripts/bench_optimizer_speed.py

# Benchmarks (functions, Table 5 on both scenarios, speed) -> docs/RESULTS.md, docs/figures/,
# docs/data/*.json; about 15 minutes on 2 cores.
results: $(STAMP)
	AGWO_DATA_DIR="$${AGWO_DATA_DIR:-$(DATA_DIR)}" $(BIN)/python scripts/make_results.py

clean:
	rm -rf $(VENV) $(OUT) build install log *.egg-info
