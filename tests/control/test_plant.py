"""The simulated vehicle: the compiled step against the numpy equations, the servo, the
rolling constraint of every axle, the linearisation against the car's closed form."""

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from nhplan.control.plant import Plant, jacobians, plant_names, pose_count, vehicle_rates
from nhplan.vehicles import Vehicle

VEHICLES = ["car", "car-steer", "truck-trailer", "car-2-trailers"]
angle = st.floats(-1.2, 1.2)


@pytest.mark.parametrize("name", VEHICLES)
def test_plant_columns_end_with_the_steering_angle(name):
    v = Vehicle.preset(name)
    names = plant_names(v)
    assert names[-1] == "steer" and names[:3] == ("x", "y", "yaw")
    assert pose_count(v) == 3 + len(v.trailers) == len(names) - 1


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(VEHICLES), st.lists(angle, min_size=6, max_size=6), st.floats(-2, 2), st.floats(-0.6, 0.6),
       st.floats(-0.05, 0.05), st.floats(-0.2, 0.2))
def test_compiled_step_is_the_numpy_equations(name, angles, v, command, bias, lateral):
    veh = Vehicle.preset(name)
    p = Plant(veh, steer_bias=bias, max_steer_rate=0.7)
    X = np.zeros(len(p.names))
    X[:2] = angles[:2]
    X[2:] = np.array(angles[2:2 + len(X) - 2] + [0.0] * 6)[:len(X) - 2] * 0.5
    X[-1] = np.clip(X[-1], -veh.max_steer, veh.max_steer)
    a = p.step(X, v, command, 0.02, lateral_slip=lateral)
    b = p.step_reference(X, v, command, 0.02, lateral=lateral)
    assert np.allclose(a, b, atol=1e-12)


def test_servo_keeps_its_rate_and_the_mechanical_limit():
    veh = Vehicle.preset("car")
    p = Plant(veh, max_steer_rate=math.radians(30))
    X = np.zeros(4)
    trace = []
    for _ in range(100):
        X = p.step(X, 1.0, 1.5, 0.02, trace=trace)       # asks for far more than the limit
    steer = np.concatenate(trace)[:, -1]
    assert np.all(np.diff(np.r_[0.0, steer]) <= math.radians(30) * 0.02 / p.substeps + 1e-12)
    assert steer.max() == pytest.approx(veh.max_steer)


@pytest.mark.parametrize("name", VEHICLES)
@pytest.mark.parametrize("v", [1.0, -1.0])
def test_every_axle_rolls_without_slipping(name, v):
    """Without slip no axle moves sideways: the finite-difference velocity of each body's axle
    centre is along that body's heading (an independent check through ``body_poses``)."""
    veh = Vehicle.preset(name)
    p = Plant(veh, substeps=8)
    X = np.zeros(len(p.names))
    if veh.trailers:
        X[3] = 0.3
    trace = []
    for k in range(200):
        X = p.step(X, v, 0.3 * math.sin(0.05 * k), 0.01, trace=trace)
    S = np.concatenate(trace)
    poses = veh.body_poses(S[:, :veh.n])
    d = np.diff(poses[..., :2], axis=0)
    mid = 0.5 * (poses[1:, :, 2] + poses[:-1, :, 2])
    sideways = -d[..., 0] * np.sin(mid) + d[..., 1] * np.cos(mid)
    step = np.hypot(d[..., 0], d[..., 1])
    assert np.abs(sideways).max() <= 1e-3 * step.max()


def test_lateral_slip_moves_the_car_sideways():
    p = Plant(Vehicle.preset("car"))
    X = p.step(np.zeros(4), 1.0, 0.0, 1.0, lateral_slip=0.1)
    assert X[1] == pytest.approx(0.1) and X[0] == pytest.approx(1.0)


@given(st.floats(-1.5, 1.5), st.floats(-2, 2), st.floats(-0.5, 0.5))
@settings(max_examples=40, deadline=None)
def test_car_jacobians_are_the_closed_form(th, v, d):
    veh = Vehicle.preset("car")
    A, B = jacobians(veh, np.array([[1.0, 2.0, th, d]]), np.array([v]), np.array([d]))
    L = veh.wheelbase
    A0 = np.array([[0, 0, -v * math.sin(th)], [0, 0, v * math.cos(th)], [0, 0, 0]])
    B0 = np.array([[math.cos(th), 0], [math.sin(th), 0], [math.tan(d) / L, v / (L * math.cos(d) ** 2)]])
    assert np.allclose(A[0], A0, atol=1e-7) and np.allclose(B[0], B0, atol=1e-7)


def test_trailer_rates_are_the_vehicles_fields():
    veh = Vehicle.preset("car-2-trailers")
    X = np.array([0.0, 0.0, 0.3, -0.2, 0.4, 0.1])
    rates = vehicle_rates(veh, X, 1.0, 0.1)
    g = veh.vector_fields(X[:5])
    assert np.allclose(rates[3:], g[3:, 0]) and np.allclose(rates[:2], g[:2, 0])
