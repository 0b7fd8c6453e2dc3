"""The sustained climb and descent of an aircraft, measured on JSBSim: a profile's
``[climb_table]``, its fast lookup and its TOML text.

The table holds, on a grid of altitude (MSL), calibrated airspeed and bank, the steepest
flight-path angles JSBSim trims the aircraft in (a steady, coordinated, climbing or
descending turn): ``max_climb`` with the throttle at most the profile's ``max_throttle``,
``max_descent`` with the throttle at idle. They are what the aircraft can *sustain* there;
the specific excess power at full throttle is ``V_true * sin(max_climb)``. Where JSBSim
cannot hold level flight at full throttle (above the ceiling, or faster than the top
speed at that altitude) ``max_climb`` is negative. :mod:`fdm_bridge.climb_measure` measures it,
``dnfsim climb-table`` writes it into the profile file.

:meth:`ClimbTable.limits` runs at every guidance step: trilinear interpolation on plain
floats, clamped to the grid (a few microseconds).
"""

from __future__ import annotations

import math
from bisect import bisect_right
from dataclasses import dataclass, field
from typing import Any

import tomli_w

from fdm_bridge.errors import ProfileError
from nav.tomlcheck import Table, is_number, toml_text

SECTION = "climb_table"
HEADER = (
    "[climb_table]            # measured on JSBSim by `dnfsim climb-table --aircraft NAME`: "
    "do not edit by hand"
)


def _locate(points: tuple[float, ...], x: float) -> tuple[int, float]:
    """Index ``i`` and weight ``t`` with ``x ~ (1 - t) points[i] + t points[i + 1]``, clamped
    to the ends (a single point: ``(0, 0.0)``)."""
    n = len(points)
    if n == 1 or x <= points[0]:
        return 0, 0.0
    if x >= points[-1]:
        return n - 2, 1.0
    i = bisect_right(points, x) - 1
    return i, (x - points[i]) / (points[i + 1] - points[i])


def _trilinear(
    grid: tuple[float, ...],
    corners: tuple[int, int, int, int],
    weights: tuple[float, float, float, float],
    db: int,
    tb: float,
) -> float:
    """A flat grid's value between four (altitude, airspeed) corners (their ``weights``),
    each between its bank point and the next (``db`` on, weight ``tb``)."""
    i, j, k, m = corners
    w00, w01, w10, w11 = weights
    ub = 1.0 - tb
    return (
        w00 * (ub * grid[i] + tb * grid[i + db])
        + w01 * (ub * grid[j] + tb * grid[j + db])
        + w10 * (ub * grid[k] + tb * grid[k + db])
        + w11 * (ub * grid[m] + tb * grid[m + db])
    )


def _strictly_increasing(values: tuple[float, ...]) -> bool:
    return all(b > a for a, b in zip(values, values[1:], strict=False))


@dataclass(frozen=True)
class ClimbTable:
    """Sustained flight-path angles on an (altitude, calibrated airspeed, bank) grid.

    Attributes
    ----------
    altitude_m, calibrated_airspeed_mps, bank_rad
        The grid axes, strictly increasing (bank from 0: the table is symmetric in bank).
    max_climb_rad, max_descent_rad
        ``[altitude][airspeed][bank]``: the steepest sustained climb at ``max_throttle``
        and the steepest sustained descent at idle, both positive in the normal case
        (``max_climb_rad`` < 0 where the aircraft cannot hold level flight).
    true_airspeed_mps
        ``[altitude][airspeed]``: the true airspeed of each grid point.
    max_throttle
        The throttle command the climb was measured at.
    untrimmed
        ``(altitude, airspeed, bank)`` indices of the points JSBSim could not trim at any
        flight-path angle; their values are copied from the next faster airspeed (or the
        next smaller bank) so that the lookup stays continuous.
    note
        How and with what the table was measured.
    """

    altitude_m: tuple[float, ...]
    calibrated_airspeed_mps: tuple[float, ...]
    bank_rad: tuple[float, ...]
    max_climb_rad: tuple[tuple[tuple[float, ...], ...], ...]
    max_descent_rad: tuple[tuple[tuple[float, ...], ...], ...]
    true_airspeed_mps: tuple[tuple[float, ...], ...]
    max_throttle: float
    untrimmed: tuple[tuple[int, int, int], ...] = ()
    note: str = ""
    _flat: tuple = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        na, ns, nb = len(self.altitude_m), len(self.calibrated_airspeed_mps), len(self.bank_rad)
        order = [(a, s, b) for a in range(na) for s in range(ns) for b in range(nb)]
        climb = tuple(self.max_climb_rad[a][s][b] for a, s, b in order)
        descent = tuple(self.max_descent_rad[a][s][b] for a, s, b in order)
        # what limits() reads, unpacked at once: the axes, the flat grids ([altitude]
        # [airspeed][bank] order) and the index strides (0 along a one-point axis)
        fast = (
            self.altitude_m,
            self.calibrated_airspeed_mps,
            self.bank_rad,
            climb,
            descent,
            ns * nb,
            nb,
            ns * nb if na > 1 else 0,
            nb if ns > 1 else 0,
            1 if nb > 1 else 0,
        )
        object.__setattr__(self, "_flat", fast)

    # -- lookups (plain floats: these run at every guidance step) ----------------------
    def limits(
        self, calibrated_airspeed_mps: float, bank_rad: float, altitude_m: float
    ) -> tuple[float, float]:
        """``(max_descent_rad, max_climb_rad)`` at this airspeed, bank (either sign) and
        altitude: trilinear interpolation, clamped to the grid (outside the altitude band,
        the band's edge: see :attr:`altitude_band_m`).

        Written out corner by corner on plain floats (3-4 us here; a loop over the corners
        took 8.7 us)."""
        alt, spd, bnk, climb, descent, sa, ss, da, ds, db = self._flat
        ia, ta = _locate(alt, altitude_m)
        i_s, ts = _locate(spd, calibrated_airspeed_mps)
        ib, tb = _locate(bnk, abs(bank_rad))
        i = ia * sa + i_s * ss + ib
        ua, us = 1.0 - ta, 1.0 - ts
        corners = (i, i + ds, i + da, i + da + ds)  # the four (altitude, airspeed) corners
        weights = (ua * us, ua * ts, ta * us, ta * ts)
        down = _trilinear(descent, corners, weights, db, tb)
        return down, _trilinear(climb, corners, weights, db, tb)

    def max_climb_rad_at(
        self, calibrated_airspeed_mps: float, bank_rad: float, altitude_m: float
    ) -> float:
        """The steepest sustained climb at full throttle (negative: it must descend)."""
        return self.limits(calibrated_airspeed_mps, bank_rad, altitude_m)[1]

    def true_airspeed_at(self, calibrated_airspeed_mps: float, altitude_m: float) -> float:
        """True airspeed of a calibrated airspeed at an altitude (interpolated, clamped)."""
        ia, ta = _locate(self.altitude_m, altitude_m)
        i_s, ts = _locate(self.calibrated_airspeed_mps, calibrated_airspeed_mps)
        tas = self.true_airspeed_mps
        na, ns = len(self.altitude_m), len(self.calibrated_airspeed_mps)
        a1, s1 = min(ia + 1, na - 1), min(i_s + 1, ns - 1)
        low = tas[ia][i_s] + ts * (tas[ia][s1] - tas[ia][i_s])
        high = tas[a1][i_s] + ts * (tas[a1][s1] - tas[a1][i_s])
        scale = calibrated_airspeed_mps / (
            self.calibrated_airspeed_mps[i_s]
            + ts * (self.calibrated_airspeed_mps[s1] - self.calibrated_airspeed_mps[i_s])
        )  # outside the speed grid: the same TAS / CAS ratio as at its edge
        return (low + ta * (high - low)) * scale

    def specific_excess_power_mps(
        self, calibrated_airspeed_mps: float, bank_rad: float, altitude_m: float
    ) -> float:
        """Climb rate at full throttle, ``V_true * sin(max_climb)`` (m/s; negative: sink)."""
        climb = self.max_climb_rad_at(calibrated_airspeed_mps, bank_rad, altitude_m)
        return self.true_airspeed_at(calibrated_airspeed_mps, altitude_m) * math.sin(climb)

    def airspeed_for_climb(
        self, gamma_rad: float, bank_rad: float, altitude_m: float
    ) -> float | None:
        """The highest calibrated airspeed of the grid's range at which ``gamma_rad`` is
        sustained at full throttle (the speed a full-throttle climb settles at when the
        speed is traded for the climb), ``None`` if it is sustained nowhere.

        Scans the speed axis (then bisects the last interval): not for the hot path."""
        speeds = self.calibrated_airspeed_mps
        margins = [self.max_climb_rad_at(s, bank_rad, altitude_m) - gamma_rad for s in speeds]
        if not any(m >= 0.0 for m in margins):
            return None
        k = max(i for i, m in enumerate(margins) if m >= 0.0)
        if k == len(speeds) - 1:
            return speeds[-1]
        lo, hi = speeds[k], speeds[k + 1]
        for _ in range(40):
            mid = 0.5 * (lo + hi)
            if self.max_climb_rad_at(mid, bank_rad, altitude_m) >= gamma_rad:
                lo = mid
            else:
                hi = mid
        return lo

    @property
    def altitude_band_m(self) -> tuple[float, float]:
        """The altitudes the table was measured at: outside, :meth:`limits` is clamped."""
        return self.altitude_m[0], self.altitude_m[-1]

    @property
    def airspeed_band_mps(self) -> tuple[float, float]:
        """The calibrated airspeeds the table was measured at."""
        return self.calibrated_airspeed_mps[0], self.calibrated_airspeed_mps[-1]

    # -- the profile file --------------------------------------------------------------
    def to_toml(self) -> str:
        """The ``[climb_table]`` section text (degrees in the file, one line per altitude
        and airspeed, a comment naming each)."""
        deg = math.degrees

        def numbers(values) -> str:
            return ", ".join(f"{x:.6g}" for x in values)

        def grid(name: str, values, comment: str) -> list[str]:
            lines = [f"{name} = [  # {comment}"]
            for a, h in enumerate(self.altitude_m):
                lines.append(f"  [  # {h:g} m")
                for s, cas in enumerate(self.calibrated_airspeed_mps):
                    row = numbers(deg(x) for x in values[a][s])
                    lines.append(f"    [{row}],  # {cas:.4g} m/s")
                lines.append("  ],")
            lines.append("]")
            return lines

        lines = [
            HEADER,
            f"note = {_quote(self.note)}",
            f"max_throttle = {self.max_throttle!r}    # the throttle max_climb was measured at",
            f"altitude_m = [{numbers(self.altitude_m)}]    # MSL; outside: clamped",
            f"calibrated_airspeed_mps = [{numbers(self.calibrated_airspeed_mps)}]",
            f"bank_deg = [{numbers(deg(b) for b in self.bank_rad)}]",
        ]
        lines += grid(
            "max_climb_deg",
            self.max_climb_rad,
            "[altitude][airspeed][bank]: steepest sustained climb at max_throttle",
        )
        lines += grid(
            "max_descent_deg",
            self.max_descent_rad,
            "[altitude][airspeed][bank]: steepest sustained descent at idle (positive)",
        )
        lines.append("true_airspeed_mps = [  # [altitude][airspeed]")
        for a, h in enumerate(self.altitude_m):
            lines.append(f"  [{numbers(self.true_airspeed_mps[a])}],  # {h:g} m")
        lines.append("]")
        untrimmed = ", ".join(f"[{a}, {s}, {b}]" for a, s, b in self.untrimmed)
        lines.append(
            f"untrimmed = [{untrimmed}]  # [altitude, airspeed, bank] indices the aircraft "
            "could not fly (values copied from a neighbour)"
        )
        return "\n".join(lines) + "\n"


def _quote(text: str) -> str:
    """``text`` as a TOML string (control characters escaped: a note may hold any text)."""
    return tomli_w.dumps({"s": text}).removeprefix("s = ").rstrip("\n")


_KEYS = (
    "note",
    "max_throttle",
    "altitude_m",
    "calibrated_airspeed_mps",
    "bank_deg",
    "max_climb_deg",
    "max_descent_deg",
    "true_airspeed_mps",
    "untrimmed",
)


def _axis(table: Table, key: str) -> tuple[float, ...]:
    values = table.require(key)
    if not (isinstance(values, list) and values and all(map(is_number, values))):
        raise table.got(key, "a non-empty array of numbers", values)
    out = tuple(float(x) for x in values)
    if not all(math.isfinite(x) for x in out) or not _strictly_increasing(out):
        raise table.fail(key, f"must be finite and strictly increasing, got {toml_text(values)}")
    return out


def _grid(table: Table, key: str, shape: tuple[int, ...]) -> tuple:
    def build(value: Any, dims: tuple[int, ...], path: str) -> Any:
        if not dims:
            if not is_number(value) or not math.isfinite(value):
                raise table.got(path, "a finite number", value)
            return float(value)
        if not isinstance(value, list):
            raise table.got(path, f"an array of {dims[0]}", value)
        if len(value) != dims[0]:
            raise table.fail(path, f"must have {dims[0]} entries, got {len(value)}")
        return tuple(build(x, dims[1:], f"{path}.{i}") for i, x in enumerate(value))

    return build(table.require(key), shape, key)


def from_toml(data: Any, where: str) -> ClimbTable:
    """Validate a parsed ``[climb_table]`` (``where``: the file, for messages).

    Raises
    ------
    ProfileError
        A missing or unknown key, a malformed axis or a grid of the wrong shape.
    """
    table = Table(where, SECTION, data, _KEYS, ProfileError, required=_KEYS)
    note = table.string("note", empty=True)
    throttle = table.number("max_throttle", within="(0, 1]")
    alt = _axis(table, "altitude_m")
    cas = _axis(table, "calibrated_airspeed_mps")
    bank = _axis(table, "bank_deg")
    if bank[0] < 0.0 or bank[-1] >= 90.0:
        raise table.fail("bank_deg", f"must lie in [0, 90), got {toml_text(list(bank))}")
    if cas[0] <= 0.0:
        raise table.fail("calibrated_airspeed_mps", "must be > 0")
    shape = (len(alt), len(cas), len(bank))
    climb = _grid(table, "max_climb_deg", shape)
    descent = _grid(table, "max_descent_deg", shape)
    tas = _grid(table, "true_airspeed_mps", shape[:2])
    untrimmed = table.require("untrimmed")
    if not isinstance(untrimmed, list) or not all(
        isinstance(ix, list)
        and len(ix) == 3
        and all(
            isinstance(i, int) and not isinstance(i, bool) and 0 <= i < n
            for i, n in zip(ix, shape, strict=True)
        )
        for ix in untrimmed
    ):
        raise table.got("untrimmed", "an array of [altitude, airspeed, bank] indices", untrimmed)
    rad = math.radians

    def to_rad(grid: tuple) -> tuple:
        return tuple(tuple(tuple(rad(x) for x in row) for row in layer) for layer in grid)

    return ClimbTable(
        altitude_m=alt,
        calibrated_airspeed_mps=cas,
        bank_rad=tuple(rad(b) for b in bank),
        max_climb_rad=to_rad(climb),
        max_descent_rad=to_rad(descent),
        true_airspeed_mps=tas,
        max_throttle=throttle,
        untrimmed=tuple(tuple(ix) for ix in untrimmed),
        note=note,
    )


def remove_section(text: str) -> str:
    """``text`` (a profile file) without its ``[climb_table]`` section."""
    return replace_section(text, "").rstrip("\n") + "\n"


def replace_section(text: str, section: str) -> str:
    """``text`` (a profile file) with its ``[climb_table]`` section replaced by ``section``
    (appended at the end if it has none); every other line, comments included, is kept.

    The section runs from its header line to the next table header (a line starting with
    ``[`` after optional blanks, outside the section's own multi-line arrays) or the end.
    """
    lines = text.splitlines(keepends=True)
    start = next(
        (i for i, line in enumerate(lines) if line.lstrip().startswith(f"[{SECTION}]")), None
    )
    if start is None:
        body = text if text.endswith("\n") or not text else text + "\n"
        return body + "\n" + section
    end, depth = len(lines), 0
    for i in range(start + 1, len(lines)):
        code = lines[i].split("#", 1)[0]
        if depth == 0 and code.lstrip().startswith("[") and "=" not in code:
            end = i
            break
        depth += code.count("[") - code.count("]")
    tail = "".join(lines[end:])
    return "".join(lines[:start]) + section + ("\n" + tail if tail else "")
