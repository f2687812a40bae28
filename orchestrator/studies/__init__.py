"""The AUH studies on top of the core: the measures of a run (cross-track error, torque,
oscillation), plots, the law comparison, the paper's reproduction and the cross-check folder."""
