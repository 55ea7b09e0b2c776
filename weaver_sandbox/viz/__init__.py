"""The visual package: every module that makes a figure (matplotlib is imported here and nowhere else).

Orchestration layer: it reads run results, study outputs and the numpy core; nothing below it imports it."""
