"""The built-in scenarios of the repository's ``scenarios/`` folder, with their descriptions."""

from __future__ import annotations

from weaver_sandbox.config.scenario import ScenarioError, load_scenario, scenario_files


def list_scenarios() -> list[tuple[str, str]]:
    """(name, description) of each built-in scenario in ``scenarios/``, sorted by name. A file that
    does not validate is listed with its error as the description (prefixed ``INVALID:``)."""
    rows = []
    for name, path in scenario_files():
        try:
            rows.append((name, load_scenario(path, import_files=False).description))
        except ScenarioError as exc:
            rows.append((name, f"INVALID: {exc}"))
    return rows
