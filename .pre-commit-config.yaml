# For contributors: `pip install pre-commit && pre-commit install` runs these before each
# commit, as CI (.ci/run) does on every push.
repos:
  - repo: https://github.com/astral-sh/ruff-pre-commit
    rev: v0.17.8  # the ruff of constraints.txt
    hooks:
      - id: ruff
      - id: ruff-format
  - repo: local
    hooks:
      - id: mypy
        name: mypy (core/, app/)
        entry: .venv/bin/mypy
        language: system
        pass_filenames: false
        files: ^(core|app)/
