"""The thesis' examples steered with sinusoids, and its closing figures on closed loop, drawn
from nhplan's own plans (docs/thesis/*.png).

    python docs/make_thesis_figures.py
"""

import math
import os

import numpy as np

from nhplan.analysis.systems import get_system
from nhplan.plotting import _plt, plot_open_loop, plot_sinusoid, save_figure
from nhplan.steering.chained import SinusoidSteering, chain_for
from nhplan.steering.examples import parallel_parking, steer_hopper, steer_rolling_sphere
from nhplan.vehicles import Vehicle

OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "thesis")


def main():
    os.makedirs(OUT, exist_ok=True)
    s = get_system("hopper")
    p = steer_hopper([0, 0, 0], [0, 0, math.radians(20)])
    save_figure(plot_open_loop(p, s.state_names, s.input_names, s.angle_states,
                               f"hopper (thesis Fig. 6.2): body turns 20 deg, leg returns; error {p.goal_error:.1e}"),
                os.path.join(OUT, "hopper.png"))
    s = get_system("car-steer:front")
    p = SinusoidSteering(chain_for("car-steer:front")).path(np.array([-5, 1, 0.05, 1.0]), np.array([0, 0.5, 0, 0.0]))
    save_figure(plot_sinusoid(p, s.state_names, s.input_names, s.angle_states, Vehicle.preset("car")),
                os.path.join(OUT, "front-wheel-car.png"))
    s = get_system("rolling-sphere")
    p = steer_rolling_sphere(np.zeros(5), np.array([0.0, 0.0, 0.0, 0.1, 0.0]))
    save_figure(plot_open_loop(p, s.state_names, s.input_names, s.angle_states,
                               "rolling sphere (eq. 6.11): " + "; ".join(p.notes)[:120]),
                os.path.join(OUT, "rolling-sphere.png"))
    plt = _plt()
    fig, ax = plt.subplots(figsize=(8, 4), dpi=110)
    for label, path in parallel_parking(0.5):
        t, Q, U = path.simulate()
        ax.plot(Q[:, 0], Q[:, 1], label=label)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("parallel parking by sinusoids (thesis Fig. 6.6): one net motion, several manoeuvres")
    ax.legend(fontsize=7)
    save_figure(fig, os.path.join(OUT, "parallel-parking.png"))
    closed_loop_figures()


def closed_loop_figures():
    """Figs. 7.1 and 7.2 from nhplan's car-steer parallel park (maps/parking-car-steer.yaml):
    7.1 the open-loop inputs with a 3 degree initial steering error; 7.2 the same error, a 2
    degree misaligned steering and noisy measurements, tracked segment by segment by LQR."""
    from nhplan.collision import CollisionChecker
    from nhplan.control import Disturbances, Reference, track
    from nhplan.control.reference import plan_for_tracking
    from nhplan.plotting import CONTROLLER_COLORS, plot_vehicle, plot_world
    from nhplan.world import load_map
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    spec = load_map(os.path.join(root, "maps", "parking-car-steer.yaml"))
    veh = spec.default_vehicle()
    s0, g0 = spec.query("park").states(veh)
    cc = CollisionChecker(spec.world, veh)
    r = plan_for_tracking(spec.world, veh, s0, g0, steer_reserve=0.0, clearance=0.0, time_limit=5.0, seed=0)
    ref = Reference.from_plan(r)
    err = Disturbances(initial_steer=math.radians(3.0))
    runs = {c: track(ref, c, checker=cc, disturbances=err) for c in ("open-loop", "lqr")}
    ax = plot_world(spec.world, title=f"thesis Fig. 7.1: 3 deg initial steering error, open loop ends "
                                      f"{runs['open-loop'].position_error:.2f} m / "
                                      f"{math.degrees(runs['open-loop'].heading_error):.1f} deg off; "
                                      f"LQR {100 * runs['lqr'].position_error:.1f} cm")
    R = ref.states()
    ax.plot(R[:, 0], R[:, 1], color="0.6", lw=5, alpha=0.5, label="plan (gray)")
    for c, x in runs.items():
        ax.plot(x.X[:, 0], x.X[:, 1], color=CONTROLLER_COLORS[c], lw=1.6, label=f"{c}: {x.status}")
        plot_vehicle(veh, x.X[-1, :veh.n], ax, color=CONTROLLER_COLORS[c], alpha=0.3, arrow=False)
    plot_vehicle(veh, ref.goal[:veh.n], ax, color="0.3", alpha=0.1, label="goal")
    ax.legend(fontsize=7, loc="upper right")
    save_figure(ax.figure, os.path.join(OUT, "fig-7-1-open-loop.png"))
    tr = plan_for_tracking(spec.world, veh, s0, g0, time_limit=5.0, seed=0)
    ref2 = Reference.from_plan(tr)
    worse = Disturbances(initial_steer=math.radians(3.0), steer_bias=math.radians(2.0),
                         noise=(0.02, math.radians(0.5)), initial_error=(0.05, -0.05, math.radians(1.0)))
    x = track(ref2, "lqr", checker=cc, disturbances=worse, seed=1)
    fig, (ax, zoom) = _plt().subplots(1, 2, figsize=(13, 4.2), dpi=110, gridspec_kw={"width_ratios": [2.2, 1]})
    for a in (ax, zoom):
        plot_world(spec.world, ax=a, title="")
        for k, seg in enumerate(ref2.segments):
            a.plot(seg.X[:, 0], seg.X[:, 1], color="0.35" if k % 2 else "0.65", lw=5, alpha=0.5,
                   label="segments of the plan (gray)" if k == 0 else None)
        a.plot(x.X[:, 0], x.X[:, 1], color=CONTROLLER_COLORS["lqr"], lw=1.3, label=f"lqr: {x.status}")
        plot_vehicle(veh, x.X[-1, :veh.n], a, color=CONTROLLER_COLORS["lqr"], alpha=0.3, arrow=False)
    for art in zoom.lines + zoom.texts:          # the map's scale bar lies outside the zoom
        if not art.get_clip_on():
            art.remove()
    zoom.set_xlim(11.0, 18.5)
    zoom.set_ylim(1.0, 5.5)
    zoom.set_title("the manoeuvres in the slot", fontsize=9)
    ax.legend(fontsize=7, loc="upper left")
    fig.suptitle(f"thesis Fig. 7.2: {len(ref2.segments)} piecewise feasible segments and LQR about each; "
                 f"3 deg start error, 2 deg bias, noise: ends {100 * x.position_error:.1f} cm, "
                 f"{math.degrees(x.heading_error):.2f} deg off", fontsize=9)
    fig.tight_layout()
    save_figure(fig, os.path.join(OUT, "fig-7-2-closed-loop.png"))


if __name__ == "__main__":
    main()
