"""The control layer: tasks and their task-space dynamics (SPEC §1), the desired impedance and
its gains (SPEC §2, §3, §5, §6), ABSMC-PID (SPEC §3–§5) and the baselines. Uses the model layer
only."""
