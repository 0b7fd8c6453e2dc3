"""The assumption ladder: which kinematic assumption breaks, measured rung by rung.

From the paper's model to the 6-DOF aircraft, each rung adds one piece of reality, and
every rung flies the same law at the same guidance rate, judged by the same finish line:

1. ``kinematic`` -- eq. (2), the paper's vehicle (:func:`nav.simulate`);
2. ``envelope:AIRCRAFT`` -- a point mass flying the guidance adapter's references instantly
   (:mod:`dnfsim.ladder.envelope`): the envelope alone;
3. ``reduced:AIRCRAFT`` -- plus the closed-loop response of the aircraft with its inner
   loop, identified from JSBSim (:mod:`dnfsim.ladder.reduced`, :mod:`dnfsim.ladder.identify`);
4. ``jsbsim:AIRCRAFT`` -- the JSBSim flight (:func:`fdm_bridge.flight.fly`).

Rungs 2-4 share the guidance adapter (:mod:`fdm_bridge.guidance`) and the point-mass loop
of rungs 2-3 is :mod:`dnfsim.ladder.pointmass`.
"""

from __future__ import annotations

RUNGS = ("kinematic", "envelope", "reduced", "jsbsim")


def ladder_summary(kinematic, rungs: list) -> list[dict]:
    """The ``ladder`` section of ``summary.json``, in rung order: each rung's status, time,
    heading error at capture and translation time, and the cross-track deviation of the
    JSBSim path from the rung's path (``vs_jsbsim``) and of the rung's path from the
    previous rung's (``vs_previous``), in units and metres (as the comparison measures it:
    each flown sample to the nearest segment of the other path)."""
    from dnfsim.compare.summary import cross_track

    results = [kinematic, *rungs]
    jsbsim = results[-1]
    mpu = jsbsim.metres_per_unit
    out = []
    for i, result in enumerate(results):
        s = result.summary()
        capture = s["capture"]
        out.append(
            {
                "model": result.model,
                "status": result.status,
                "detail": result.detail,
                "t_end": s["t_end"],
                "heading_error_at_capture_deg": None
                if capture is None
                else capture["heading_error_deg"],
                "translation_time": s.get("translation_time", {}),
                "vs_jsbsim": cross_track(result, jsbsim, mpu),
                "vs_previous": None if i == 0 else cross_track(results[i - 1], result, mpu),
            }
        )
    return out
