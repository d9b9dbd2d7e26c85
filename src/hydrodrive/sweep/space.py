"""The parameter space of a sweep: ``grid``, ``cases``, ``random`` and ``lhs`` (docs/sweeps.md).

A space is the ``[space]`` table of a sweep file (or the same dict from Python)::

    [space.grid]                       # the product of value lists and ranges
    supply.ps = {start = "50 bar", stop = "210 bar", num = 9}
    command.kp = ["200 V/m", "500 V/m"]
    valve.tau = {start = "1 ms", stop = "10 ms", num = 4, scale = "log"}

    [space.cases]                      # explicit cases: rows = [{...}, ...] or csv = "f.csv"
    rows = [{"load.force" = "0 N"}, {"load.force" = "2 kN"}]

    [space.random]                     # or [space.lhs]: n seeded samples of distributions
    n = 200
    seed = 1
    ports.underlap = {dist = "truncnormal", mean = "4.5 um", tol = "1 um", sigmas = 3}

Parts that are given are combined as a product, in the order grid, cases, random/lhs (so a
Monte Carlo runs at every grid point). Values are converted to SI with the key's unit by the
scenario layer (:mod:`hydrodrive.sweep.keys`). The cases come out in a fixed order, case id
0, 1, ...: the same file always gives the same cases (that is what ``--resume`` relies on).
"""

from __future__ import annotations

import csv
import itertools
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hydrodrive.errors import ParameterError
from hydrodrive.sweep.keys import KeyInfo, check_value

__all__ = ["Space", "parse_space"]

_PARTS = ("grid", "cases", "random", "lhs")
_RANGE_KEYS = {"start", "stop", "num", "scale"}
_DISTS = {
    "uniform": ({"low", "high"}, set()),
    "normal": ({"mean", "sigma"}, set()),
    "truncnormal": ({"mean"}, {"sigma", "tol", "sigmas", "low", "high"}),
}
_LEAF = {"start", "stop", "num", "values", "dist", "scale"}
MAX_CASES = 10_000_000


@dataclass
class Space:
    """The resolved space: swept keys (in column order) and the cases (SI values)."""

    keys: list[KeyInfo]
    cases: list[dict[str, Any]] = field(repr=False)

    def __len__(self) -> int:
        return len(self.cases)


def _flatten(table: Any, where: str, skip: tuple[str, ...] = ()) -> dict[str, Any]:
    """``{"supply": {"ps": spec}}`` (TOML dotted keys) -> ``{"supply.ps": spec}``."""
    out: dict[str, Any] = {}

    def walk(node: Any, prefix: str) -> None:
        for k, v in node.items():
            name = f"{prefix}.{k}" if prefix else str(k)
            if not prefix and k in skip:
                continue
            if isinstance(v, dict) and not (set(v) & _LEAF):
                walk(v, name)
            else:
                out[name] = v

    if not isinstance(table, dict):
        raise ParameterError(where, table, "expected a table of key = values")
    walk(table, "")
    return out


def parse_space(space: Any, scenario: Any, base_dir: Path | None = None) -> Space:
    """Resolve a ``[space]`` table against the base scenario.

    Parameters
    ----------
    space : dict
        ``{"grid": {...}, "cases": {...}, "random": {...}, "lhs": {...}}`` (any of them).
    scenario : hydrodrive.scenario.Scenario
        The base scenario (keys are checked against it, units come from it).
    base_dir : pathlib.Path, optional
        Folder of the sweep file (for ``cases.csv``).

    Returns
    -------
    Space

    Raises
    ------
    ParameterError
        Unknown part or key, a range with ``num < 1``, a distribution with σ < 0, a unit that
        does not fit the key, a key swept twice, no cases at all.
    """
    from hydrodrive.sweep.keys import key_info

    if not isinstance(space, dict) or not space:
        raise ParameterError("space", space, "expected a table with one or more of "
                             + ", ".join(f"[space.{p}]" for p in _PARTS))
    for part in space:
        if part not in _PARTS:
            from hydrodrive.scenario.schema import unknown

            raise ParameterError(f"space.{part}", part, unknown("space part", part, _PARTS))
    if "random" in space and "lhs" in space:
        raise ParameterError("space", "random + lhs", "give [space.random] or [space.lhs], "
                             "not both")
    infos: dict[str, KeyInfo] = {}
    seen: dict[str, str] = {}

    def info(name: str, part: str) -> KeyInfo:
        ki = key_info(name, scenario)
        norm = ".".join(map(str, ki.path))
        if norm in seen and seen[norm] != name + part:
            raise ParameterError(f"space.{part}.{name}", name,
                                 f"is swept twice (also as {seen[norm].removesuffix(part)})")
        seen[norm] = name + part
        infos[name] = ki
        return ki

    parts: list[list[dict[str, Any]]] = []
    if "grid" in space:
        parts.append(_grid(space["grid"], info))
    if "cases" in space:
        parts.append(_cases(space["cases"], info, base_dir or Path.cwd()))
    for kind in ("random", "lhs"):
        if kind in space:
            parts.append(_sampled(space[kind], kind, info))
    total = math.prod(len(p) for p in parts)
    if total < 1:
        raise ParameterError("space", "0 cases", "the space holds no case")
    if total > MAX_CASES:
        raise ParameterError("space", f"{total} cases", f"at most {MAX_CASES} cases")
    cases = [dict(itertools.chain.from_iterable(d.items() for d in combo))
             for combo in itertools.product(*parts)]
    _check_anchors(infos, cases[0], scenario)
    return Space(keys=list(infos.values()), cases=cases)


def _check_anchors(infos: dict[str, KeyInfo], first: dict[str, Any], scenario: Any) -> None:
    """Each key with its first value, through the scenario layer: an unknown command or
    simulation key (or a value no case could take) is a sweep-file error, not a case error."""
    from hydrodrive.sweep.keys import Base, override_text

    base = Base.from_scenario(scenario)
    for name in infos:
        try:
            base.load((override_text(name, first[name], infos[name].unit),))
        except ParameterError as exc:
            msg = str(exc).replace(" (from --set)", "")
            raise ParameterError(f"space.{name}", first[name], msg) from None


# ------------------------------------------------------------------------------------ grid
def _grid(table: Any, info: Any) -> list[dict[str, Any]]:
    specs = _flatten(table, "space.grid")
    if not specs:
        raise ParameterError("space.grid", table, "expected at least one key = values")
    axes = []
    for name, spec in specs.items():
        ki = info(name, "grid")
        axes.append([(name, v) for v in _axis(ki, spec, f"space.grid.{name}")])
    return [dict(combo) for combo in itertools.product(*axes)]


def _axis(ki: KeyInfo, spec: Any, where: str) -> list[Any]:
    if isinstance(spec, list):
        if not spec:
            raise ParameterError(where, spec, "expected at least one value")
        return [check_value(ki, v, f"{where}[{i}]") for i, v in enumerate(spec)]
    if isinstance(spec, dict):
        if "values" in spec:
            extra = set(spec) - {"values"}
            if extra:
                raise ParameterError(f"{where}.{sorted(extra)[0]}", spec, "values = [...] "
                                     "takes no other key")
            return _axis(ki, spec["values"], where)
        extra = set(spec) - _RANGE_KEYS
        if extra:
            raise ParameterError(f"{where}.{sorted(extra)[0]}", spec,
                                 "a range has start, stop, num and scale (linear | log)")
        for k in ("start", "stop", "num"):
            if k not in spec:
                raise ParameterError(f"{where}.{k}", spec, "missing: a range needs start, "
                                     "stop and num")
        num = spec["num"]
        if isinstance(num, bool) or not isinstance(num, int) or num < 1:
            raise ParameterError(f"{where}.num", num, "must be an integer >= 1")
        a = check_value(ki, spec["start"], f"{where}.start")
        b = check_value(ki, spec["stop"], f"{where}.stop")
        if isinstance(a, str | bool) or isinstance(b, str | bool):
            raise ParameterError(where, spec, "a range needs numeric start and stop")
        scale = spec.get("scale", "linear")
        if scale == "linear":
            vals = np.linspace(a, b, num)
        elif scale == "log":
            if not (a > 0 and b > 0):
                raise ParameterError(f"{where}.start", spec["start"],
                                     "a log range needs start and stop > 0")
            vals = np.logspace(math.log10(a), math.log10(b), num)
            vals[0], vals[-1] = a, b
        else:
            raise ParameterError(f"{where}.scale", scale, "must be linear or log")
        return [float(v) for v in vals]
    return [check_value(ki, spec, where)]


# ----------------------------------------------------------------------------------- cases
def _cases(table: Any, info: Any, base_dir: Path) -> list[dict[str, Any]]:
    if isinstance(table, list):
        table = {"rows": table}
    if not isinstance(table, dict) or set(table) - {"rows", "csv"} or len(table) != 1:
        raise ParameterError("space.cases", table,
                             'expected rows = [{key = value, ...}, ...] or csv = "cases.csv"')
    if "csv" in table:
        rows = _read_csv(table["csv"], base_dir)
    else:
        rows = table["rows"]
        if not isinstance(rows, list) or not rows or not all(isinstance(r, dict) for r in rows):
            raise ParameterError("space.cases.rows", rows, "expected an array of tables")
        rows = [_flatten(r, f"space.cases.rows[{i}]") for i, r in enumerate(rows)]
    names = list(rows[0])
    out = []
    for i, row in enumerate(rows):
        if list(row) != names and set(row) != set(names):
            raise ParameterError(f"space.cases.rows[{i}]", sorted(row),
                                 f"every case must set the same keys ({', '.join(names)})")
        case = {}
        for name in names:
            ki = info(name, "cases")
            case[name] = check_value(ki, row[name], f"space.cases[{i}].{name}")
        out.append(case)
    return out


def _read_csv(name: Any, base_dir: Path) -> list[dict[str, Any]]:
    """Rows of a cases CSV: a header of keys, optionally with a unit (``supply.ps [bar]``)."""
    if not isinstance(name, str) or not name.strip():
        raise ParameterError("space.cases.csv", name, "expected a file name")
    p = Path(name) if Path(name).is_absolute() else base_dir / name
    try:
        with open(p, newline="", encoding="utf-8") as fh:
            table = list(csv.reader(fh))
    except OSError as exc:
        raise ParameterError("space.cases.csv", str(p), f"cannot be read ({exc.strerror})"
                             ) from None
    table = [r for r in table if r and not r[0].lstrip().startswith("#")]
    if len(table) < 2:
        raise ParameterError("space.cases.csv", str(p), "needs a header and one row or more")
    header = []
    for h in table[0]:
        key, _, unit = h.strip().partition("[")
        header.append((key.strip(), unit.rstrip("] ").strip()))
    rows = []
    for i, r in enumerate(table[1:], start=2):
        if len(r) != len(header):
            raise ParameterError("space.cases.csv", f"{p}, line {i}",
                                 f"has {len(r)} columns, the header {len(header)}")
        row: dict[str, Any] = {}
        for (key, unit), cell in zip(header, r, strict=True):
            cell = cell.strip()
            try:
                num = float(cell)
                row[key] = f"{cell} {unit}" if unit else num
            except ValueError:
                row[key] = cell
        rows.append(row)
    return rows


# --------------------------------------------------------------------------- random / lhs
def _sampled(table: Any, kind: str, info: Any) -> list[dict[str, Any]]:
    where = f"space.{kind}"
    if not isinstance(table, dict):
        raise ParameterError(where, table, "expected a table with n, seed and distributions")
    n = table.get("n")
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ParameterError(f"{where}.n", n, "must be an integer >= 1 (the number of samples)")
    seed = table.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ParameterError(f"{where}.seed", seed, "must be an integer >= 0")
    specs = _flatten(table, where, skip=("n", "seed"))
    if not specs:
        raise ParameterError(where, table, "expected at least one key = {dist = ...}")
    names, ppfs = [], []
    for name, spec in specs.items():
        ki = info(name, kind)
        names.append(name)
        ppfs.append(_distribution(ki, spec, f"{where}.{name}"))
    d = len(names)
    if kind == "lhs":
        from scipy.stats import qmc

        u = qmc.LatinHypercube(d=d, seed=np.random.default_rng(seed)).random(n)
    else:
        u = np.random.default_rng(seed).random((n, d))
    cols = [ppf(u[:, j]) for j, ppf in enumerate(ppfs)]
    return [{name: float(cols[j][i]) for j, name in enumerate(names)} for i in range(n)]


def _distribution(ki: KeyInfo, spec: Any, where: str) -> Any:
    """The inverse CDF [SI] of a distribution table."""
    from scipy import stats

    if not isinstance(spec, dict) or "dist" not in spec:
        raise ParameterError(where, spec, 'expected {dist = "uniform" | "normal" | '
                             '"truncnormal", ...}')
    dist = spec["dist"]
    if dist not in _DISTS:
        from hydrodrive.scenario.schema import unknown

        raise ParameterError(f"{where}.dist", dist, unknown("distribution", dist, list(_DISTS)))
    need, optional = _DISTS[dist]
    keys = set(spec) - {"dist"}
    for k in sorted(need - keys):
        raise ParameterError(f"{where}.{k}", spec, f"missing: {dist} needs "
                             + ", ".join(sorted(need)))
    for k in sorted(keys - need - optional):
        raise ParameterError(f"{where}.{k}", spec[k], f"not a parameter of {dist} (allowed: "
                             + ", ".join(sorted(need | optional)) + ")")

    def q(k: str) -> float:
        x = check_value(ki, spec[k], f"{where}.{k}")
        if isinstance(x, str | bool):
            raise ParameterError(f"{where}.{k}", spec[k], "expected a number")
        return x

    def positive(k: str, x: float, strict: bool = False) -> float:
        if x < 0 or (strict and x == 0):
            raise ParameterError(f"{where}.{k}", spec[k], "must be > 0" if strict else
                                 "must be >= 0 (a standard deviation)", ki.unit)
        return x

    if dist == "uniform":
        lo, hi = q("low"), q("high")
        if not hi >= lo:
            raise ParameterError(f"{where}.high", spec["high"], "must be >= low")
        return lambda u: lo + (hi - lo) * u
    mean = q("mean")
    if dist == "normal":
        sigma = positive("sigma", q("sigma"))
        return lambda u: mean + sigma * stats.norm.ppf(u) if sigma > 0 else np.full(u.shape,
                                                                                     mean)
    # truncnormal: "4.5 um ± 1 um (3σ)" is tol = "1 um", sigmas = 3: σ = tol / sigmas,
    # truncated at mean ± tol; or sigma with low / high (default ± 3σ)
    if "tol" in spec:
        tol = positive("tol", q("tol"))
        sigmas = spec.get("sigmas", 3)
        if isinstance(sigmas, bool) or not isinstance(sigmas, int | float) or sigmas <= 0:
            raise ParameterError(f"{where}.sigmas", sigmas, "must be a number > 0")
        if "sigma" in spec:
            raise ParameterError(f"{where}.sigma", spec["sigma"], "give tol (and sigmas) or "
                                 "sigma, not both")
        sigma = tol / sigmas
        lo, hi = mean - tol, mean + tol
    else:
        if "sigma" not in spec:
            raise ParameterError(f"{where}.sigma", spec, "missing: truncnormal needs sigma "
                                 "(with low / high) or tol (with sigmas)")
        sigma = positive("sigma", q("sigma"))
        lo = q("low") if "low" in spec else mean - 3 * sigma
        hi = q("high") if "high" in spec else mean + 3 * sigma
        if not lo <= mean <= hi:
            raise ParameterError(where, spec, "needs low <= mean <= high")
    if sigma == 0:
        return lambda u: np.full(u.shape, mean)
    a, b = (lo - mean) / sigma, (hi - mean) / sigma
    return lambda u: stats.truncnorm.ppf(u, a, b, loc=mean, scale=sigma)
