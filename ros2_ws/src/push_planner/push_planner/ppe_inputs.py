"""Which PPE step is ready: the PPE node's inputs, matched whatever order they came in.

The PPE node takes four topics: the episode, object masks ("observations" here),
contact features and executed pushes. DDS orders the messages of one writer, never
those of two topics: a sample repaired after a loss (a heartbeat later, about a second
on a loaded machine) comes after messages sent after it. So nothing here depends on the
order of arrival between topics: every message is kept (the last `history` of each kind)
until the episode it belongs to is known, and an estimate starts or steps only once all
its inputs are in. No ROS and no model here: `PpeNode` feeds the messages in and runs
what `ready()` returns.

An episode starts at its first observation, which carries the reset stamp of
/push/episode. A PPE that joined the episode late (started or restarted after the
reset, the first observation not among the transient-local ones it got) has lost the
episode's history: it starts from the newest observation it has and, until it has
stepped a push, moves that start to a newer observation whenever no push from the start
can be stepped (the transient-local observations it gets come one by one; a push it
joined after never comes).

A push whose inputs are not all in `give_up_after` seconds after its executed push came
(a perception restarted around the push never saw the image before it, so its contact
features never come) is given up: the estimate starts again at the newest observation,
as a late joiner's would, rather than leave the planner without a /pcom.
"""
from collections import OrderedDict
from dataclasses import dataclass


@dataclass(frozen=True)
class Start:
    """Start the estimate at this observation (its VCOM), and publish it."""
    key: tuple
    observation: object
    reason: str             # EPISODE_START, JOINED_LATE or PUSH_GIVEN_UP


EPISODE_START, JOINED_LATE, PUSH_GIVEN_UP = 'episode start', 'joined late', 'push given up'


@dataclass(frozen=True)
class Step:
    """Step the estimate by one executed push, and publish it at the image after it."""
    push: object            # ExecutedPush
    before: object          # observation of the image before the push
    after: object           # observation of the image after it
    contact: object         # ContactFeatures of the push against the image before it


def _bounded_put(store, key, value, limit):
    store[key] = value
    while len(store) > limit:
        store.popitem(last=False)


class PpeInputs:
    """The PPE's inputs by stamp key ((sec, nanosec) of the image they describe).

    Feed it with `set_episode`, `add_observation`, `add_contact`, `add_executed` (any
    order); `restart` when the estimate must start again (a new camera model); then run
    `ready()`, also now and then when nothing comes (a push may have to be given up).
    """

    def __init__(self, history, give_up_after=5.0):
        self.history = int(history)
        self.give_up_after = float(give_up_after)
        self.episode = None
        self.episode_start = None           # stamp key of the episode's first image
        self.observations = OrderedDict()   # stamp -> observation (any episode)
        self.contacts = OrderedDict()       # stamp before the push -> ContactFeatures
        # stamp after the push -> (ExecutedPush of any episode, when it came in monotonic s)
        self.executed = OrderedDict()
        self.start_key = None               # stamp the estimate started from (None: not started)
        self.steps = 0                      # pushes stepped since then

    def set_episode(self, episode_id, start_key):
        """A /push/episode message; True if it is a new episode (the estimate restarts)."""
        if episode_id == self.episode:
            return False
        self.episode, self.episode_start = episode_id, start_key
        # What came before its episode message and belongs to it is kept; the rest goes.
        # A contact carries no episode id: those of this episode are stamped with one of
        # its images, none before its reset.
        for key in [k for k, m in self.observations.items() if m.episode != episode_id]:
            del self.observations[key]
        for key in [k for k, (m, _) in self.executed.items() if m.episode != episode_id]:
            del self.executed[key]
        for key in [k for k in self.contacts if k < start_key]:
            del self.contacts[key]
        self.start_key = None
        return True

    def add_observation(self, key, msg):
        """An object mask; False if it repeats one already kept (a re-sent frame)."""
        known = self.observations.get(key)
        if known is not None and known.episode == msg.episode:
            return False
        # (A frame observed again for a new episode, as perception does with the frame
        # that beat /push/episode, replaces the old observation of that stamp.)
        _bounded_put(self.observations, key, msg, self.history)
        return True

    def add_contact(self, key, msg):
        _bounded_put(self.contacts, key, msg, self.history)

    def add_executed(self, key, msg, now):
        _bounded_put(self.executed, key, (msg, now), self.history)

    def restart(self):
        """Start the episode's estimate again at the next `ready()`."""
        self.start_key = None

    def ready(self, now):
        """The starts and steps whose inputs are all in at `now` (monotonic s), in the
        order to run them; each one returned is taken (not returned again)."""
        seen = self._episode_observations()
        if not seen:
            return []
        actions = []
        first_key, first = seen[0]
        joined_late = first_key != self.episode_start
        newest_key, newest = seen[-1]
        if self.start_key is None:
            actions.append(self._start_at(*((newest_key, newest, JOINED_LATE) if joined_late
                                            else (first_key, first, EPISODE_START))))
        actions += self._ready_steps(now)
        if joined_late and self.steps == 0 and newest_key > self.start_key:
            # A newer image and no push from the start to step: the push in between never
            # reached this PPE (it joined after it), or the newer image came before it;
            # start there rather than wait for it.
            actions.append(self._start_at(newest_key, newest, JOINED_LATE))
            actions += self._ready_steps(now)
        return actions

    def _start_at(self, key, observation, reason):
        self.start_key, self.steps = key, 0
        return Start(key, observation, reason)

    def _episode_observations(self):
        """[(stamp key, observation)] of the current episode, oldest first."""
        return [(k, m) for k, m in self.observations.items() if m.episode == self.episode]

    def _ready_steps(self, now):
        actions = []
        for after_key in sorted(k for k, (m, _) in self.executed.items() if m.episode == self.episode):
            push, came = self.executed[after_key]
            if after_key <= self.start_key:
                del self.executed[after_key]    # a push from before the start: its outcome is in it
                continue
            before_key = (push.before_stamp.sec, push.before_stamp.nanosec)
            before, after = self.observations.get(before_key), self.observations.get(after_key)
            contact = self.contacts.get(before_key)
            if before is None or after is None or contact is None:
                if now - came < self.give_up_after:
                    break                       # the pushes step in order: wait for this one's
                del self.executed[after_key]
                newest_key, newest = self._episode_observations()[-1]
                actions.append(self._start_at(newest_key, newest, PUSH_GIVEN_UP))
                continue                        # (the pushes up to the new start are dropped)
            del self.executed[after_key]
            self.contacts.pop(before_key, None)
            self.steps += 1
            actions.append(Step(push, before, after, contact))
        return actions
