"""The paper's experimental protocol (section V), typed once: what a push is, what a
goal asks and when it counts as reached. The rows compared with the paper keep these;
anything else is an extension (README, evaluation)."""
import math

#: m: the push length of every push in the dataset and of stage 2's pushes.
PUSH_LENGTH = 0.025

#: m and rad: a goal is reached when the object's VCOM is within this of the target ...
POSITION_TOLERANCE = 0.05
#: ... and its orientation within this.
ORIENTATION_TOLERANCE = math.radians(10)

#: Pushes a goal may take (stage 2's; stage 1 has a budget of its own in PlannerConfig).
MAX_STEPS = 20

#: CAP samples per stage-2 step (the paper's N of Table II and III; Table I varies it).
NUM_SAMPLES = 50
