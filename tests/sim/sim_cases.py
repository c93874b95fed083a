"""Scenarios shared by the simulator tests."""

from aeroguide import Scenario


def waypoint_tour(control_mode: str, control_dt: float) -> Scenario:
    """Γ_H walk through one waypoint to a final goal: the goal switches once, mid-run."""
    return Scenario().with_updates(
        {
            "sim.duration": 16.0,
            "sim.control_mode": control_mode,
            "sim.control_dt": control_dt,
            "sim.record_dt": 0.0,  # every physics step: goal switches are checked per step
            "controller.law": "gamma_h",
            "human.b_h": 15.0,
            "controller.gamma_max": 6.0,
            "controller.k_h": 6.0,
            "reference.waypoints": [(2.0, 0.0, 0.0)],
            "reference.p_h": (2.0, 2.0, 0.0),
            "reference.arrival_radius": 0.5,
        }
    )
