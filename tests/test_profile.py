"""Bending profiles (model/profile_fit.py, model/zones.py): a one-zone profile is today's
single-segment model, the zones do not interact, the inverses recover designs the forward
model made, and targets out of reach are refused naming the zone or point and the limit."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dasper.model import actuation
from dasper.model.actuation import simulate
from dasper.model.geometry import Actuator
from dasper.model.inverse import inverse_design
from dasper.model.profile_fit import ProfilePoint, fit_pressure_profile
from dasper.model.profile_forward import TOLERANCE_DEG, ForwardModel, ProfileUnreachable
from dasper.model.states import centreline_and_sides
from dasper.model.stiffness import UnreachableTarget
from dasper.model.zones import (
    Zone,
    chain_arcs,
    design_centreline,
    design_zones,
    zone_layout,
    zone_reach_deg,
    zones_from_centreline,
)

FEW = settings(max_examples=4, deadline=None)
diam = st.floats(0.7, 2.3)

# Targets below come from the forward model itself (whatever law is the default), never from
# numbers of one law: the profile code must not depend on which law it is.


def working_pressure(fwd, d1, d2, length=None, candidates=(80.0, 60.0, 40.0, 20.0, 10.0, 5.0),
                     also=()):
    """The highest test pressure at which the design's state (and those of `also`, (d1, d2)
    pairs) is valid."""
    for P in candidates:
        if all(fwd.states(a, b, [P], length)[0].valid for a, b in ((d1, d2), *also)):
            return P
    raise AssertionError(f"no valid state for d1 {d1}, d2 {d2} at {candidates} kPa")


def reach_deg(fwd, P, length, base=2.0, side=1):
    """Largest valid bend toward `side` (signed > 0 toward side 1) over designs of the zone
    inverse's diameter path, one side at `base`."""
    best = 0.0
    for a, b in [(1.3, base), (0.6, base), (0.6, 2.2), (0.6, 2.4)]:
        for d1, d2 in ((a, b), (b, a)):
            s = fwd.states(d1, d2, [P], length)[0]
            toward = s.bend_angle_signed_deg * (1 if side == 1 else -1)
            if s.valid:
                best = max(best, toward)
    return best


def test_one_zone_forward_is_the_single_segment_model():
    act = Actuator(d1_mm=1.2, d2_mm=2.1)
    ps = [10.0, 40.0, 80.0]
    body = simulate(act, ps).states
    fwd = ForwardModel(act)
    piece = fwd.states(1.2, 2.1, ps, act.L_mm)
    for a, b in zip(body, piece, strict=True):
        assert b.stretch_centre == pytest.approx(a.stretch_centre, rel=1e-12)
        assert b.theta_per_mm == pytest.approx(a.theta_per_mm, rel=1e-12)
    # the chained arc of one zone is the model's centreline
    s = body[-1]
    shape = chain_arcs([s.stretch_centre], [s.theta_per_mm], [act.L_mm], samples_per_zone=79)
    (cx, cz), _, _ = centreline_and_sides(s, act, samples=80)
    np.testing.assert_allclose(shape.points_mm, np.column_stack((cx, cz)), atol=1e-9)
    assert shape.points_mm[-1][0] == pytest.approx(s.tip_x_mm, abs=1e-9)
    assert shape.points_mm[-1][1] == pytest.approx(s.tip_mm[1], abs=1e-9)


def test_one_zone_inverse_is_the_single_segment_inverse():
    act = Actuator()
    fwd = ForwardModel(act)
    P = working_pressure(fwd, 1.4, 2.0)
    probe = fwd.states(1.4, 2.0, [P])[0]
    inv = inverse_design(P, bend_angle_deg=probe.bend_angle_deg, d2_mm=2.0, actuator=act)
    prof = design_zones([Zone(act.L_mm, bend_angle_deg=probe.bend_angle_signed_deg)], P, fwd,
                        base_diameter_mm=2.0)
    z = prof.zones[0]
    assert z.layers == act.layers
    assert z.d2_mm == 2.0 and z.d1_mm == pytest.approx(inv.d1_mm, rel=1e-7)
    assert z.d1_mm == pytest.approx(1.4, rel=1e-7)
    assert z.angle_deg == pytest.approx(probe.bend_angle_signed_deg, abs=1e-8)
    tip = prof.predicted.points_mm[-1]
    assert tip[0] == pytest.approx(inv.state.tip_x_mm, abs=1e-6)
    assert tip[1] == pytest.approx(inv.state.tip_mm[1], abs=1e-6)


@FEW
@given(d1=diam, d2=diam)
def test_zones_of_one_design_make_the_one_zone_shape(d1, d2):
    """The balance is local: splitting a body into zones of equal diameters changes nothing."""
    act = Actuator(L_mm=50.0)
    fwd = ForwardModel(act)
    lay = zone_layout([20.0, 30.0], act)
    one = fwd.states(d1, d2, [60.0])[0]
    pieces = [fwd.states(d1, d2, [60.0], L)[0] for L in lay.lengths_mm]
    two = chain_arcs([p.stretch_centre for p in pieces], [p.theta_per_mm for p in pieces],
                     lay.lengths_mm)
    assert sum(lay.layers) == act.layers
    np.testing.assert_allclose(two.points_mm[-1], [one.tip_x_mm, one.tip_mm[1]], atol=1e-9)


def test_chain_arcs_closed_forms():
    L, a, b = 30.0, 1.4, math.radians(20.0) / 30.0
    s = chain_arcs([a], [b], [L])
    rho, psi = a / b, b * L
    np.testing.assert_allclose(s.points_mm[-1], [rho * (1 - math.cos(psi)), rho * math.sin(psi)],
                               rtol=1e-12)
    # a turn and its opposite: the tip points along z again, displaced to +x
    s2 = chain_arcs([a, a], [b, -b], [L, L])
    assert s2.headings_rad[-1] == pytest.approx(0.0, abs=1e-15)
    assert s2.points_mm[-1][0] == pytest.approx(2 * rho * (1 - math.cos(psi)), rel=1e-12)
    # straight zone
    s3 = chain_arcs([1.5], [0.0], [10.0])
    np.testing.assert_allclose(s3.points_mm[-1], [0.0, 15.0], atol=1e-12)


@pytest.mark.slow
def test_mirrored_zone_targets_swap_the_diameters():
    fwd = ForwardModel(Actuator())
    P = working_pressure(fwd, 2.0, 1.2)
    angle = 0.5 * reach_deg(fwd, P, None)
    p = design_zones([Zone(50.0, bend_angle_deg=angle)], P, fwd).zones[0]
    m = design_zones([Zone(50.0, bend_angle_deg=-angle)], P, fwd).zones[0]
    assert (p.d1_mm, p.d2_mm) == pytest.approx((m.d2_mm, m.d1_mm), rel=1e-9)
    assert p.angle_deg == pytest.approx(-m.angle_deg, abs=1e-9)


def test_a_hook_meets_every_zone_and_keeps_the_base_diameter():
    fwd = ForwardModel(Actuator(L_mm=80.0))
    P = working_pressure(fwd, 2.0, 1.0, 55.0)
    angle = 0.8 * reach_deg(fwd, P, 55.0)
    assert angle > 0
    prof = design_zones([Zone(25.0, bend_angle_deg=0.0, name="proximal"),
                         Zone(55.0, bend_angle_deg=angle, name="distal")], P, fwd,
                        base_diameter_mm=2.0)
    prox, dist = prof.zones
    assert (prox.d1_mm, prox.d2_mm) == (2.0, 2.0) and prox.angle_deg == 0.0
    assert dist.angle_deg == pytest.approx(angle, abs=1e-8)
    # one side keeps the base, or the other is at its thinnest and this one thickened
    assert dist.d1_mm != dist.d2_mm
    assert 2.0 in (dist.d1_mm, dist.d2_mm) or min(dist.d1_mm, dist.d2_mm) == pytest.approx(0.6)
    tip_heading = math.degrees(prof.predicted.headings_rad[-1])
    assert tip_heading == pytest.approx(angle, abs=1e-8)
    assert sum(z.length_mm for z in prof.zones) == pytest.approx(80.0)


@pytest.mark.slow
def test_curvature_target_and_zone_elongation():
    fwd = ForwardModel(Actuator(L_mm=60.0))
    P = working_pressure(fwd, 2.0, 1.3, 30.0)
    probe = fwd.states(2.0, 1.3, [P], 30.0)[0]
    kappa = probe.theta_per_mm / probe.stretch_centre
    prof = design_zones([Zone(30.0, curvature_per_mm=kappa),
                         Zone(30.0, bend_angle_deg=probe.bend_angle_signed_deg,
                              elongation_mm=probe.elongation_mm)], P, fwd)
    for z in prof.zones:
        assert (z.d1_mm, z.d2_mm) == pytest.approx((2.0, 1.3), abs=1e-5)
    assert prof.zones[0].curvature_per_mm == pytest.approx(kappa, rel=1e-9)


@pytest.mark.slow
def test_centreline_target_from_the_forward_model_is_recovered():
    """Target points drawn by the forward model -> zones -> the same shape back."""
    fwd = ForwardModel(Actuator(L_mm=60.0))
    lengths = zone_layout([30.0, 30.0], fwd.actuator).lengths_mm
    truth = [(1.0, 2.0), (1.0, 1.0)]
    P = working_pressure(fwd, *truth[0], lengths[0], also=[truth[1], (2.0, 2.0), (0.9, 2.0)])
    sa, sb = (fwd.states(d1, d2, [P], L)[0] for (d1, d2), L in zip(truth, lengths,
                                                                    strict=True))
    target = chain_arcs([sa.stretch_centre, sb.stretch_centre],
                        [sa.theta_per_mm, sb.theta_per_mm], lengths, samples_per_zone=400)
    # split where the arcs meet, the zones are the arcs exactly (to the polyline's sampling:
    # its length falls short of the arc's by ~psi^2 / 24 n^2)
    arcs = [sa.stretch_centre * lengths[0], sb.stretch_centre * lengths[1]]
    zones = zones_from_centreline(target.points_mm, lengths, arcs)
    assert zones[0].bend_angle_deg == pytest.approx(sa.bend_angle_signed_deg, abs=1e-6)
    assert zones[1].elongation_mm == pytest.approx(sb.elongation_mm, abs=1e-5)
    # from the points alone the bends-only step misses the lengths (zone 2 keeps the base
    # diameter, stiffer than the truth's), the shape fit then finds the shape
    prof = design_centreline(target.points_mm, lengths, P, fwd)
    dev = prof.deviation()
    assert dev["tip_error_mm"] < 0.01 and dev["max_deviation_mm"] < 0.01
    # the shape pins the diameters only loosely (measured: within 0.03 mm here)
    got = [(z.d1_mm, z.d2_mm) for z in prof.zones]
    assert got == [pytest.approx(truth[0], abs=0.1), pytest.approx(truth[1], abs=0.1)]


@pytest.mark.slow
def test_a_centreline_off_the_reachable_shapes_shows_as_deviation():
    fwd = ForwardModel(Actuator(L_mm=60.0))
    lengths = zone_layout([30.0, 30.0], fwd.actuator).lengths_mm
    P = working_pressure(fwd, 1.5, 1.9, lengths[0], also=[(1.3, 2.0), (2.0, 2.0), (2.0, 1.3)])
    s = fwd.states(1.5, 1.9, [P], lengths[0])[0]
    target = chain_arcs([s.stretch_centre] * 2, [s.theta_per_mm] * 2, lengths).points_mm
    # a bow of a fifth of the tip's sideways travel, so it stays within reach of any law
    amp = 0.2 * abs(target[-1, 0])
    bowed = target + np.column_stack((amp * np.sin(np.pi * target[:, 1] / target[-1, 1]),
                                      np.zeros(len(target))))
    dev = design_centreline(bowed, lengths, P, fwd).deviation()
    # two arcs cannot follow a sine bow exactly
    assert 0.05 * amp < dev["max_deviation_mm"] < amp
    # a body 30 % longer than any design stretches to: its tip is missed, and said so
    long = design_centreline(target * np.array([1.0, 1.3]), lengths, P, fwd).deviation()
    assert long["tip_error_mm"] > 10.0


@pytest.mark.slow
def test_an_unreachable_zone_is_refused_naming_it_and_its_reach():
    fwd = ForwardModel(Actuator(L_mm=80.0))
    P = working_pressure(fwd, 2.0, 1.0, 55.0)
    # the reach is the model's, up to its strain limit: just under it is designed (a valid
    # state), just over it refused (a coarse sampling of the path would say less than it is)
    top = zone_reach_deg(fwd, P, 54.4, 2.0)[1]  # 54.4 mm: the distal zone's 17 whole layers
    straight = Zone(25.0, bend_angle_deg=0.0, name="proximal")
    near = design_zones([straight, Zone(55.0, bend_angle_deg=top - 0.5, name="distal")], P, fwd)
    assert near.zones[1].state.valid
    with pytest.raises(ProfileUnreachable, match=rf"distal: bend [\d.]+ deg at {P:g} kPa is (out "
                       r"of reach|reached only by a physically invalid state)"):
        design_zones([straight, Zone(55.0, bend_angle_deg=top + 0.5, name="distal")], P, fwd)
    # twice the model's own reach along the zone inverse's diameter path
    too_far = round(2.0 * top + 1.0)
    with pytest.raises(ProfileUnreachable, match=rf"distal: bend {too_far:g} deg at {P:g} kPa is "
                       r"out of reach.*reaches bend angle -?[\d.]+\.\.[\d.]+ deg \(> 0 toward "
                       r"side 1\)"):
        design_zones([Zone(25.0, bend_angle_deg=0.0, name="proximal"),
                      Zone(55.0, bend_angle_deg=too_far, name="distal")], P, fwd)
    # twice the stretch of the softest straight zone
    e = round(2.0 * fwd.states(0.6, 0.6, [P], 40.0)[0].elongation_mm + 1.0)
    with pytest.raises(UnreachableTarget, match=rf"zone 2: bend 0 deg, elongation {e:g} mm .*out "
                       "of reach within the tolerance"):
        design_zones([Zone(40.0, bend_angle_deg=0.0), Zone(40.0, bend_angle_deg=0.0,
                                                           elongation_mm=e)], P, fwd)


def test_a_zone_shorter_than_one_layer_is_refused():
    fwd = ForwardModel(Actuator())
    h = Actuator().nominal_spacing_mm
    with pytest.raises(ValueError, match=rf"tip: length_mm 2 is shorter than one layer: h = "
                       rf"{h:.4g} mm"):
        design_zones([Zone(48.0, bend_angle_deg=5.0), Zone(2.0, bend_angle_deg=1.0,
                                                           name="tip")], 80.0, fwd)


def test_bad_zone_input_is_refused():
    with pytest.raises(ValueError, match="give exactly one of bend_angle_deg"):
        Zone(10.0)
    with pytest.raises(ValueError, match="length_mm must be > 0"):
        Zone(-1.0, bend_angle_deg=3.0)
    with pytest.raises(ValueError, match="base_diameter_mm must be a printable diameter"):
        design_zones([Zone(50.0, bend_angle_deg=3.0)], 80.0, ForwardModel(Actuator()),
                     base_diameter_mm=3.0)
    with pytest.raises(ValueError, match=r"pressure_kPa must be in \(0, 120\]"):
        design_zones([Zone(50.0, bend_angle_deg=3.0)], 0.0, ForwardModel(Actuator()))


@pytest.mark.slow
@FEW
@given(d_soft=st.floats(0.7, 1.6), d_stiff=st.floats(1.8, 2.3))
def test_pressure_profile_inverse_recovers_the_design(d_soft, d_stiff):
    fwd = ForwardModel(Actuator())
    states = [s for s in fwd.states(d_soft, d_stiff, [5.0, 10.0, 20.0, 35.0, 50.0, 65.0, 80.0])
              if s.valid][-3:]
    assert len(states) >= 2
    pts = [ProfilePoint(s.pressure_kPa, s.bend_angle_deg, s.elongation_mm) for s in states]
    fit = fit_pressure_profile(pts, fwd)
    assert (fit.d1_mm, fit.d2_mm) == pytest.approx((d_soft, d_stiff), abs=1e-4)
    assert fit.met and all(abs(r.residual) < 1e-6 for r in fit.residuals)
    assert len(fit.residuals) == 2 * len(pts)  # an angle and an elongation at each point


@pytest.mark.slow
def test_pressure_profile_with_tips_and_weights():
    fwd = ForwardModel(Actuator())
    states = [s for s in fwd.states(2.1, 1.0, [10.0, 20.0, 30.0, 50.0, 70.0]) if s.valid][-2:]
    pts = [ProfilePoint(s.pressure_kPa, tip_mm=s.tip_mm, weight=2.0) for s in states]
    fit = fit_pressure_profile(pts, fwd, stiffer_side=1)
    assert (fit.d1_mm, fit.d2_mm) == pytest.approx((2.1, 1.0), abs=1e-4)
    assert [r.quantity for r in fit.residuals[:2]] == ["tip_lateral_mm", "tip_axial_mm"]


@pytest.mark.slow
def test_an_unreachable_pressure_profile_names_the_points_and_the_nearest_curve():
    fwd = ForwardModel(Actuator())
    lo = 10.0
    hi = working_pressure(fwd, 1.9, 2.0)
    top = max(reach_deg(fwd, lo, None, side=1), reach_deg(fwd, lo, None, side=2))
    far = round(3.0 * top + 2.0)
    with pytest.raises(ProfileUnreachable) as err:
        fit_pressure_profile([ProfilePoint(lo, far), ProfilePoint(hi, 2.0 * far)], fwd)
    msg = str(err.value)
    assert f"bend angle {far:g} deg at {lo:g} kPa is out of reach" in msg
    assert "printable designs reach 0.." in msg and "the nearest reachable curve" in msg
    near = err.value.nearest
    assert near is not None and not near.met
    assert lo in {r.pressure_kPa for r in near.residuals if not r.met}
    # each point alone is reachable (the most bend at the low pressure, the least asymmetry's
    # at the high one), together they are not: said as such
    small = fwd.states(1.9, 2.0, [hi])[0].bend_angle_deg
    if top - small > 3.0 * TOLERANCE_DEG:
        with pytest.raises(ProfileUnreachable, match="reachable alone, not together"):
            fit_pressure_profile([ProfilePoint(lo, top), ProfilePoint(hi, small)], fwd)


@pytest.mark.slow
def test_an_unreachable_profile_is_answered_with_a_valid_nearest_curve():
    # Targets past the thinnest design's bends: the least squares heads for it, and where
    # that design is past a strain limit (the default law: thin strands at 80 kPa tear the
    # resin) the nearest curve must still be a valid design, named point by point.
    fwd = ForwardModel(Actuator())
    thin = (0.6, 2.4)
    bad = [P for P in (80.0, 100.0, 120.0) if not fwd.states(*thin, [P])[0].valid]
    hi = bad[0] if bad else 120.0
    lo_bend, hi_bend = (s.bend_angle_deg for s in fwd.states(*thin, [20.0, hi]))
    pts = [ProfilePoint(20.0, round(1.5 * lo_bend + 2.0)), ProfilePoint(hi, round(1.1 * hi_bend))]
    with pytest.raises(ProfileUnreachable) as err:
        fit_pressure_profile(pts, fwd)
    msg, near = str(err.value), err.value.nearest
    assert f"bend angle {pts[0].bend_angle_deg:g} deg at 20 kPa is out of reach" in msg
    assert "the nearest reachable curve" in msg and near is not None
    assert all(s.valid for s in near.states)
    again = fwd.states(near.d1_mm, near.d2_mm, [20.0, hi])
    assert all(s.valid for s in again)
    for r, s in zip(near.residuals, again, strict=True):  # the curve is the forward model's
        assert r.predicted == pytest.approx(s.bend_angle_deg, abs=1e-9)
        assert r.reachable[0] <= r.predicted <= r.reachable[1]
    if bad:
        assert f"is physically invalid at {hi:g} kPa" in msg


def test_bad_profile_points_are_refused():
    with pytest.raises(ValueError, match="needs bend_angle_deg or tip_mm"):
        ProfilePoint(20.0)
    with pytest.raises(ValueError, match=r"pressure_kPa must be in \(0, 120\]"):
        ProfilePoint(200.0, 3.0)
    with pytest.raises(ValueError, match="distinct pressures"):
        fit_pressure_profile([ProfilePoint(20.0, 1.0), ProfilePoint(20.0, 2.0)],
                             ForwardModel(Actuator()))


@pytest.mark.slow
def test_profiles_use_whatever_simulate_is_the_default(monkeypatch):
    """The profile code reaches the physics only through dasper.model.actuation.simulate."""
    calls = []
    real = actuation.simulate
    fwd = ForwardModel(Actuator())
    P = working_pressure(fwd, 2.0, 1.6)
    angle = fwd.states(2.0, 1.6, [P])[0].bend_angle_signed_deg
    assert angle != 0

    def spy(*args, **kwargs):
        calls.append(args[0])
        return real(*args, **kwargs)

    monkeypatch.setattr(actuation, "simulate", spy)
    design_zones([Zone(50.0, bend_angle_deg=angle)], P, fwd)
    assert calls and all(isinstance(a, Actuator) for a in calls)

    # a different law (here: the lattice twice as stiff) changes the answer accordingly
    def stiffer(act, ps, sil, res, scale=(1.0, 1.0)):
        return real(act, ps, sil, res, (2.0 * scale[0], 2.0 * scale[1]))

    monkeypatch.setattr(actuation, "simulate", stiffer)
    a = design_zones([Zone(50.0, bend_angle_deg=angle)], P, fwd).zones[0]
    monkeypatch.setattr(actuation, "simulate", real)
    b = design_zones([Zone(50.0, bend_angle_deg=angle)], P, fwd).zones[0]
    assert a.angle_deg == pytest.approx(b.angle_deg, abs=1e-8) and a.d2_mm != b.d2_mm
