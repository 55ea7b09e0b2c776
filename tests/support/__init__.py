"""Plain helpers shared by test files (no tests, no fixtures: those live in tests/conftest.py).

Imported as ``support.<module>``: pyproject.toml puts tests/ on the import path
(``[tool.pytest.ini_options] pythonpath``). A test file imports helpers from here, never from another test file.
"""
