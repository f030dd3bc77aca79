"""Collect the pushing dataset as in paper §IV: random training shapes, random pushes.

A sequence: a random training shape with random scale, aspect ratio and PCOM is placed
at a random pose; then 3..8 random 2.5 cm pushes, each of which touches the object,
changes its pose and leaves it lying flat, are executed. Every state is recorded as
perception sees it (mask from the rendered image, VCOM, area) together with the ground
truth (pose, PCOM), and every push with its contact point and normal computed from the
perceived contour.

Parallel over processes, resumable (sequence slot i is drawn from the seed (seed, i), so
a restarted run continues exactly after the last sequence stored; see `next_slot`), with
a progress bar and a dataset card.

    python -m push_learning.dataset.collect --out data/paper --sequences 57000
"""
import argparse
import dataclasses
import functools
import json
import math
import sys
import time

import numpy as np
from tqdm import tqdm

from push_perception.camera import CameraModel
from push_perception.contacts import contact_features
from push_learning.dataset.card import write_dataset_card
from push_learning.dataset.randomisation import PRESETS, Randomisation
from push_learning.evaluation.shifts import believed_camera, image_shifter
from push_learning.parallel import LocalBackend, add_backend_arguments, backend_from_args
from push_learning.run_configuration import PerceptionSettings
from push_common.workspace import MAX_PUSH_LENGTH
from push_planner.proposals import APPROACH_ANGLE, GAP_RANGE, PUSH_LENGTH, contour_pushes
from push_learning.dataset.format import MAX_PUSHES, MIN_PUSHES, DatasetReader, DatasetWriter, Sequence
from push_planner.version import code_version
from push_sim import scenes, shapes
from push_sim.shape_sets import load_shape_set
from push_sim.world import PushWorld, WorldConfig

PAPER_SEQUENCES = 57_000


@dataclasses.dataclass(frozen=True)
class CollectionConfig:
    """How scenes and pushes are drawn. Defaults follow paper §IV where it says."""

    push_length: float = PUSH_LENGTH    # m (paper: 2.5 cm)
    # Long pushes, off by default (the paper collects 2.5 cm pushes only): with a (min, max)
    # range in m, each push is one of a length drawn uniformly from it with probability
    # long_push_share, else push_length. Stage 1's greedy pushes are up to 10 cm long, and a
    # PPE trained on 2.5 cm pushes estimates PCOM worse after them (docs/evaluation.md).
    long_push_range: tuple | None = None
    long_push_share: float = 0.5
    shape_set: str = 'train'            # the objects: a shipped set or a JSON file (push_sim.shape_sets)
    scale_range: tuple = (0.8, 1.25)    # random object size
    aspect_range: tuple = (0.75, 1.33)  # random ratio of its dimensions (log-uniform)
    position_range: float = 0.25        # m: initial VCOM in [-r, r]^2 (sequences end at the edge)
    approach_angle: float = APPROACH_ANGLE     # push direction within this of the inward normal
    gap_range: tuple = GAP_RANGE        # m between pusher disc and contour at the start
    min_pose_change: tuple = (5e-4, math.radians(0.3))  # (m, rad): below both, "no change"
    # rad: an object tilted more than this has tipped onto its side (PyBullet does that
    # to ~2 % of scenes, at spawn or on a push; flat objects stay below 0.1 deg), so its
    # mask no longer shows its outline: such a state is never recorded.
    max_tilt: float = math.radians(10)
    max_tries_per_push: int = 30
    max_tries_per_sequence: int = 10
    # Per-sequence factors of the world and the images (push_learning.dataset.
    # randomisation); off by default: the paper collects in one world.
    randomisation: Randomisation = Randomisation()


def collection_record(config) -> dict:
    """What a dataset's metadata records of its CollectionConfig. Randomisation only
    when it is on, so a dataset collected without it has the metadata it always had."""
    record = json.loads(json.dumps(dataclasses.asdict(config)))     # plain JSON: tuples as lists
    if not config.randomisation.active:
        del record['randomisation']
    if config.long_push_range is None:
        del record['long_push_range'], record['long_push_share']
    return record


def camera_of(world):
    """The perception camera model of a world's overhead camera."""
    intrinsics = world.camera_intrinsics()
    position, quaternion = world.camera_pose()
    return CameraModel(intrinsics['K'], intrinsics['width'], intrinsics['height'], position, quaternion)


def perceiver_of(world, track=True, settings=None, shift=None):
    """A Perceiver of a world's camera with perception's `settings` (a
    push_learning.run_configuration.PerceptionSettings; default: the perception node's
    defaults, projecting masks to the objects' top face), believing the camera model
    `shift` (a SensingShift) puts it at (default: the true one)."""
    camera = camera_of(world) if shift is None else believed_camera(camera_of(world), shift)
    return (settings or PerceptionSettings()).perceiver(camera, world.config.object_thickness, track)


def perceive(perceiver, image):
    """(mask, features) of an image, or None if perception does not see exactly one object."""
    observation = perceiver.observe(image)
    return (observation.mask, observation.features) if observation.ok else None


def sample_push(contour, rng, config, table_half):
    """A random push of `config.push_length` (or, with `config.long_push_range`, sometimes
    longer) that the perceived contour says will touch (push_planner.proposals.
    contour_pushes, one at a time), or None."""
    length = config.push_length
    # Drawn only with the option on, so that a dataset without it keeps its draws.
    if config.long_push_range is not None and rng.uniform() < config.long_push_share:
        length = float(rng.uniform(*config.long_push_range))
    starts, ends = contour_pushes(contour, 1, rng, length, config.approach_angle, config.gap_range)
    start, end = starts[0], ends[0]
    if np.any(np.abs(start) > table_half) or np.any(np.abs(end) > table_half):
        return None
    contact = contact_features(contour, start[None], end[None])
    if not contact.in_contact[0] or contact.overlapping_start[0]:
        return None
    return start, end, contact


def pose_changed(before, after, thresholds):
    moved = math.hypot(after[0] - before[0], after[1] - before[1])
    turned = abs(math.remainder(after[2] - before[2], 2 * math.pi))
    return moved >= thresholds[0] or turned >= thresholds[1]


@functools.lru_cache(maxsize=None)
def _shape_set(spec):
    """The collection's shape set, read once per process (a user file is parsed once)."""
    return load_shape_set(spec)


def collect_sequence(world, perceiver, rng, config=CollectionConfig(), seed=0, draw=None):
    """One sequence, or None if the scene could not be perceived or pushed enough.

    `perceiver` is a push_perception Perceiver without tracking (collection records
    ground-truth poses; tracking would halve the throughput). `draw`: the sequence's
    randomised factors (a randomisation.Draw), or None for the world as configured.
    """
    cfg = world.config
    table_half = cfg.table_size / 2
    shape_set = _shape_set(config.shape_set)
    name = str(rng.choice(shape_set.names))
    scale = float(rng.uniform(*config.scale_range))
    aspect = float(math.exp(rng.uniform(*np.log(config.aspect_range))))
    polygon = shapes.scaled(shape_set.polygon(name), scale, aspect)
    pose = scenes.random_pose(polygon, rng, position_range=config.position_range)
    pcom = scenes.random_pcom_offset(polygon, rng)
    randomised = {} if draw is None else dict(mass=draw.mass, table_friction=draw.table_friction)
    world.reset(shape_set.reset_shape(name), scale=scale, aspect=aspect, pose=pose, pcom_offset=pcom, **randomised)
    if world.object_tilt() > config.max_tilt:
        return None                 # tipped over while settling: redraw the scene
    seen_image = (image_shifter(draw.shift, world.config, np.random.default_rng(draw.noise_seed)) if draw
                  else lambda image: image)
    seen = perceive(perceiver, seen_image(world.render()))
    if seen is None:
        return None
    target_pushes = int(rng.integers(MIN_PUSHES, MAX_PUSHES + 1))
    states, pushes = [(seen, world.object_pose())], []
    while len(pushes) < target_pushes:
        (mask, features), gt_before = states[-1]
        outcome = None
        for _ in range(config.max_tries_per_push):
            drawn = sample_push(features.contour, rng, config, table_half)
            if drawn is None:
                continue
            start, end, contact = drawn
            try:
                outcome = world.push(start, end, speed=None if draw is None else draw.push_speed)
            except ValueError:      # e.g. the true outline is a pixel closer than perceived
                continue
            if outcome.touched:     # a push that missed left the scene as it was: redraw
                break
        if outcome is None or not outcome.touched or outcome.fell_off:
            break
        if world.object_tilt() > config.max_tilt:
            break                   # tipped onto its side: end the sequence before it
        if not pose_changed(gt_before, outcome.pose, config.min_pose_change):
            break                   # only pushes that change the pose are recorded
        after = perceive(perceiver, seen_image(outcome.image))
        if after is None:
            break
        pushes.append((start, end, contact))
        states.append((after, outcome.pose))
    if len(pushes) < MIN_PUSHES:
        return None
    return Sequence(
        mask=np.stack([m for (m, _), _ in states]),
        vcom=np.stack([f.vcom for (_, f), _ in states]),
        area=np.array([f.area for (_, f), _ in states]),
        tracked_yaw=np.full(len(states), np.nan),   # not tracked during collection
        gt_pose=np.array([p for _, p in states]),
        action=np.array([np.concatenate([s, e]) for s, e, _ in pushes]),
        contact_point=np.array([c.point[0] for _, _, c in pushes]),
        normal=np.array([c.normal[0] for _, _, c in pushes]),
        in_contact=np.array([bool(c.in_contact[0]) for _, _, c in pushes]),
        travel_before_contact=np.array([float(c.travel_before_contact[0]) for _, _, c in pushes]),
        shape_name=name, scale=scale, aspect=aspect, pcom_offset=np.array(pcom),
        friction=float(world.spawn.friction), seed=int(seed))


# ----------------------------------------------------------------- processes
_worker = {}


def _init_worker(world_config, config, base_seed):
    _worker['world'] = PushWorld(world_config)
    _worker['perceiver'] = perceiver_of(_worker['world'], track=False)
    _worker['config'] = config
    _worker['seed'] = base_seed


def sequence_for_index(index):
    """Sequence `index` of the dataset: deterministic given the base seed."""
    rng = np.random.default_rng([_worker['seed'], index])
    randomisation = _worker['config'].randomisation
    draw = randomisation.draw(_worker['world'].config, _worker['seed'], index) if randomisation.active else None
    for _ in range(_worker['config'].max_tries_per_sequence):
        sequence = collect_sequence(_worker['world'], _worker['perceiver'], rng, _worker['config'],
                                    seed=index, draw=draw)
        if sequence is not None:
            return index, sequence
    return index, None


def next_slot(out, writer):
    """The first sequence slot to collect when (re)opening `out`.

    Not `writer.num_sequences`: a slot whose scene could not be pushed stores nothing,
    so after a failure the count lags the slot index, and resuming from the count would
    collect slots already done a second time. Each stored sequence records its slot
    (`Sequence.seed`), so carry on after the last one stored; failed slots after it are
    redrawn, and fail again, since a slot is deterministic.
    """
    return slots_done(DatasetReader(out)) if writer.num_sequences else 0


def slots_done(reader) -> int:
    """The sequence slots a stored dataset has done: every slot up to its last stored
    sequence's (`next_slot`, which resumes after them)."""
    return int(reader[len(reader) - 1].seed) + 1 if len(reader) else 0


def collect(out, sequences, seed=0, processes=None, world_config=None, config=CollectionConfig(),
            shard_size=1000, progress=True, backend=None):
    """Collect sequence slots 0 .. `sequences` - 1 into `out`, resuming what is already there.

    A slot that fails (see `sequence_for_index`) stores nothing, so `out` may end up with
    slightly fewer than `sequences` sequences. `backend`: where the slots run
    (push_learning.parallel; default: a local pool of `processes`); a slot's draws
    depend on the seed and its index only, so every backend writes the same dataset.
    """
    world_config = world_config or WorldConfig()
    probe = PushWorld(world_config)
    camera = camera_of(probe)
    probe.close()
    metadata = {
        'image_shape': [camera.height, camera.width],
        'camera': {'K': camera.K.tolist(), 'width': camera.width, 'height': camera.height,
                   'position': camera.position.tolist(), 'quaternion_xyzw': camera.quaternion_xyzw.tolist()},
        'simulator': {k: (list(v) if isinstance(v, tuple) else v)
                      for k, v in dataclasses.asdict(world_config).items()},
        'collection': collection_record(config),
        'shape_set': _shape_set(config.shape_set).record(),
        'seed': int(seed),
        'code_version': code_version(),
    }
    writer = DatasetWriter(out, metadata, shard_size=shard_size)
    done = next_slot(out, writer)
    if done >= sequences:
        writer.close()
        return writer
    backend = backend or LocalBackend(processes)
    started = time.monotonic()
    failures = 0
    bar = tqdm(total=sequences, initial=done, unit='seq', desc='collecting', disable=not progress,
               dynamic_ncols=True)
    for _, sequence in backend.imap(sequence_for_index, range(done, sequences), _init_worker,
                                    (world_config, config, seed), chunksize=8):
        if sequence is None:
            failures += 1
        else:
            writer.append(sequence)
        bar.update(1)
    bar.close()
    writer.close()
    elapsed = time.monotonic() - started
    new = sequences - done
    if progress:
        print(f'collected {new - failures} sequences in {elapsed:.1f} s '
              f'({new / max(elapsed, 1e-9):.1f} seq/s with {backend.workers} {backend.name} workers; {failures} failed)')
    return writer


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument('--out', required=True, help='dataset directory (created or resumed)')
    parser.add_argument('--sequences', type=int, default=PAPER_SEQUENCES,
                        help='total number of sequence slots (paper: 57000)')
    parser.add_argument('--seed', type=int, default=0)
    parser.add_argument('--shape-set', default=CollectionConfig.shape_set, metavar='SET',
                        help='the objects: a shipped set (train, novel, dev) or a JSON file of polygons '
                             '(push_sim.shape_sets); the paper collects on train')
    parser.add_argument('--processes', type=int, default=None, help='workers (default: all cores)')
    add_backend_arguments(parser)
    parser.add_argument('--image-size', type=int, default=WorldConfig().image_size)
    parser.add_argument('--shard-size', type=int, default=1000)
    parser.add_argument('--randomise', choices=sorted(PRESETS), default='none',
                        help='domain randomisation per sequence (push_learning.dataset.randomisation): '
                             "robustness draws the factors of the robustness suite's ranges; none: the paper's one world")
    parser.add_argument('--long-pushes', type=float, nargs=2, metavar=('MIN', 'MAX'), default=None,
                        help='m: also collect pushes of a length drawn uniformly from [MIN, MAX] (an extension '
                             'for stage 1\'s long greedy pushes; the paper collects 2.5 cm pushes only)')
    parser.add_argument('--long-push-share', type=float, default=CollectionConfig.long_push_share,
                        help='with --long-pushes: the fraction of pushes drawn long')
    args = parser.parse_args(argv)
    if args.sequences < 1:
        parser.error('--sequences must be >= 1')
    if args.long_pushes is not None:
        low, high = args.long_pushes
        if not 0 < low <= high <= MAX_PUSH_LENGTH:
            parser.error(f'--long-pushes: need 0 < MIN <= MAX <= {MAX_PUSH_LENGTH} m (the executor\'s longest '
                         f'push), got {low:g} {high:g}')
        if not 0 < args.long_push_share <= 1:
            parser.error(f'--long-push-share: need 0 < P <= 1, got {args.long_push_share:g}')
    try:
        _shape_set(args.shape_set)
    except ValueError as error:
        parser.error(f'--shape-set: {error}')
    with backend_from_args(parser, args) as backend:
        collect(args.out, args.sequences, seed=args.seed, world_config=WorldConfig(image_size=args.image_size),
                shard_size=args.shard_size, config=CollectionConfig(
                    shape_set=args.shape_set, randomisation=PRESETS[args.randomise],
                    long_push_range=None if args.long_pushes is None else tuple(args.long_pushes),
                    long_push_share=args.long_push_share),
                backend=backend)
    card = write_dataset_card(args.out)
    print(f'dataset card: {card}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
