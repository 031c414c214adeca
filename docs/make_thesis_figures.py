"""The thesis' examples steered with sinusoids, drawn like its figures (docs/thesis/*.png).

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


if __name__ == "__main__":
    main()
