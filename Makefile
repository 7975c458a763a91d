# ArmPose: every target bootstraps its own virtual environment (.venv) on first use.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-stamp

.PHONY: demo test test-python test-clients bench results proto urdf image clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[dev]'
	touch $(STAMP)

## The main job: server on a free local port, a synthetic gesture sequence through the client.
demo: $(STAMP)
	$(BIN)/armpose demo

## Every test: the Python suite, then the C++ and Go clients against a live server.
test: test-python test-clients

test-python: $(STAMP)
	$(BIN)/python -m pytest -q

test-clients: $(STAMP)
	@if [ -x .ci/test-clients.sh ]; then bash .ci/test-clients.sh; else echo "no client tests"; fi

## Benchmarks (print figures; never asserted).
bench: $(STAMP)
	$(BIN)/python benchmarks/solver.py

## Regenerate docs/RESULTS.md (robustness study, comparison with the iterative baseline,
## real-motion benchmark).
results: $(STAMP)
	$(BIN)/armpose eval all --out docs/results --page docs/RESULTS.md
	$(BIN)/python benchmarks/real_motion.py --markdown docs/results/real_motion.md --page docs/RESULTS.md

## Regenerate generated files.
proto: $(STAMP)
	$(BIN)/python tools/gen_proto.py

## The server image (deploy/Dockerfile); skips with a message where no container engine answers.
image:
	bash .ci/build-image.sh armpose:0.1.0

urdf: $(STAMP)
	$(BIN)/armpose model urdf > models/human_arm.urdf

clean:
	rm -rf $(VENV) build .pytest_cache .hypothesis
