"""The control layer: tasks and their task-space dynamics (docs/method.md §1), the desired
impedance and its gains (docs/method.md §2, §3, §5, §6), ABSMC-PID (docs/method.md §3–§5) and
the baselines. Uses the model layer only."""
