"""The JSBSim aircraft as a vehicle of the one loop (:mod:`nav.loop`), and :func:`fly`.

Every ``1 / guidance_rate_hz`` seconds: read the aircraft, let the sensors corrupt what the
law sees (:mod:`nav.sensors`), evaluate the law (eq. 4 by default, :mod:`nav.law`) on
``[p / metres_per_unit, bank, gamma, course]``, translate the command
(:class:`fdm_bridge.guidance.Guidance`), write the references; the inner loop inside JSBSim
flies them between guidance steps, in the scenario's air (steady wind from the trimmed
start, Milspec turbulence switched on after it, 1-cosine gusts started at the first
guidance sample at or after their start time). Each sample is packed flat (the sample
schema's layout, :data:`fdm_bridge.samples.SAMPLE_FIELDS`, JSBSim units); once per
``observer_period_s`` of simulated time the pending samples become one SI block, which an
observer receives and the result's arrays are made of. Statuses, clearances and the finish
line use the true state.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from operator import itemgetter

import numpy as np

from fdm_bridge.aircraft import Aircraft
from fdm_bridge.flight_result import FlightResult
from fdm_bridge.guidance import Guidance
from fdm_bridge.profile import AircraftProfile
from fdm_bridge.samples import (
    ATTRS,
    COL,
    EXACT,
    FLOAT32_COLUMNS,
    RECORD_TO_SI,
    SAMPLE,
    SAMPLE_FIELDS,
    SAMPLE_TO_SI,
    sample_indices,
)
from fdm_bridge.setup import Setup, guidance_period, guidance_settings
from nav import Scenario
from nav.environment import derive_seed
from nav.law import Law, law_name
from nav.loop import run, samples
from nav.monitor import FinishMonitor, path_clearances
from nav.safe_law import SafeLaw, measured_premise

P_NED = slice(COL["north_m"], COL["down_m"] + 1)  # the NED position's columns of a sample
# the vehicle reads these as runs of consecutive record columns (north, east, down; v_north,
# v_east; aileron, elevator, rudder): the schema keeps them so
assert all(
    (i := sample_indices(attr)) == list(range(i[0], i[0] + len(i)))  # type: ignore[index]
    for attr in ("p_ned_m", "v_ned_mps", "surfaces")
)
assert list(range(len(SAMPLE_FIELDS))[P_NED]) == sample_indices("p_ned_m")
_SATURATED = 1e-9  # a command this close to its limit is saturated
CLEARANCE_ROWS = 8192  # clearances(): rows at a time
_FULL = 1.0 - _SATURATED  # a surface command at +-1

FlightObserver = Callable[[np.ndarray], None]


def clearances(
    scenario: Scenario, mpu: float, p_ned_m: np.ndarray, previous: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Clearances (units) of the guidance steps ending at the rows of ``p_ned_m`` (N, 3):
    :func:`nav.monitor.path_clearances` of the positions in units (``previous``: the sample
    before the first row, m). Bit for bit the numbers the loop decides collisions on.

    In blocks of :data:`CLEARANCE_ROWS` rows (the same element-wise arithmetic): a whole
    7200 s flight at once held 25 MB of temporaries at the flight's end, its memory peak."""
    geometry, inv = scenario.workspace.chord_geometry(), 1.0 / mpu
    rows = len(p_ned_m)
    obstacles, boundary = np.empty((rows, len(geometry[1]))), np.empty(rows)
    for lo in range(0, rows, CLEARANCE_ROWS):
        before = previous if lo == 0 else p_ned_m[lo - 1 : lo]
        obstacles[lo : lo + CLEARANCE_ROWS], boundary[lo : lo + CLEARANCE_ROWS] = path_clearances(
            geometry,
            p_ned_m[lo : lo + CLEARANCE_ROWS] * inv,
            None if before is None else before * inv,
        )
    return obstacles, boundary


def fly(
    scenario: Scenario,
    profile: AircraftProfile,
    observer: FlightObserver | None = None,
    aircraft: Aircraft | None = None,
    law: Law | None = None,
    observer_period_s: float = 1.0,
    setup: Setup | None = None,
) -> FlightResult:
    """Fly ``scenario`` on ``profile`` through the one loop (:func:`nav.loop.run`) with the
    JSBSim aircraft as its vehicle; returns the :class:`FlightResult`.

    Parameters
    ----------
    observer : called with each new block of samples, an ``(k, len(SAMPLE_FIELDS))`` SI
        array in :data:`SAMPLE_FIELDS` order: once per ``observer_period_s`` of simulated
        time and with the last ones when the flight ends, also when it ends in an exception
        (a streaming log keeps everything flown). :func:`clearances` and :func:`flight_row`
        turn a block's rows into ``{FlightResult attribute: value}`` rows.
    aircraft : an :class:`Aircraft` of ``profile`` to reuse (a new one otherwise).
    law : the law (default: the set-up's law made for this aircraft's ``vehicle``).
    setup : the case's resolved set-up (default: :meth:`Setup.of` ``scenario`` on
        ``profile``).

    Statuses (:mod:`nav.monitor`): ``arrived`` / ``captured`` (the finish line: the first
    entry into the capture sphere, aligned or not; the flight goes on until it leaves the
    sphere again, at most ``flight.fly_past_s``), ``collision`` (an obstacle),
    ``boundary`` (left the world), ``ground`` (h_agl <= 0, weight on wheels or gear load),
    ``stall`` (alpha above the profile's max_alpha), ``upset`` (n_z outside the profile's
    [min_load_factor, max_load_factor] or |bank| beyond its upset_bank), ``diverged``
    (non-finite state), ``timeout``. A failure after the capture is the flight's status
    (the capture stays in the summary).

    Raises
    ------
    TrimError, FlightModelError, LawError
        The start cannot be trimmed, JSBSim failed, or the law failed (a non-finite state
        is not an error: it ends the flight ``diverged``).
    """
    if setup is None:
        setup = Setup.of(scenario, profile)
    if law is None:
        law = setup.make_law()
    own = aircraft is None
    ac = Aircraft(profile) if own else aircraft
    store = SampleStore()
    try:
        ac.start(setup.initial_condition)
        start_note, autopilot = ac.start_note, ac.autopilot
        env = scenario.environment
        if env.has_turbulence:
            seed = env.turbulence_seed or derive_seed(scenario.seed, "turbulence")
            ac.start_turbulence(env.turbulence_severity, env.turbulence_wind_20ft_mps, seed)
        steps, period = guidance_period(scenario, ac.dt_s)
        n_max = samples(setup.duration, 1.0 / period)
        store.reserve(n_max + 1, turbulence=env.has_turbulence)
        vehicle = JSBSimVehicle(setup, ac, steps, store, observer, observer_period_s, law)
        monitor = FinishMonitor(setup.finish, scenario.target_ned, scenario.target_azimuth,
                                scenario.workspace.chord_geometry(), setup.duration)  # fmt: skip
        sensors = setup.sensors(period)
        try:
            run(vehicle, law, monitor, sensors, n_max)
        finally:
            vehicle.emit()  # the rest, also when the flight ends in an exception
    finally:
        if own:
            ac.close()
    result = _to_result(setup, monitor.status, monitor.detail, store, start_note, autopilot)
    return dataclasses.replace(
        result,
        law_name=law_name(law, scenario.law),
        safety_measured=measured_premise(law, result.n, result.sensed if sensors else None),
    )


class JSBSimVehicle:
    """The JSBSim aircraft as a vehicle of the one loop: its recorded state, the guidance
    adapter and the inner loop's references, its own failures (ground, stall, upset).

    Each sample is packed flat (:data:`SAMPLE_FIELDS`, JSBSim units) into a list; once per
    ``observer_period_s`` of simulated time the pending samples become one SI block in
    ``store`` (and go to ``observer``). The methods are closures over hoisted locals, not
    attribute look-ups: this is the hot path of every JSBSim flight (the loop around JSBSim's
    steps was 12 % of a c172p flight before).
    """

    def __init__(self, setup: Setup, ac: Aircraft, steps: int, store: SampleStore,
                 observer: FlightObserver | None, observer_period_s: float,
                 law: Law | None = None):  # fmt: skip
        scenario, profile, mpu = setup.scenario, setup.profile, setup.metres_per_unit
        env = profile.envelope
        period = steps * ac.dt_s
        translate = Guidance(guidance_settings(setup, period)).translate
        unobserved: list[np.ndarray] = []  # blocks kept, not yet handed to the observer
        block = max(1, round(observer_period_s / period))  # samples per observer call
        max_alpha, bank_limit = env.max_alpha_rad, env.upset_bank_rad
        nz_min, nz_max = env.min_load_factor, env.max_load_factor
        max_throttle = profile.actuators.max_throttle
        gusts = list(scenario.environment.gusts)
        h_ref = setup.geo_reference.h_m
        c, si = COL, RECORD_TO_SI
        i_t, i_agl, i_wow, i_gear = c["t_s"], c["h_agl_m"], c["weight_on_wheels"], c["gear_force_n"]
        i_alpha, i_nz, i_phi, i_gamma = (c["alpha_rad"], c["load_factor"], c["phi_rad"],
                                         c["gamma_rad"])  # fmt: skip
        i_chi, i_psi, i_n, i_vn = c["course_rad"], c["psi_rad"], c["north_m"], c["v_north_mps"]
        i_tas, i_cas, i_ail = c["airspeed_mps"], c["calibrated_airspeed_mps"], c["aileron"]
        i_thr = c["throttle"]
        i_time = _FROM_SAMPLE["t"]  # the sample's time (SI as sampled)
        tas_si, cas_si, v_si = float(si[i_tas]), float(si[i_cas]), float(si[i_vn])
        gear_sign = math.copysign(1.0, si[i_gear])  # the SI gear force is positive on the ground
        record, set_refs, run_steps = ac.raw_record, ac.set_references, ac.run
        pending: list = []  # flat samples of the current block (a list extends fastest)
        width = len(SAMPLE_FIELDS)
        block_len = block * width
        inv_mpu, isfinite, sqrt = 1.0 / mpu, math.isfinite, math.sqrt
        sim_hz = 1.0 / ac.dt_s
        safe = law if isinstance(law, SafeLaw) else None  # its flag: read only when it is on
        rec: list = []  # the sample's record
        refs = None  # the references written at the sample
        self.divergence = ""

        def emit() -> None:
            n = len(pending) - len(pending) % width  # a sample cut short by Ctrl-C is dropped
            if n:
                rows = np.fromiter(pending, dtype=float, count=n).reshape(-1, width)
                if store.n:  # a Ctrl-C after the store kept the block, before pending was
                    # cleared: the flight's last emit() must not keep (and log) it twice
                    rows = rows[rows[:, i_time] > store.column(i_time)[-1]]
                if len(rows):
                    block = store.append(rows * SAMPLE_TO_SI)
                    if observer is not None:
                        unobserved.append(block)
            del pending[:]
            while unobserved:  # one at a time: a Ctrl-C inside the observer loses no other block
                observer(unobserved.pop(0))

        def sample(i: int):
            nonlocal rec
            rec = record()
            rec[i_t] = t = round(rec[i_t] * sim_hz) / sim_hz  # JSBSim's sum of steps, unrounded
            if not isfinite(sum(rec)):
                self.divergence = f"non-finite aircraft state at t = {t:.2f} s"
                return None
            while gusts and gusts[0].start_s <= t + 1e-9:
                g = gusts.pop(0)
                ac.start_gust(g.ramp_s, g.hold_s, g.decay_s, g.magnitude_mps, g.direction,
                              g.frame)  # fmt: skip
            n = (
                rec[i_n] * inv_mpu,
                rec[i_n + 1] * inv_mpu,
                rec[i_n + 2] * inv_mpu,
                rec[i_phi],
                rec[i_gamma],
                rec[i_chi],
            )
            return t, n, rec[i_tas] * tas_si

        def command(t, n, cmd, seen) -> None:
            nonlocal pending, refs
            v_n, v_e = rec[i_vn] * v_si, rec[i_vn + 1] * v_si
            cas = rec[i_cas] * cas_si
            # the AirState fields as floats (building the tuple cost 0.8 us a sample)
            r = refs = translate(
                cmd, seen[5], rec[i_psi], seen[4], seen[3], seen[6],
                rec[i_tas] * tas_si / (1.0 if cas < 1.0 else cas), sqrt(v_n * v_n + v_e * v_e),
                h_ref - seen[2] * mpu,
            )  # fmt: skip
            throttle = rec[i_thr]
            pending += rec
            pending += cmd
            pending += r
            pending.append(throttle >= max_throttle - _SATURATED or throttle <= _SATURATED)
            a, e, r_ = abs(rec[i_ail]), abs(rec[i_ail + 1]), abs(rec[i_ail + 2])
            pending.append(a >= _FULL or e >= _FULL or r_ >= _FULL)  # max(map(abs, ..)): 0.7 us
            pending.append(safe is not None and safe.last_overridden)
            pending += seen
            if len(pending) >= block_len:
                emit()

        def failure(t):
            if rec[i_agl] <= 0.0 or rec[i_wow] > 0.5 or rec[i_gear] * gear_sign > 0.0:
                return "ground", f"ground contact at t = {t:.2f} s"
            if rec[i_alpha] > max_alpha:
                return "stall", f"alpha {math.degrees(rec[i_alpha]):.1f} deg at t = {t:.2f} s"
            nz, bank = rec[i_nz], rec[i_phi]
            if not nz_min <= nz <= nz_max or abs(bank) > bank_limit:
                return "upset", (
                    f"n_z {nz:.2f} g, bank {math.degrees(bank):.0f} deg at t = {t:.2f} s"
                )  # fmt: skip
            return None

        def advance(t) -> None:
            r = refs
            set_refs(r[0], r[1], r[2], r[3], False)
            run_steps(steps)

        self.sample, self.command, self.failure, self.advance = sample, command, failure, advance
        self.emit = emit

    @staticmethod
    def done(t, n) -> bool:
        return False


# FlightResult attribute -> index (1-D) or indices (2-D) of its sample columns
_FROM_SAMPLE: dict[str, int | list[int]] = {attr: sample_indices(attr) for attr in ATTRS}
_FLAGS = sample_indices("flags")  # kept as bool
_TURBULENCE = sample_indices("turbulence_ned_mps")  # kept when the flight has turbulence
_UNKEPT = [i for i, c in enumerate(SAMPLE) if not c.attr]  # the failure checks' only

# the same, as (attribute, getter of its value from a sample row) for flight_row: a slice
# of the row for a 2-D attribute (its columns are consecutive: SampleStore.column's views)
_ROW_GETTERS = tuple(
    (attr, itemgetter(i if isinstance(i, int) else slice(i[0], i[-1] + 1)))
    for attr, i in _FROM_SAMPLE.items()
    if attr != "t"
)
assert all(isinstance(i, int) or i == list(range(i[0], i[-1] + 1)) for i in _FROM_SAMPLE.values())


def flight_row(sample, clear_obs, clear_bound) -> dict:
    """One guidance sample (a row of an observer's block, and its :func:`clearances`) as
    ``{FlightResult attribute: value}``, the row a log streams."""
    row = {attr: get(sample) for attr, get in _ROW_GETTERS}
    row["clearance_obstacles"] = clear_obs
    row["clearance_boundary"] = clear_bound
    return row


class SampleStore:
    """The samples of one flight, packed: :data:`fdm_bridge.samples.EXACT_FIELDS` in float64,
    the flags as bool, the rest in float32, in arrays reserved for the whole flight at its
    start (only the rows written become resident memory); the result's arrays are views of
    them. Not kept: the failure checks' columns (not in the result) and, in a flight without
    turbulence, the turbulence (zeros: :meth:`column` gives zeros that take no memory until
    written)."""

    def __init__(self) -> None:
        self.n = 0
        self.reserve(0)

    def reserve(self, rows: int, turbulence: bool = True) -> None:
        self._turbulence = turbulence
        skip = {*_UNKEPT, *_FLAGS, *([] if turbulence else _TURBULENCE)}
        self._f32 = [i for i in FLOAT32_COLUMNS if i not in skip]
        self._exact = np.empty((rows, len(EXACT)))
        self._bulk = np.empty((rows, len(self._f32)), dtype=np.float32)
        self._flags = np.empty((rows, len(_FLAGS)), dtype=bool)
        self.n = 0

    def append(self, block: np.ndarray) -> np.ndarray:
        """Keep an SI block of samples; returns it with the float32 columns rounded as they
        are kept (what observers see is what the result holds)."""
        assert self._turbulence or not block[:, _TURBULENCE].any()
        rows = slice(self.n, self.n + len(block))
        self._exact[rows] = block[:, EXACT]
        self._bulk[rows] = block[:, self._f32]
        self._flags[rows] = block[:, _FLAGS]  # 0 / 1
        block[:, self._f32] = self._bulk[rows]
        self.n = rows.stop
        return block

    def column(self, columns: int | list[int] | slice) -> np.ndarray:
        """A view of one sample column, or of consecutive ones (never a copy; the zeros of a
        column not kept)."""
        if isinstance(columns, slice):
            columns = list(range(len(SAMPLE_FIELDS)))[columns]
        first = columns if isinstance(columns, int) else columns[0]
        if first in EXACT:
            buffer, where = self._exact, EXACT
        elif first in _FLAGS:
            buffer, where = self._flags, _FLAGS
        elif first in self._f32:
            buffer, where = self._bulk, self._f32
        else:  # not kept: np.zeros is calloc, no resident memory until written
            shape = self.n if isinstance(columns, int) else (self.n, len(columns))
            return np.zeros(shape, dtype=np.float32)
        i = where.index(first)
        if isinstance(columns, int):
            return buffer[: self.n, i]
        assert [where.index(c) for c in columns] == list(range(i, i + len(columns)))
        return buffer[: self.n, i : i + len(columns)]


def _to_result(setup: Setup, status, detail, store: SampleStore, start_note,
               autopilot) -> FlightResult:  # fmt: skip
    p_ned_m = store.column(P_NED)
    clear_obs, clear_bound = clearances(setup.scenario, setup.metres_per_unit, p_ned_m)
    return FlightResult(
        scenario=setup.scenario,
        profile=setup.profile,
        metres_per_unit=setup.metres_per_unit,
        status=status,
        detail=detail,
        **{attr: store.column(i) for attr, i in _FROM_SAMPLE.items()},
        clearance_obstacles=clear_obs,
        clearance_boundary=clear_bound,
        start_note=start_note,
        autopilot=autopilot,
        finish=setup.finish,
        setup=setup,
    )
