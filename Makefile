# handle-app: `make demo` installs everything and runs the main job on the bundled
# sample session; `make test` installs everything and runs the tests.
SAMPLE ?= sessions_sample/tip-to-tip

.PHONY: setup demo test lint

setup:
	@bash scripts/setup

demo: setup
	.venv/bin/handle-app process --overwrite $(SAMPLE)

test: setup
	.venv/bin/python -m pytest

lint: setup
	.venv/bin/ruff check .
	.venv/bin/ruff format --check .
	.venv/bin/mypy
	.venv/bin/lint-imports
