# Two commands do everything, each with its own set-up (venv, cmake fix-up, colcon build),
# skipped when nothing changed:  make demo   |   make test
SHELL := /bin/bash
ROOT := $(abspath $(dir $(lastword $(MAKEFILE_LIST))))
ENV := source $(ROOT)/scripts/env.sh &&
PYTEST_ARGS ?=
MYPY := python -m mypy --config-file mypy.ini -p maglev_plant -p maglev_control -p maglev_experiments

.PHONY: setup demo test typecheck bench lint clean

setup:
	@bash $(ROOT)/scripts/setup_env.sh

demo: setup
	@$(ENV) $(ROOT)/bin/maglev demo

test: setup
	@$(ENV) cd $(ROOT) && ruff check --quiet ros_ws/src tests bench && $(MYPY) && python -m pytest -q $(PYTEST_ARGS) tests

typecheck: setup
	@$(ENV) cd $(ROOT) && $(MYPY)

bench: setup
	@$(ENV) cd $(ROOT) && python bench/run_all.py

lint: setup
	@$(ENV) cd $(ROOT) && ruff check ros_ws/src tests bench

clean:
	rm -rf $(ROOT)/ros_ws/build $(ROOT)/ros_ws/install $(ROOT)/ros_ws/log
