"""Write src/hybrid_impedance/data/wall_arms.json: which example-robot-data arms run the wall
scenario, with and without --pose (``hybrid-impedance robots`` reads it). Run it again after an
example-robot-data upgrade: ``python scripts/wall_arms.py`` (a few minutes)."""

import json
import sys
from importlib.metadata import version
from pathlib import Path

from hybrid_impedance.experiments.arms import wall_arm_survey

out = Path(__file__).resolve().parents[1] / "src" / "hybrid_impedance" / "data" / "wall_arms.json"
survey = {"example_robot_data": version("example-robot-data"),
          **wall_arm_survey()}
out.write_text(json.dumps(survey, indent=1, sort_keys=True) + "\n")
print(f"wrote {out}", file=sys.stderr)
