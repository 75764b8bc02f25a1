"""Write src/hybrid_impedance/data/wall_arms.json: whether the wall scenario fits each
fixed-base example-robot-data arm, with and without --pose, and why not
(:func:`hybrid_impedance.experiments.arms.wall_fit`; ``hybrid-impedance robots`` and ``wall()``
read it). Run it again after an example-robot-data upgrade or a change to the wall scenario:
``python scripts/write_wall_survey.py`` (about a minute with the compiled engine)."""

import json
import sys
from importlib.metadata import version

from hybrid_impedance.experiments.arms import WALL_ARMS_FILE, wall_arm_survey

survey = {"example_robot_data": version("example-robot-data"), **wall_arm_survey()}
WALL_ARMS_FILE.write_text(json.dumps(survey, indent=1, sort_keys=True) + "\n")
print(f"wrote {WALL_ARMS_FILE}", file=sys.stderr)
