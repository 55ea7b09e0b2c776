"""The sweep file: a strict pydantic model (unknown keys, wrong types and impossible values are rejected)
and :class:`SweepError`, the one-line error ``FILE: KEY: PROBLEM`` of every bad sweep input."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
from pydantic import Field, field_validator, model_validator

from weaver_sandbox.core.errors import MAX_QUOTED_CHARS, InputError, one_line
from weaver_sandbox.core.metrics import SUMMARY_KEYS
from weaver_sandbox.core.params import StrictModel

#: Metrics aggregated when the sweep file names none.
DEFAULT_METRICS = ("distance_m", "mean_velocity_mps", "mean_power_w", "cot", "roll_var_rad2", "pitch_var_rad2")
#: Most runs one sweep may expand to.
MAX_RUNS = 200_000
#: Bounds of ``integers`` draws (numpy's 64-bit generator; ``hi`` inclusive, so below the maximum).
INT64_MIN, INT64_MAX = -(2**63), 2**63 - 1

_KEY_RE = re.compile(r"^[A-Za-z0-9_]+(\.[A-Za-z0-9_]+)*$")
Scalar = bool | int | float | str | None  # None: a key the scenario allows to be null
Value = Scalar | list[Scalar]


class SweepError(InputError):
    """Bad sweep input; ``str()`` is one line ``FILE: KEY: PROBLEM``."""


#: Longest problem text and longest key (a run's description) of one sweep error line.
MAX_PROBLEM_CHARS = 600
MAX_KEY_CHARS = 200
#: Longest ``description`` of a sweep file (characters), as for a scenario.
MAX_DESCRIPTION_CHARS = 4000


def fail(path: Path | str, key: str, problem: str) -> SweepError:
    """The :class:`SweepError` ``PATH: KEY: PROBLEM`` (``PATH: PROBLEM`` without a key), every part bounded."""
    return SweepError(one_line(problem, MAX_PROBLEM_CHARS), file=one_line(path, MAX_KEY_CHARS),
                      key=one_line(key, MAX_KEY_CHARS))


class Distribution(StrictModel):
    """One of ``uniform: [lo, hi]``, ``loguniform: [lo, hi]`` (lo > 0), ``integers: [lo, hi]``
    (inclusive) or ``choice: [v1, v2, ...]``."""

    uniform: list[float] | None = Field(None, min_length=2, max_length=2)
    loguniform: list[float] | None = Field(None, min_length=2, max_length=2)
    integers: list[int] | None = Field(None, min_length=2, max_length=2)
    choice: list[Value] | None = Field(None, min_length=1)

    @model_validator(mode="after")
    def _exactly_one(self) -> Distribution:
        given = [k for k in ("uniform", "loguniform", "integers", "choice") if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError("give exactly one of uniform, loguniform, integers, choice"
                             + (f" (got {', '.join(given)})" if given else ""))
        kind = given[0]
        if kind != "choice":
            lo, hi = getattr(self, kind)
            if not lo < hi if kind != "integers" else not lo <= hi:
                raise ValueError(f"{kind}: need lo < hi (got [{lo}, {hi}])")
            if kind == "loguniform" and not lo > 0:
                raise ValueError(f"loguniform: need lo > 0 (got {lo})")
            if kind == "integers" and not (INT64_MIN <= lo and hi < INT64_MAX):
                raise ValueError(f"integers: bounds must lie in [{INT64_MIN}, {INT64_MAX - 1}] (64-bit; "
                                 f"got [{lo}, {hi}])")
            if kind == "uniform" and not math.isfinite(hi - lo):
                raise ValueError(f"uniform: need finite bounds less than 1.7e308 apart (got [{lo}, {hi}])")
        return self

    def sample(self, rng: np.random.Generator):
        if self.uniform is not None:
            lo, hi = self.uniform
            return float(rng.uniform(lo, hi))
        if self.loguniform is not None:
            lo, hi = self.loguniform
            return float(math.exp(rng.uniform(math.log(lo), math.log(hi))))
        if self.integers is not None:
            return int(rng.integers(self.integers[0], self.integers[1], endpoint=True))
        assert self.choice is not None  # _exactly_one: the one left
        return self.choice[int(rng.integers(len(self.choice)))]


class RandomDesign(StrictModel):
    """``count`` points, each key drawn independently from its distribution."""

    count: int = Field(gt=0, le=MAX_RUNS)
    params: dict[str, Distribution] = Field(min_length=1)

    @field_validator("params")
    @classmethod
    def _keys(cls, v: dict) -> dict:
        for key in v:
            _check_key(key)
        return v


class PlotSpec(StrictModel):
    """What the figures show: ``metric`` (default the first of ``metrics``) over swept keys ``x``
    (and ``y`` for a heat map); default the first two numeric swept keys."""

    metric: str | None = None
    x: str | None = None
    y: str | None = None


class SweepFile(StrictModel):
    """A sweep file: base scenario(s), fixed overrides, the design (grid, random), seeds, metrics, plot."""

    name: str | None = Field(None, min_length=1, max_length=80, pattern=r"^[A-Za-z0-9_.\-]+$")
    description: str = Field("", max_length=MAX_DESCRIPTION_CHARS)
    base: str | list[str] = Field(min_length=1)
    set: list[str] = Field(default_factory=list)
    grid: dict[str, list[Value]] = Field(default_factory=dict)
    random: RandomDesign | None = None
    seeds: int = Field(1, ge=1, le=10_000)
    common_seeds: bool = False
    root_seed: int = Field(0, ge=0, le=2**63 - 1)
    metrics: list[str] = Field(default_factory=lambda: list(DEFAULT_METRICS), min_length=1)
    plot: PlotSpec = Field(default_factory=PlotSpec)

    @field_validator("base")
    @classmethod
    def _bases(cls, v):
        bases = [v] if isinstance(v, str) else v
        if any(not b.strip() for b in bases):
            raise ValueError("scenario names must not be empty")
        if len(set(bases)) != len(bases):
            raise ValueError("lists a scenario twice")
        return v

    @field_validator("set")
    @classmethod
    def _overrides(cls, v: list[str]) -> list[str]:
        for text in v:
            key, sep, _ = text.partition("=")
            if not sep:
                raise ValueError(f"{text!r} must look like key.path=value")
            _check_key(key.strip())
        return v

    @field_validator("grid", mode="before")
    @classmethod
    def _finite_grid_values(cls, v):
        """NaN / infinity named as such (the union of value types would report 'must be true or false')."""
        for key, values in (v.items() if isinstance(v, dict) else ()):
            for i, x in enumerate(values if isinstance(values, list) else ()):
                if isinstance(x, float) and not math.isfinite(x):
                    raise ValueError(f"{key}: value {i} must be a finite number (got {x})")
        return v

    @field_validator("grid")
    @classmethod
    def _grid(cls, v: dict) -> dict:
        for key, values in v.items():
            _check_key(key)
            if not values:
                raise ValueError(f"{key}: needs at least one value")
        return v

    @field_validator("metrics")
    @classmethod
    def _metrics(cls, v: list[str]) -> list[str]:
        for name in v:
            if name not in SUMMARY_KEYS:
                raise ValueError(f"unknown metric {name!r} (known: {', '.join(sorted(SUMMARY_KEYS))})")
        if len(set(v)) != len(v):
            raise ValueError("lists a metric twice")
        return v

    @model_validator(mode="after")
    def _consistent(self) -> SweepFile:
        swept = list(self.grid) + (list(self.random.params) if self.random else [])
        dup = {k for k in swept if swept.count(k) > 1}
        if dup:
            raise ValueError(f"key(s) {sorted(dup)} both in grid and random")
        fixed = {t.partition("=")[0].strip() for t in self.set}
        both = fixed & set(swept)
        if both:
            raise ValueError(f"key(s) {sorted(both)} both fixed in set and swept")
        if ("seed" in swept or "seed" in fixed) and self.seeds != 1:
            raise ValueError("seed is given explicitly, so seeds must be 1")
        if self.plot.x is not None and self.plot.x == self.plot.y:
            raise ValueError("plot.x and plot.y must differ")
        for name, key in (("plot.x", self.plot.x), ("plot.y", self.plot.y)):
            if key is not None and key not in swept:
                raise ValueError(f"{name}: {key!r} is not a swept key (swept: {', '.join(swept) or 'none'})")
        if self.plot.metric is not None and self.plot.metric not in self.metrics:
            raise ValueError(f"plot.metric: {self.plot.metric!r} is not in metrics")
        return self

    @property
    def bases(self) -> list[str]:
        return [self.base] if isinstance(self.base, str) else list(self.base)

    @property
    def swept_keys(self) -> list[str]:
        return list(self.grid) + (list(self.random.params) if self.random else [])


def _check_key(key: str) -> None:
    if not _KEY_RE.match(key):
        raise ValueError(f"bad key {one_line(repr(key), MAX_QUOTED_CHARS)} "
                         "(dotted scenario keys like controller.leg_params.omega0_rad_s)")
