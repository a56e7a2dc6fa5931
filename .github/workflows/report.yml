# Regenerate the report and the documentation site in continuous integration.
# Copy this file into your own repository's .github/workflows/ to rebuild the
# report on every push; the report and the site are kept as artifacts.
name: report

on:
  push:
  pull_request:
  workflow_dispatch:

jobs:
  report:
    runs-on: ubuntu-latest
    timeout-minutes: 120
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: "3.11"
      # `make setup` builds .venv from the pinned requirements.lock.
      - name: Set up
        run: make setup PYTHON=python3.11
      - name: Tests (fast tier)
        run: make test
      - name: Report
        run: make report
      - name: Documentation site
        run: make docs
      - name: Keep the report
        uses: actions/upload-artifact@v4
        with:
          name: report
          path: report/
      - name: Keep the site
        uses: actions/upload-artifact@v4
        with:
          name: site
          path: docs/_build/html/
