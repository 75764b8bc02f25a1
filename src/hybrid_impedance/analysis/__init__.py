"""The analysis layer: figures of merit over any result (any controller, any task dimension p).
Uses the plant's results and the control layer's Theorem 6 margins; the experiments above use it
to score every run."""
