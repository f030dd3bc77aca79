"""The PPE's inputs are matched whatever order their topics bring them in.

DDS keeps the order of one writer's messages (a reliable topic delivers them in order),
never the order between topics: a lost sample is repaired after later messages of other
topics. The CI failure that led here (the replay got no /pcom for three of four
pushes) fits this: the PPE's log shows /push/episode of the pushed episode about a
second late, and the old PPE dropped executed pushes that came before their episode
("of another episode"). That the pushes did come first is inferred from that log and
the code, not reproduced; these tests hold the rule for every order.
"""
import itertools
from types import SimpleNamespace

import pytest

from push_planner.ppe_inputs import EPISODE_START, JOINED_LATE, PUSH_GIVEN_UP, PpeInputs, Start


def stamp(key):
    return SimpleNamespace(sec=key[0], nanosec=key[1])


def observation(key, episode):
    return ('observation', key, SimpleNamespace(episode=episode, name=f'obs{key[1]}'))


def contact(before_key):
    return ('contact', before_key, SimpleNamespace(name=f'contact{before_key[1]}'))


def executed(before_key, after_key, episode):
    return ('executed', after_key, SimpleNamespace(episode=episode, before_stamp=stamp(before_key),
                                                   name=f'push{after_key[1]}'))


def episode(episode_id, start_key):
    return ('episode', start_key, episode_id)


def feed(inputs, message, now=0.0):
    kind, key, payload = message
    if kind == 'episode':
        inputs.set_episode(payload, key)
    elif kind == 'executed':
        inputs.add_executed(key, payload, now)
    else:
        getattr(inputs, f'add_{kind}')(key, payload)
    return inputs.ready(now)


def run(inputs, messages, now=0.0):
    return [action for message in messages for action in feed(inputs, message, now)]


def describe(actions):
    return [('start', a.observation.name, a.reason) if isinstance(a, Start)
            else ('step', a.push.name, a.before.name, a.after.name, a.contact.name) for a in actions]


# The start-up episode 1 (one image, no push), then episode 2: reset image 10, pushes
# to images 20 and 30. Keys are (sec, nanosec); stamps only grow.
STARTUP = [episode(1, (0, 1)), observation((0, 1), 1)]
EPISODE_2 = {
    'episode': [episode(2, (0, 10))],
    'observation': [observation((0, 10), 2), observation((0, 20), 2), observation((0, 30), 2)],
    'contact': [contact((0, 10)), contact((0, 20))],
    'executed': [executed((0, 10), (0, 20), 2), executed((0, 20), (0, 30), 2)],
}
EXPECTED_2 = [('start', 'obs10', EPISODE_START),
              ('step', 'push20', 'obs10', 'obs20', 'contact10'),
              ('step', 'push30', 'obs20', 'obs30', 'contact20')]


def interleavings(streams):
    """Every merge of the streams that keeps each stream's own order (as DDS does)."""
    streams = [s for s in streams if s]
    if not streams:
        yield []
        return
    for i, stream in enumerate(streams):
        rest = streams[:i] + [stream[1:]] + streams[i + 1:]
        for tail in interleavings(rest):
            yield [stream[0]] + tail


def test_in_order_the_episode_starts_at_its_reset_image_and_steps_each_push():
    inputs = PpeInputs(history=50)
    assert describe(run(inputs, STARTUP)) == [('start', 'obs1', EPISODE_START)]
    in_order = [EPISODE_2['episode'][0], EPISODE_2['observation'][0]]
    for k in range(2):
        in_order += [EPISODE_2['executed'][k], EPISODE_2['contact'][k], EPISODE_2['observation'][k + 1]]
    assert describe(run(inputs, in_order)) == EXPECTED_2


def test_every_order_between_topics_gives_the_same_start_and_steps():
    orders = list(interleavings(list(EPISODE_2.values())))
    assert len(orders) == 1680          # 8! / (3! 2! 2!)
    for order in orders:
        inputs = PpeInputs(history=50)
        run(inputs, STARTUP)
        assert describe(run(inputs, order)) == EXPECTED_2, [m[:2] for m in order]


def test_the_episode_message_after_all_its_pushes_still_steps_them():
    """The CI case, spelt out: every push of episode 2 arrives while the PPE is in episode 1."""
    inputs = PpeInputs(history=50)
    run(inputs, STARTUP)
    late = EPISODE_2['observation'] + EPISODE_2['contact'] + EPISODE_2['executed']
    assert run(inputs, late) == []
    assert describe(run(inputs, EPISODE_2['episode'])) == EXPECTED_2


def test_a_new_episode_drops_the_old_ones_pushes_and_contacts():
    inputs = PpeInputs(history=50)
    run(inputs, STARTUP + [contact((0, 1)), executed((0, 1), (0, 5), 1)])   # a push of episode 1, no image after it
    run(inputs, EPISODE_2['episode'])
    assert (0, 1) not in inputs.contacts and (0, 5) not in inputs.executed
    assert list(inputs.observations) == []


def test_a_ppe_that_joined_late_moves_its_start_to_the_newest_image_until_it_steps():
    # Episode 2's reset image (0, 10) never came; the first push's image did.
    inputs = PpeInputs(history=50)
    actions = run(inputs, [episode(2, (0, 10)), observation((0, 20), 2)])
    assert describe(actions) == [('start', 'obs20', JOINED_LATE)]
    # The first push (to image 20) is in the start: never stepped.
    assert run(inputs, [executed((0, 10), (0, 20), 2), contact((0, 10))]) == []
    assert (0, 20) not in inputs.executed
    # A newer image before any step moves the start.
    assert describe(run(inputs, [observation((0, 30), 2)])) == [('start', 'obs30', JOINED_LATE)]
    steps = run(inputs, [executed((0, 30), (0, 40), 2), contact((0, 30)), observation((0, 40), 2)])
    assert describe(steps) == [('step', 'push40', 'obs30', 'obs40', 'contact30')]
    # Once it has stepped, a newer image no longer moves the start.
    assert run(inputs, [observation((0, 50), 2)]) == []


def test_a_late_ppe_that_gets_the_next_image_before_its_push_starts_there_and_steps_the_next():
    inputs = PpeInputs(history=50)
    assert describe(run(inputs, [episode(2, (0, 10)), observation((0, 20), 2)])) == [('start', 'obs20', JOINED_LATE)]
    # The image after the push from 20 overtook the push: the start moves, the push is dropped.
    assert describe(run(inputs, [observation((0, 30), 2)])) == [('start', 'obs30', JOINED_LATE)]
    assert run(inputs, [executed((0, 20), (0, 30), 2), contact((0, 20))]) == []
    steps = run(inputs, [executed((0, 30), (0, 40), 2), contact((0, 30)), observation((0, 40), 2)])
    assert describe(steps) == [('step', 'push40', 'obs30', 'obs40', 'contact30')]


def test_a_push_waits_for_the_one_before_it():
    inputs = PpeInputs(history=50)
    run(inputs, STARTUP + EPISODE_2['episode'] + EPISODE_2['observation'][:1])
    # The second push has all its inputs, the first lacks its contact features.
    second = [EPISODE_2['observation'][1], EPISODE_2['observation'][2], EPISODE_2['contact'][1]]
    assert run(inputs, [EPISODE_2['executed'][0]] + second + [EPISODE_2['executed'][1]]) == []
    assert describe(run(inputs, [EPISODE_2['contact'][0]])) == EXPECTED_2[1:]


def test_restart_starts_the_episode_again_at_its_first_image():
    inputs = PpeInputs(history=50)
    run(inputs, STARTUP)
    run(inputs, list(itertools.chain(*EPISODE_2.values())))
    inputs.restart()
    assert describe(inputs.ready(0.0)) == [('start', 'obs10', EPISODE_START)]


def test_a_re_sent_observation_is_not_taken_twice():
    inputs = PpeInputs(history=50)
    run(inputs, STARTUP)
    assert inputs.add_observation((0, 1), SimpleNamespace(episode=1)) is False
    assert inputs.add_observation((0, 1), SimpleNamespace(episode=2)) is True     # observed again for a new episode


@pytest.mark.parametrize('kind', ['observation', 'contact', 'executed'])
def test_each_store_keeps_the_last_history_messages(kind):
    inputs = PpeInputs(history=3)
    for k in range(10):
        message = {'observation': observation((0, k), 9), 'contact': contact((0, k)),
                   'executed': executed((0, k), (0, k + 1), 9)}[kind]
        feed(inputs, message)
    store = {'observation': inputs.observations, 'contact': inputs.contacts, 'executed': inputs.executed}[kind]
    assert len(store) == 3


def test_a_push_whose_contact_features_never_come_is_given_up_and_the_estimate_starts_again():
    """A perception restarted around a push never saw the image before it: no contact
    features for that push, ever. The planner must still get a /pcom of the image after."""
    inputs = PpeInputs(history=50, give_up_after=5.0)
    run(inputs, STARTUP + EPISODE_2['episode'] + EPISODE_2['observation'][:2])
    assert run(inputs, [EPISODE_2['executed'][0]], now=100.0) == []
    assert inputs.ready(104.9) == []
    assert describe(inputs.ready(105.0)) == [('start', 'obs20', PUSH_GIVEN_UP)]
    # The next push steps from there.
    steps = run(inputs, [EPISODE_2['executed'][1], EPISODE_2['contact'][1], EPISODE_2['observation'][2]], now=106.0)
    assert describe(steps) == EXPECTED_2[2:]
