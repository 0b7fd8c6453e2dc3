"""The reduced rung's energy split against its stated equations (dnfsim.models.energy,
dnfsim.models.reduced): V-dot = (T - D) / m - g sin(gamma) at the throttle stop, the
steady climb at the excess thrust, the level turn's induced drag, the stall's load cap;
and the energy model identified from real JSBSim trims (fdm_bridge.trim_grid)."""

import dataclasses
import math

import numpy as np
import pytest

from dnfsim.ladder.energy_fit import fit_energy
from dnfsim.models.energy import EnergyModel, sustained_gamma
from dnfsim.models.reduced import ReducedLimits, ReducedParams, ReducedVehicle, step_response
from fdm_bridge import load_profile
from fdm_bridge.atmosphere import density_ratio
from fdm_bridge.guidance import G0_MPS2
from fdm_bridge.trim_grid import trim_grid

# the c172p's identified terms (rounded); any plausible aircraft will do here
ENERGY = EnergyModel(
    mass_kg=852.75, wing_area_m2=16.165, cd0=0.0287, k_induced=0.0943, cl0=0.290,
    cl_alpha_per_rad=4.75, thrust_n=(329.7, 2.911, -0.2305, -1267.0, 18.87, 2682.0),
    density_ratio_ref=0.8637, throttle_min=0.0, throttle_max=1.0,
)  # fmt: skip
PARAMS = ReducedParams(
    bank_omega_rps=1.0, bank_zeta=0.6, bank_lead=0.86, roll_rate_max_rps=0.37,
    gamma_tau_s=0.9, gamma_rate_max_rps=0.12, airspeed_tau_s=5.7, load_tau_s=0.39,
    turn_entry_s=0.0, energy=ENERGY,
)  # fmt: skip
H = 1500.0  # m
SIGMA = density_ratio(H)


ALPHA_MAX = math.radians(15.0)


def _limits(load_max=3.0, alpha_max=ALPHA_MAX):
    wide = (math.radians(30.0), math.radians(30.0))
    return ReducedLimits(lambda cas, bank, h: wide, ENERGY, -1.0, load_max, alpha_max)


def _vehicle(gamma=0.0, airspeed=50.0, bank=0.0, limits=None, params=PARAMS):
    return ReducedVehicle(params, limits or _limits(), [0.0, 0.0, 0.0], 0.0, gamma, airspeed, bank)


def _drag(n, v):
    q = 0.5 * 1.225 * SIGMA * v * v
    cl = n * ENERGY.mass_kg * G0_MPS2 / (q * ENERGY.wing_area_m2)
    return q * ENERGY.wing_area_m2 * (ENERGY.cd0 + ENERGY.k_induced * cl * cl)


def _rate_at_full_throttle(v0, gamma=0.0, bank=0.0):
    """The airspeed rate over one short step asking 20 m/s more: the throttle at its stop."""
    v, h = _vehicle(gamma, v0, bank), 1e-4
    step_response(v, gamma, bank, v0 + 20.0, h, H)
    assert v.saturated and v.throttle == pytest.approx(ENERGY.throttle_max, abs=1e-5)
    return (v.airspeed - v0) / h


def test_the_throttle_stop_accelerates_at_the_excess_thrust():
    """Level, wings level, throttle at the stop: V-dot = (T_max - D(1)) / m."""
    for v0 in (35.0, 50.0, 60.0):
        full = ENERGY.thrust(1.0, v0, SIGMA)
        expected = (full - _drag(1.0, v0)) / ENERGY.mass_kg
        assert _rate_at_full_throttle(v0) == pytest.approx(expected, rel=1e-3)


def test_the_steady_climb_at_the_throttle_stop_holds_its_airspeed():
    """At the sustained climb sin(gamma) = (T_max - D) / (m g) the airspeed rate at full
    throttle is zero; 1 deg steeper it is -g sin(1 deg) less."""
    v0 = 50.0
    _, climb = sustained_gamma(ENERGY, v0, math.cos(0.1), SIGMA)
    lift = math.cos(climb)  # the steady climb's load factor
    assert math.sin(climb) == pytest.approx(
        (ENERGY.thrust(1.0, v0, SIGMA) - _drag(lift, v0)) / (ENERGY.mass_kg * G0_MPS2), rel=0.02
    )
    _, climb = sustained_gamma(ENERGY, v0, lift, SIGMA)  # at its own load factor
    assert _rate_at_full_throttle(v0, climb) == pytest.approx(0.0, abs=1e-3)
    steeper = climb + math.radians(1.0)
    expected = G0_MPS2 * (math.sin(climb) - math.sin(steeper))
    assert _rate_at_full_throttle(v0, steeper) == pytest.approx(expected, rel=0.02)


def test_a_level_turn_pays_its_induced_drag():
    """A steady level turn at bank phi flies n = 1 / cos(phi): at the throttle stop it
    decelerates by k (m g)^2 (n^2 - 1) / (q S m) more than wings level, and its heading
    turns at g tan(phi) / V."""
    v0, bank = 50.0, math.radians(45.0)
    n = 1.0 / math.cos(bank)
    q = 0.5 * 1.225 * SIGMA * v0 * v0
    weight = ENERGY.mass_kg * G0_MPS2
    induced = ENERGY.k_induced * weight**2 * (n * n - 1.0) / (q * ENERGY.wing_area_m2)
    turn, level = _rate_at_full_throttle(v0, bank=bank), _rate_at_full_throttle(v0)
    assert level - turn == pytest.approx(induced / ENERGY.mass_kg, rel=1e-3)
    v = _vehicle(0.0, v0, bank)
    step_response(v, 0.0, bank, v0, 0.05, H)
    assert v.load_factor == pytest.approx(n, rel=1e-9) and v.gamma_air == pytest.approx(0.0)
    assert v.heading / 0.05 == pytest.approx(G0_MPS2 * math.tan(bank) / v0, rel=2e-3)


def test_the_load_factor_stops_at_the_stall_and_at_n_max():
    """A hard pull-up at low airspeed: n reaches the lift curve's C_L(alpha_max) and no
    more; at a higher airspeed the envelope's n_max caps it."""
    v0, alpha_max = 35.0, math.radians(12.0)
    pull = dataclasses.replace(PARAMS, gamma_rate_max_rps=2.0, gamma_tau_s=0.3)
    v = _vehicle(0.0, v0, limits=_limits(load_max=3.0, alpha_max=alpha_max), params=pull)
    ratios, alphas = [], []
    for _ in range(40):
        step_response(v, math.radians(30.0), 0.0, v0, 0.05, H)
        q = ENERGY.dynamic_pressure(v.airspeed, SIGMA)
        ratios.append(v.load_factor / ENERGY.stall_load(q, alpha_max))
        alphas.append(v.alpha)
    assert 0.98 < max(ratios) <= 1.01  # it reached the stall load, and stayed below
    assert max(alphas) == pytest.approx(alpha_max, abs=math.radians(0.5))
    fast = _vehicle(0.0, 80.0, limits=_limits(load_max=1.3), params=pull)
    for _ in range(20):
        step_response(fast, math.radians(30.0), 0.0, 80.0, 0.05, H)
        assert fast.load_factor <= 1.3 + 1e-9
    assert fast.load_factor == pytest.approx(1.3)


def test_the_thrust_map_inverts_on_its_rising_branch():
    for delta in (0.5, 0.8, 1.0):
        for v in (30.0, 50.0, 65.0):
            thrust = ENERGY.thrust(delta, v, 0.8)
            assert ENERGY.throttle(thrust, v, 0.8) == pytest.approx(delta, abs=1e-9)
    idle, full = ENERGY.thrust_range(30.0, 0.8)  # the fitted quadratic bottoms out at 0.13
    assert idle < ENERGY.thrust(0.0, 30.0, 0.8) and full == ENERGY.thrust(1.0, 30.0, 0.8)


# (t_dd, the slope t_d + t_dV V at idle at 30 m/s), N: the c172p's fit (convex, bottoming
# out at 0.13), a map nearly linear in the throttle bottoming out at 0.6, rising ones
# (convex, linear, concave)
MAP_SHAPES = [(2682.0, None), (1.0, -1.2), (1.0, 5.0), (0.0, 5.0), (-0.5, 5.0)]


@pytest.mark.parametrize(("tdd", "slope"), MAP_SHAPES)
def test_the_least_thrust_is_the_maps_minimum_over_the_throttles_range(tdd, slope):
    """``thrust_range``: the least thrust is the map's minimum over the throttle's range (a
    grid of 10001 throttles), wherever the quadratic bottoms out and however flat it is; the
    most is the thrust at the cap."""
    v, sigma = 30.0, 0.8
    t0, tv, tvv, td, tdv, _ = ENERGY.thrust_n
    if slope is not None:
        td = slope - tdv * v
    model = dataclasses.replace(ENERGY, thrust_n=(t0, tv, tvv, td, tdv, tdd))
    grid = [model.thrust(d, v, sigma) for d in np.linspace(0.0, 1.0, 10001)]
    idle, full = model.thrust_range(v, sigma)
    assert idle == pytest.approx(min(grid), abs=1e-3)
    assert full == model.thrust(1.0, v, sigma)


@pytest.mark.jsbsim
def test_the_energy_model_from_real_jsbsim_trims():
    """A few c172p trims: each trim's forces balance (T = D + W sin(gamma), L = W cos(gamma)
    / cos(phi)), and the polar fitted to them predicts a trim it was not fitted to."""
    profile = load_profile("c172p")
    grid = trim_grid(profile, speeds=[40.0, 55.0], gammas_deg=(0.0, 4.0), banks_deg=(30.0,))
    assert len(grid.airspeed_mps) == 6
    weight = grid.column("mass_kg") * G0_MPS2
    balance = grid.column("thrust_n") - grid.column("drag_n") - weight * np.sin(grid.gamma_rad)
    assert abs(balance).max() < 0.01 * weight[0]
    assert grid.load_factor == pytest.approx(
        [math.cos(g) / math.cos(b) for g, b in zip(grid.gamma_rad, grid.bank_rad, strict=True)],
        abs=0.02,
    )
    model, residuals = fit_energy(grid, profile)
    assert residuals["cd"] < 0.003 and 0.01 < model.cd0 < 0.06 and 0.02 < model.k_induced < 0.3
    held_out = trim_grid(profile, speeds=[48.0], gammas_deg=(0.0,), banks_deg=(45.0,))
    for i in range(len(held_out.airspeed_mps)):
        q, n = held_out.column("dynamic_pressure_pa")[i], held_out.load_factor[i]
        assert model.drag(n, q) == pytest.approx(held_out.column("drag_n")[i], rel=0.05)
