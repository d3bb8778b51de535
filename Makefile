# handle-app: `make demo` installs everything and runs the main job on the bundled
# sample session; `make test` installs everything and runs the tests; `make screenshots`
# renews the README's screenshots from the GUI tests' runs.
SAMPLE ?= sessions_sample/tip-to-tip

.PHONY: setup demo test lint screenshots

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

screenshots: setup
	@bash scripts/screenshots
