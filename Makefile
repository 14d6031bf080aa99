# Two commands do everything, each with its own set-up (venv, cmake fix-up, colcon build),
# skipped when nothing changed:  make demo   |   make test
SHELL := /bin/bash
ROOT := $(abspath $(dir $(lastword $(MAKEFILE_LIST))))
ENV := source $(ROOT)/scripts/env.sh &&
PYTEST_ARGS ?=

.PHONY: setup demo test bench lint clean

setup:
	@bash $(ROOT)/scripts/setup_env.sh

demo: setup
	@$(ENV) $(ROOT)/bin/maglev demo

test: setup
	@$(ENV) cd $(ROOT) && ruff check --quiet ros_ws/src tests bench && python -m pytest -q $(PYTEST_ARGS) tests

bench: setup
	@$(ENV) cd $(ROOT) && python bench/run_all.py

lint: setup
	@$(ENV) cd $(ROOT) && ruff check ros_ws/src tests bench

clean:
	rm -rf $(ROOT)/ros_ws/build $(ROOT)/ros_ws/install $(ROOT)/ros_ws/log
