# Regenerates the paper's Tables 3 and 4 and fails when a value drifts from the published one.
name: paper
on:
  push:
  pull_request:
  workflow_dispatch:
jobs:
  paper:
    runs-on: ubuntu-latest
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: "3.11"
      - name: Test suite
        run: make test
      - name: Regenerate Tables 3 and 4 and check them against the paper
        run: make paper-check
      - name: Upload the result files and the printed tables
        if: always()
        uses: actions/upload-artifact@v4
        with:
          name: paper-results
          path: results/
