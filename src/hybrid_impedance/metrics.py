"""Figures of merit (a public alias of :mod:`hybrid_impedance.analysis.metrics`)."""

from .analysis.metrics import (
    contact_force,
    controller_params,
    first_contact_index,
    free_samples,
    impact_ratio,
    impacts,
    intended_contact,
    peak_force,
    peak_impact_force,
    rms,
    saturated_fraction,
    summary,
    theorem6_along_run,
    torque_norm,
    total_variation,
    tracking_rms_free,
)

__all__ = ["contact_force", "controller_params", "first_contact_index", "free_samples",
           "impact_ratio", "impacts", "intended_contact", "peak_force", "peak_impact_force", "rms",
           "saturated_fraction", "summary", "theorem6_along_run", "torque_norm",
           "total_variation", "tracking_rms_free"]
