"""Vehicle specs, presets, kinematics and footprints."""

import math

import numpy as np
import pytest

from nhplan.errors import VehicleError
from nhplan.vehicles import Vehicle, load_vehicle, preset_names, vehicle_from_spec


@pytest.mark.parametrize("name", preset_names())
def test_presets_build(name):
    v = Vehicle.preset(name)
    assert v.n == len(v.state_names) == v.vector_fields(np.zeros(v.n)).shape[0]
    assert v.min_turning_radius > 0


def test_tpcap_preset_matches_benchmark_file():
    import json
    from conftest import DATA
    d = json.loads((DATA / "tpcap" / "vehicle_and_format.json").read_text())["vehicle"]
    v = Vehicle.preset("tpcap")
    assert v.wheelbase == d["wheelbase_lw_m"]
    assert v.body.length == pytest.approx(d["front_overhang_lf_m"] + d["wheelbase_lw_m"] + d["rear_overhang_lr_m"])
    assert v.body.width == d["width_lb_m"]
    assert v.min_turning_radius == pytest.approx(d["wheelbase_lw_m"] / math.tan(d["max_steering_angle_rad"]))


def _rollout(v, q0, u, dt=1e-4, steps=2000):
    """Integrate q' = G(q) u with RK4."""
    q = np.asarray(q0, float)
    f = lambda q: v.vector_fields(q) @ u
    for _ in range(steps):
        k1 = f(q); k2 = f(q + dt / 2 * k1); k3 = f(q + dt / 2 * k2); k4 = f(q + dt * k3)
        q = q + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return q


@pytest.mark.parametrize("name", ["truck-trailer", "car-2-trailers"])
def test_trailer_axles_roll_without_slipping(name):
    """Each trailer's axle moves along its own heading (the rolling constraint)."""
    v = Vehicle.preset(name)
    rng = np.random.default_rng(0)
    for _ in range(5):
        q = np.r_[rng.uniform(-5, 5, 2), rng.uniform(-1, 1, v.n - 2) * 0.5]
        q[3:] = q[2] + np.cumsum(rng.uniform(-0.5, 0.5, v.n - 3))
        u = np.array([rng.uniform(-1, 1), rng.uniform(-0.3, 0.3)])
        qd = v.vector_fields(q) @ u
        eps = 1e-6
        p1 = v.body_poses(q + eps * qd)
        p0 = v.body_poses(q - eps * qd)
        vel = (p1 - p0) / (2 * eps)
        for b in range(len(v.bodies)):
            th = v.body_poses(q)[b, 2]
            lateral = -math.sin(th) * vel[b, 0] + math.cos(th) * vel[b, 1]
            assert abs(lateral) < 1e-6


def test_car_turning_radius():
    """Full turn rate at unit speed draws a circle of radius r."""
    v = Vehicle.preset("car")
    r = v.min_turning_radius
    q = _rollout(v, [0, 0, 0], np.array([1.0, 1.0 / r]), dt=math.pi * r / 2000, steps=2000)
    assert q[:2] == pytest.approx([0, 2 * r], abs=1e-6)


def test_car_steer_fields():
    v = Vehicle.preset("car-steer")
    g = v.vector_fields([0, 0, 0.3, 0.2])
    assert g[2, 0] == pytest.approx(math.tan(0.2) / v.wheelbase)
    assert g[:, 1].tolist() == [0, 0, 0, 1]


def test_footprint_reference_is_rear_axle():
    v = Vehicle.preset("car")
    fp = v.footprint([0, 0, 0])[0]
    assert fp.bounds == pytest.approx((-v.body.rear_overhang, -0.9, v.body.length - v.body.rear_overhang, 0.9))


def test_trailer_pose_chain():
    v = Vehicle.preset("car-2-trailers")
    p = v.body_poses([0, 0, 0, 0, math.pi / 2])
    assert p[1, :2] == pytest.approx([-3, 0])
    assert p[2, :2] == pytest.approx([-3, -3])
    assert v.complete_state([1, 2, 0.5]).tolist() == [1, 2, 0.5, 0.5, 0.5]


BAD = [
    ({"model": "tank"}, "vehicle.model", "unknown vehicle model 'tank'"),
    ({"wheelbase": 0}, "vehicle.wheelbase", "must be positive"),
    ({"min_turning_radius": -3}, "vehicle.min_turning_radius", "must be positive"),
    ({"length": 0}, "vehicle.length", "must be positive"),
    ({"width": "wide"}, "vehicle.width", "expected a number"),
    ({"max_steer": 95}, "vehicle.max_steer", "below 90"),
    ({"max_steer": 30, "min_turning_radius": 3}, "vehicle", "not both"),
    ({"radius": 1, "length": 3}, "vehicle", "not both"),
    ({"colour": "red"}, "vehicle", "unknown key 'colour'"),
    ({"model": "trailers"}, "vehicle", "needs a 'trailers' list"),
    ({"model": "trailers", "trailers": [{"length": 3}]}, "vehicle.trailers[0]", "missing required key 'hitch'"),
    ({"model": "trailers", "trailers": [{"hitch": -1}]}, "vehicle.trailers[0].hitch", "must be positive"),
    ({"model": "car", "trailers": [{"hitch": 1}]}, "vehicle.trailers", "needs model: trailers"),
    ({"preset": "bus"}, "vehicle.preset", "unknown vehicle preset 'bus'"),
    ({"rear_overhang": 5, "length": 4}, "vehicle.rear_overhang", "less than length"),
]


@pytest.mark.parametrize("spec,entry,words", BAD)
def test_bad_vehicle(spec, entry, words):
    with pytest.raises(VehicleError) as ei:
        vehicle_from_spec(spec)
    assert ei.value.entry == entry
    assert words in ei.value.line()


def test_unknown_preset():
    with pytest.raises(VehicleError, match="unknown vehicle preset 'bus'"):
        load_vehicle("bus")


def test_vehicle_file(tmp_path):
    p = tmp_path / "v.yaml"
    p.write_text("vehicle:\n  model: car\n  max_steer: 35\n  wheelbase: 2.5\n")
    v = load_vehicle(str(p))
    assert v.min_turning_radius == pytest.approx(2.5 / math.tan(math.radians(35)))
    p.write_text("vehicle:\n  model: car\n  wheelbase: -1\n")
    with pytest.raises(VehicleError) as ei:
        load_vehicle(str(p))
    assert ei.value.file == str(p) and ei.value.entry == "vehicle.wheelbase"


def test_preset_with_overrides():
    v = vehicle_from_spec({"preset": "car", "min_turning_radius": 6})
    assert v.min_turning_radius == 6 and v.body.length == 4.5
