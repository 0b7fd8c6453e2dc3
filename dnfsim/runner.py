"""One run of one model on one scenario, with its outputs: the layer the CLI and batches call.

Models, the rungs of the assumption ladder (the one registry, :mod:`dnfsim.models`):
``kinematic`` (the paper's model), and for an aircraft ``envelope:AIRCRAFT``,
``reduced:AIRCRAFT`` (point masses through the guidance adapter) and ``jsbsim:AIRCRAFT``
(the JSBSim flight), each beside its kinematic twin; ``ladder=True`` flies every rung of
the aircraft at once. AIRCRAFT is a profile name or a ``.toml`` path. The case's set-up
(:class:`fdm_bridge.setup.Setup`) is resolved once here and handed to every model.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

import nav
from dnfsim import interrupt, outputs
from dnfsim.compare import closed_loop_summary
from dnfsim.compare.feasibility import feasibility_warning, reference_feasibility
from dnfsim.compare.optimality import with_optimality
from dnfsim.jsonio import write_json
from dnfsim.ladder import ladder_summary
from dnfsim.log.channels import MODELS, result_arrays
from dnfsim.log.live import LiveOptions
from dnfsim.log.proc import BackgroundRunLog, open_log
from dnfsim.log.writer import RunLog
from dnfsim.models import FLIGHT_KINDS, MODELS_HELP
from dnfsim.models.envelope import fly_envelope
from dnfsim.models.jsbsim import fly_jsbsim
from dnfsim.models.kinematic import fly_kinematic
from dnfsim.models.reduced import fly_reduced
from dnfsim.terrain import reference_terrain_warning, terrain_warnings
from fdm_bridge import AircraftProfile, load_profile
from fdm_bridge.flight_result import FlightResult
from fdm_bridge.setup import Setup
from nav.law import make_law

Log = RunLog | BackgroundRunLog
TRACK = "track.json"
TRACK_POINTS = 400
Progress = Callable[[str, float, float], None]
"""``progress(model, t, duration)``: simulated time flown so far, s."""
Warn = Callable[[str], None]


@dataclass(frozen=True)
class ModelName:
    """A parsed model name: ``kind`` (``kinematic``, ``jsbsim``) and the aircraft."""

    kind: str
    aircraft: str | None = None

    @classmethod
    def parse(cls, model: str) -> ModelName:
        kind, sep, aircraft = model.partition(":")
        if model == "kinematic":
            return cls("kinematic")
        if sep and kind in FLIGHT_KINDS and aircraft:  # the registry's (dnfsim.models)
            return cls(kind, aircraft)
        raise nav.InputError(f"model: unknown model {model!r} (expected {MODELS_HELP})")


@dataclass
class RunResults:
    """Everything one :func:`run_case` computed: the twins, the rungs flown (by kind) and
    the main flight (the model asked for)."""

    kinematic: nav.KinematicResult
    drift: nav.KinematicResult | None = None
    rungs: dict[str, FlightResult] = dataclasses.field(default_factory=dict)
    flight: FlightResult | None = None
    warnings: list[str] = dataclasses.field(default_factory=list)

    def tracks(self) -> dict[str, list[list[float]]]:
        """Each model's path, workspace units, decimated to at most :data:`TRACK_POINTS`
        points (the last one kept): what a batch report draws without the run's log."""
        out = {}
        for result in (self.kinematic, self.drift, *self.rungs.values()):
            if result is None:
                continue
            p = result.n[:, :3]
            step = max(1, -(-len(p) // TRACK_POINTS))
            keep = np.r_[np.arange(0, len(p), step), len(p) - 1] if len(p) else []
            out[result.model] = np.round(p[np.unique(keep)], 4).tolist()
        return out

    def summary(self) -> dict:
        if self.flight is None:  # the same shape as a flight's: the kinematic section
            out = {"scenario": self.kinematic.scenario.name, "kinematic": self.kinematic.summary()}
        else:
            out = closed_loop_summary(self.kinematic, self.flight, self.drift)
            for kind, rung in self.rungs.items():
                if rung is not self.flight:
                    out[kind] = rung.summary()
            if len(self.rungs) == len(FLIGHT_KINDS):
                out["ladder"] = ladder_summary(self.kinematic, list(self.rungs.values()))
        out = with_optimality(out, self.kinematic, self.drift, self.rungs)
        return out | {"warnings": list(self.warnings)}


def run_case(
    scenario: nav.Scenario,
    model: str,
    out_dir: str | Path,
    *,
    log: bool = True,
    log_every: int = 1,
    figures: bool = False,
    profile: AircraftProfile | None = None,
    law: str | None = None,
    force: bool = False,
    progress: Progress | None = None,
    warn: Warn | None = None,
    ladder: bool = False,
    live: LiveOptions | None = None,
) -> dict:
    """Run ``model`` on ``scenario``, write ``out_dir/summary.json`` (and ``run.mcap``).

    Parameters
    ----------
    scenario : the scenario (already validated).
    model : ``"kinematic"`` or ``"jsbsim:AIRCRAFT"`` (a profile name or a .toml path).
    out_dir : created if missing.
    log : stream the samples of every model to ``run.mcap``.
    log_every : log every N-th sample (and always the last).
    figures : draw the PNG figures too.
    profile : the aircraft profile to fly instead of loading the model's (e.g. with a
        batch's overrides of profile keys).
    law : the law to fly instead of the scenario's ``control.law``: a built-in name or the
        user's ``FILE.py:OBJECT`` (:mod:`nav.law`).
    force : write into a folder that holds files dnfsim did not write
        (:func:`dnfsim.outputs.prepare`; its own earlier outputs are always replaced).
    progress : told the simulated time of the flight once per simulated second.
    warn : told each pre-flight warning as soon as it is known (they are also in the
        summary's ``warnings``).
    ladder : fly every rung of the model's aircraft (envelope, reduced and JSBSim) and add
        the ``ladder`` section (:func:`dnfsim.ladder.ladder_summary`).
    live : also serve the run to Foxglove over WebSocket, paced (:mod:`dnfsim.log.live`);
        needs ``log``. After the run the server keeps serving until
        :func:`dnfsim.log.live.serve_until_interrupted` (or the process's end) stops it.

    Returns
    -------
    The summary dict written to ``summary.json``. For a JSBSim model it has the sections
    ``kinematic``, ``jsbsim`` and ``comparison`` (and ``kinematic_drift`` and
    ``comparison_drift`` in steady wind).
    """
    name = ModelName.parse(model)
    if name.aircraft is not None and profile is None:
        profile = load_profile(name.aircraft)
    if ladder and profile is None:
        raise nav.InputError("--ladder: the ladder climbs to an aircraft: give one (run)")
    if live is not None and not log:
        raise nav.InputError("--live: needs the log (drop --no-log)")
    out = Path(out_dir)
    kinds = FLIGHT_KINDS if ladder else () if name.kind == "kinematic" else (name.kind,)
    plan = _Plan(scenario, profile, law or scenario.law, progress, warn, kinds)
    outputs.prepare(out, force)
    written = [out / "summary.json"]
    if log:
        written.append(out / "run.mcap")
        with open_log(
            out / "run.mcap",
            scenario,
            parameters=plan.parameters(model),
            aircraft_profile=profile.text if profile else None,
            decimation=log_every,
            live=live,
            twins=plan.twins(),
            models=plan.models(),
        ) as rl:
            summary: dict | None = None
            try:
                results = plan.run(rl)
                summary = results.summary()
                rl.finish(summary)
            except BaseException as err:  # Ctrl-C: summary.json as the log has it, exit 130
                if interrupt.interrupted(err):
                    _write_interrupted(out, rl, written, summary)
                raise
    else:
        results = plan.run(None)
        summary = results.summary()
    write_json(out / "summary.json", summary)
    written.append(write_json(out / TRACK, results.tracks(), indent=False))
    if figures:
        with interrupt.held():  # matplotlib's code cannot take a Ctrl-C at any bytecode
            from dnfsim.plots.data import frozen_heap

            drawing = _Drawing.of(results, summary)
            del results  # the full runs: the figures draw decimated copies
            with frozen_heap():
                written += drawing.draw(out)
    outputs.record(out, written)
    return summary


def _write_interrupted(out: Path, run_log: Log, written: list[Path], summary: dict | None) -> None:
    """After Ctrl-C in a run: finish the log (every model not ended ends ``interrupted``)
    and write the summary it holds to ``summary.json``, as a finished run would (plain or
    ``--live`` alike): the one regenerated from the logged samples, or ``summary`` when the
    Ctrl-C came while the log was being finished with it (a paced live view's tail)."""
    summary = run_log.close("interrupted") or summary
    if summary is not None:
        write_json(out / "summary.json", summary)
        outputs.record(out, written)


@dataclass(frozen=True)
class _Drawing:
    """A run's figures, ready to draw from decimated copies: a 7200 s flight holds 144 000
    samples, its figures need a few thousand, so the full runs can be released first."""

    kinematic: nav.KinematicResult | None  # a kinematic run's own figures
    flight: Any  # dnfsim.plots.data.FlightFigureData
    ladder: list
    ladder_summary: list

    @classmethod
    def of(cls, results: RunResults, summary: dict) -> _Drawing:
        from dnfsim.plots.data import DEFAULT_STYLE, FlightFigureData, prepared

        if results.flight is None:
            return cls(results.kinematic, None, [], [])
        rungs = [results.kinematic, *results.rungs.values()] if "ladder" in summary else []
        return cls(
            None,
            FlightFigureData.of(results.kinematic, results.flight),
            [prepared(r, DEFAULT_STYLE, required=False) for r in rungs],
            summary.get("ladder", []),
        )

    def draw(self, out: Path) -> list[Path]:
        from dnfsim.plots.flight import draw_flight_figures
        from dnfsim.plots.kinematic import kinematic_figures
        from dnfsim.plots.ladder import ladder_figures

        if self.flight is None:
            return kinematic_figures(self.kinematic, out)
        written = draw_flight_figures(self.flight, out)
        if self.ladder:
            written += ladder_figures(self.ladder, self.ladder_summary, out)
        return written


class _Plan:
    """What one run flies: the twin(s) and the flight, with their finish line and law."""

    def __init__(
        self,
        scenario: nav.Scenario,
        profile: AircraftProfile | None,
        law: str | None = None,
        progress: Progress | None = None,
        warn: Warn | None = None,
        kinds: tuple[str, ...] = (),
    ):
        self.scenario = scenario
        self.profile = profile
        self.law = law or scenario.law
        self.kinds = kinds
        self.progress = progress
        self._warn = warn
        self.warnings: list[str] = []
        self.setup = setup = Setup.of(scenario, profile, self.law)  # once: nothing derives it again
        self.mpu, self.finish, self.wind_units = (
            setup.metres_per_unit,
            setup.finish,
            setup.wind_units,
        )

    def parameters(self, model: str) -> dict[str, Any]:
        """The run's parameters for the log (everything its results are rebuilt from)."""
        params: dict[str, Any] = {
            "model": model,
            "law": self.law,
            "finish_line": dataclasses.asdict(self.finish),
        }
        if self.wind_units is not None:
            params["wind_units"] = {"kinematic-drift": list(self.wind_units)}
        if self.profile is not None:
            ref = self.setup.geo_reference
            params |= {
                "aircraft": self.profile.name,
                "metres_per_unit": self.mpu,
                "geo_reference": [ref.lat_rad, ref.lon_rad, ref.h_m],  # the workspace centre
                "autopilot": {"jsbsim": self.setup.autopilot},
            }
        return params | {"setup": self.setup.as_dict()}

    def models(self) -> tuple[str, ...]:
        """The models the run logs, in the order it runs them."""
        drift = ("kinematic-drift",) if self.kinds and self.wind_units is not None else ()
        return ("kinematic", *drift, *self.kinds)

    def twins(self) -> tuple[str, ...]:
        """The models run ahead of the run's own (its last rung): drawn as ghosts, streamed
        on the run's clock by a live view."""
        return self.models()[:-1] if self.kinds else ()

    def _kinematic(self, run_log: Log | None, model: str, wind) -> nav.KinematicResult:
        observer = None if run_log is None else run_log.kinematic_observer(model)
        result = fly_kinematic(self.setup, observer, model, wind)
        if observer is not None:
            run_log.end(model, result.status, result.detail)
        return result

    def warn(self, message: str) -> None:
        """Keep a warning (``FIELD: problem``) for the summary, and tell it (prefixed with
        the scenario file)."""
        self.warnings.append(message)
        if self._warn is not None:
            self._warn(f"{self.scenario.source}: {message}")

    def _flight_observer(self, run_log: Log | None, model: str):
        """The log's observer of a flight's blocks, telling ``progress`` too."""
        log_observer = None if run_log is None else run_log.flight_observer(self.mpu, model)
        if self.progress is None:
            return log_observer
        duration = self.setup.duration
        progress = self.progress

        def observe(block):
            if log_observer is not None:
                log_observer(block)
            progress(model, float(block[-1, 0]), duration)

        return observe

    def run(self, run_log: Log | None) -> RunResults:
        """The kinematic twin (and its drifting copy in steady wind), then the flight."""
        for message in preflight_warnings(self.setup):
            self.warn(message)
        results = RunResults(self._kinematic(run_log, "kinematic", None))
        if self.profile is None:
            results.warnings = self.warnings
            return results
        feasible = reference_feasibility(results.kinematic, self.profile, self.mpu)
        message = feasibility_warning(feasible, self.profile.name)
        if message:
            self.warn(message)
        message = reference_terrain_warning(self.setup, results.kinematic)
        if message:
            self.warn(message)
        if self.wind_units is not None:
            results.drift = self._kinematic(run_log, "kinematic-drift", self.wind_units)
        for kind in self.kinds:
            results.rungs[kind] = self._fly(run_log, kind)
        results.flight = results.rungs[self.kinds[-1]]
        results.warnings = self.warnings
        return results

    def _fly(self, run_log: Log | None, kind: str) -> FlightResult:
        """One rung above the kinematic one: a point mass, or the JSBSim flight."""
        profile, setup = self.profile, self.setup
        law = setup.make_law(self.law, kind)
        if kind == "jsbsim":
            flight = fly_jsbsim(setup, law, self._flight_observer(run_log, "jsbsim"))
        elif kind == "envelope":
            flight = fly_envelope(setup, law)
        else:
            from dnfsim.ladder.identify import identify  # scipy.optimize: only when needed

            identified, flown = identify(profile, setup.autopilot)
            if flown is not None:
                self.warn(
                    f"identified the reduced model of the {profile.name} from JSBSim "
                    "(cached for the next runs)"
                )
            flight = fly_reduced(setup, law, identified.params, identified.autopilot)
        if run_log is not None:
            if kind != "jsbsim":  # a point mass flies whole: logged once flown
                run_log.flown(kind, result_arrays(MODELS[kind], flight), self.mpu)
            run_log.end(
                kind, flight.status, flight.detail, flight.start_note, flight.safety_measured
            )
        return flight


def preflight_warnings(setup: Setup) -> list[str]:
    """What can be said before a run about how it will go wrong (one line each).

    * the law's speed at the start is negligible: the vehicle will not move in the
      duration (the rule: ``|u(start)| * duration`` below 1e-6 of the distance to the target);
    * a point the law draws the vehicle to (start, target, an obstacle's underside) lies
      below the terrain or within reach of it (:func:`dnfsim.terrain.terrain_warnings`;
      the kinematic twin's path is checked once flown, :meth:`_Plan.run`);
    * the start or the target lies outside the altitude band of the profile's climb table
      (its limits are clamped at the band's edge there).

    Each is ``FIELD: problem`` (the scenario file is named where it is shown).
    """
    scenario, profile, mpu, law = setup.scenario, setup.profile, setup.metres_per_unit, setup.law
    vehicle = setup.vehicle
    out = []
    cmd = make_law(law, scenario, vehicle)(scenario.start_state)
    distance = float(np.linalg.norm(np.subtract(scenario.start_ned, scenario.target_ned)))
    if abs(cmd.u) * setup.duration < 1e-6 * distance:
        slope = math.hypot(cmd.v_x, cmd.v_y, cmd.v_z)
        out.append(
            f"start.position: the law's speed there is {abs(cmd.u):.2g} "
            f"units/s (|grad V| = {slope:.2g}): the vehicle will not move in "
            f"{setup.duration:g} s (raise control.k_u or control.k_z)"
        )
    if profile is not None and mpu:
        ref = setup.geo_reference
        out += terrain_warnings(setup)
        table = profile.climb_table
        if table is not None:
            lo, hi = table.altitude_band_m
            for field, z in (("start.position", scenario.start_ned[2]),
                             ("target.position", scenario.target_ned[2])):  # fmt: skip
                h = ref.h_m - z * mpu
                if not lo <= h <= hi:
                    out.append(
                        f"{field}: at {h / 1000:.3g} km it lies outside the {lo / 1000:.3g} .. "
                        f"{hi / 1000:.3g} km the {profile.name}'s climb table was measured in "
                        "(its limits are taken at the nearest edge)"
                    )
    return out
