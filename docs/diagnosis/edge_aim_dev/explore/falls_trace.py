"""For dev trials that ended by falling: the state before each of the last pushes."""
import sys, math, json
import numpy as np
from push_learning.evaluation import closed_loop
from push_learning.evaluation.variants import Variant
from push_learning.run_configuration import RunConfiguration
from push_planner.episode import Stage

cell = json.load(open(sys.argv[1]))
ntr = int(sys.argv[2])
picks = [(t['shape'], t['trial']) for t in cell['trials'] if 'fell' in t['message'] or 'border' in t['message']]
base = RunConfiguration.from_file(None)
closed_loop._init(None, base, None)
w = closed_loop._worker
world, env = w['world'], w['environment']
planner = closed_loop._planner_for(Variant().planner_config(base.planner))
trials = closed_loop.trials_for('full', 'dev', ntr)
goal = Variant().goal(closed_loop.EXPERIMENTS['full'])
log = []
_push = world.push
def push(start, end, speed=None):
    poly = world.object_polygon_world(); pc = np.array(world.pcom_world()); pose = world.object_pose()
    r = _push(start, end, speed)
    poly2 = world.object_polygon_world(); pc2 = np.array(world.pcom_world())
    log.append(dict(start=np.round(start,3).tolist(), end=np.round(end,3).tolist(), pose=np.round(pose,3).tolist(),
                    pcom=np.round(pc,3).tolist(), pcom_after=np.round(pc2,3).tolist(), pose_after=np.round(world.object_pose(),3).tolist(),
                    ext=round(float(np.abs(poly).max()),3), ext_after=round(float(np.abs(poly2).max()),3), fell=r.fell_off))
    return r
world.push = push
decisions = []
for name in ('choose_push', 'greedy_push'):
    f = getattr(planner, name)
    def wrapped(*a, _f=f, _n=name, **k):
        d = _f(*a, **k)
        if d is not None:
            decisions.append((_n, None if getattr(d, 'predicted', None) is None or d.chosen is None else np.round(d.predicted[d.chosen], 3).tolist(), d.start.copy() if hasattr(d.start,'copy') else d.start))
        return d
    setattr(planner, name, wrapped)
for shape, index in picks:
    trial = next(t for t in trials if t.shape == shape and t.index == index)
    log.clear(); recs = []; decisions.clear()
    res = closed_loop.run_trial(world, env, planner, trial, goal, on_step=recs.append)
    print(shape, index, 'pose', np.round(trial.pose, 3).tolist(), 'target', np.round(trial.target_xy, 3).tolist(),
          'pcom_off', np.round(trial.pcom_offset, 3).tolist(), '->', res['message'][:60], res['stage1_steps'], res['stage2_steps'])
    stages = [r.stage.name for r in recs] + ['(fatal)']
    for k, e in enumerate(log[-3:]):
        st = stages[len(log) - len(log[-3:]) + k] if len(log) - len(log[-3:]) + k < len(stages) else '?'
        i = len(log) - len(log[-3:]) + k
        pred = decisions[i][:2] if i < len(decisions) else ''
        print('   ', st, e, 'pred', pred)
