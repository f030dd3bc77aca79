"""The planner's configuration: one dataclass whose fields are described, ranged ROS
parameters, read the same from a graph parameter file by the evaluation."""
import dataclasses
import math

import pytest

from push_bringup.graph import default_config_path, graph_nodes, load_graph_config
from push_common import protocol, workspace
from push_common.dataclass_parameters import config_from_values, field_comments, load_parameter_file, parameter_defaults
from push_planner.planner import PlannerConfig, Proposal, planner_config_from_file
from push_common.dataclass_parameters import parameter_fields
from push_sim.world import WorldConfig, world_config_from_file

FIELDS = [f.name for f in dataclasses.fields(PlannerConfig)]


def test_every_field_has_its_own_comment_and_every_number_a_range_holding_its_default():
    comments = field_comments(PlannerConfig)
    assert not [name for name in FIELDS if not comments.get(name)], 'fields without a comment (a description)'
    numbers = [f.name for f in dataclasses.fields(PlannerConfig)
               if isinstance(getattr(PlannerConfig(), f.name), (int, float))
               and not isinstance(getattr(PlannerConfig(), f.name), bool)]
    assert set(numbers) <= set(PlannerConfig.RANGES), set(numbers) - set(PlannerConfig.RANGES)
    PlannerConfig().validate()


def test_the_parameters_are_prefixed_and_optional_numbers_off_as_negative():
    defaults = parameter_defaults(PlannerConfig, 'planner')
    assert set(defaults) == {f'planner.{name}' for name in FIELDS}
    assert defaults['planner.proposal'] == 'cap' and defaults['planner.candidate_gap'] == 0.004
    config = config_from_values(PlannerConfig, {'planner.candidate_gap': -1.0, 'planner.proposal': 'uniform',
                                                'planner.sample_rounds': 4}, 'planner')
    assert config.candidate_gap is None and config.proposal is Proposal.UNIFORM and config.sample_rounds == 4


@pytest.mark.parametrize('values,message', [
    ({'planner.push_length': 0.5}, r'push_length: 0\.5, expected a number in \[0\.005, 0\.1\]'),
    ({'planner.push_length': math.nan}, 'planner.push_length: nan, expected a finite number'),
    ({'planner.sample_rounds': 2.5}, 'planner.sample_rounds: 2.5, expected an integer'),
    ({'planner.proposal': 'random'}, r"planner.proposal: 'random', expected one of \['cap', 'uniform'\]"),
    ({'planner.include_component_means': 1}, 'planner.include_component_means: 1, expected true or false'),
    ({'planner.push_lenght': 0.02}, 'planner.push_lenght: not a parameter of PlannerConfig'),
])
def test_bad_values_are_refused_naming_the_field(values, message):
    with pytest.raises(ValueError, match=message):
        config_from_values(PlannerConfig, values, 'planner')


def test_the_shipped_graph_file_keeps_the_planner_defaults_and_every_node_reads_it():
    assert default_config_path().is_file()
    assert planner_config_from_file(default_config_path()) == PlannerConfig()
    config = load_graph_config()
    assert set(config) == {'sim', 'perception', 'ppe', 'planner'}
    sim = next(spec for spec in graph_nodes() if spec.name == 'sim')
    assert sim.parameters['publish_rate'] == config['sim']['publish_rate']


def test_a_users_file_sets_the_planner_and_the_nodes_and_overrides_win(tmp_path):
    path = tmp_path / 'graph.yaml'
    path.write_text('planner:\n  ros__parameters:\n    planner.stage1_travel: 0.03\n    push_timeout: 20.0\n'
                    'sim:\n  ros__parameters:\n    world.image_size: 160\n    publish_rate: 5.0\n')
    assert planner_config_from_file(path) == dataclasses.replace(PlannerConfig(), stage1_travel=0.03)
    nodes = {spec.name: spec for spec in graph_nodes(sim_parameters={'publish_rate': 0.0}, config=path)}
    assert nodes['sim'].parameters == {'world.image_size': 160, 'publish_rate': 0.0}
    assert nodes['planner'].parameters == {'planner.stage1_travel': 0.03, 'push_timeout': 20.0}


@pytest.mark.parametrize('text,message', [
    ('planer:\n  ros__parameters: {}\n', "unknown node 'planer'"),
    ('planner:\n  parameters: {}\n', 'planner: expected a single key ros__parameters'),
    ('planner: [1, 2\n', 'not valid YAML'),
    ('planner:\n  ros__parameters: [1]\n', 'planner.ros__parameters: expected a mapping'),
])
def test_a_bad_graph_file_is_refused_naming_the_file_and_the_fault(tmp_path, text, message):
    path = tmp_path / 'bad.yaml'
    path.write_text(text)
    with pytest.raises(ValueError, match=message):
        load_graph_config(path)
    with pytest.raises(ValueError, match=str(path)):
        load_graph_config(path)


def test_a_bad_planner_value_in_a_file_names_the_file_the_node_and_the_field(tmp_path):
    path = tmp_path / 'graph.yaml'
    path.write_text('planner:\n  ros__parameters:\n    planner.sample_rounds: 0\n')
    with pytest.raises(ValueError, match=rf'{path}: planner: sample_rounds: 0, expected a number in \[1, 100\]'):
        planner_config_from_file(path)
    with pytest.raises(ValueError, match='cannot read it'):
        load_parameter_file(tmp_path / 'missing.yaml')


def test_the_physical_and_protocol_constants_are_push_common_s_in_the_sim_the_planner_and_the_client():
    from push_bringup.commander import pose_goal
    from push_planner.episode import Goal
    goal, paper = pose_goal((0.0, 0.0)), Goal()
    assert (goal.position_tolerance, goal.orientation_tolerance, goal.max_steps, goal.num_samples) == (
        paper.position_tolerance, paper.orientation_tolerance, paper.max_steps, paper.num_samples) == (
        protocol.POSITION_TOLERANCE, protocol.ORIENTATION_TOLERANCE, protocol.MAX_STEPS, protocol.NUM_SAMPLES)
    world, planner = WorldConfig(), PlannerConfig()
    assert world.table_size == 2 * workspace.TABLE_HALF_SIZE == 2 * planner.table_half_size
    assert world.pusher_radius == workspace.PUSHER_RADIUS == planner.pusher_radius
    assert world.max_push_length == workspace.MAX_PUSH_LENGTH == planner.max_push_length
    assert world.pusher_reach_beyond_table == workspace.PUSHER_REACH_BEYOND_TABLE == planner.pusher_reach_beyond_table
    assert planner.push_length == protocol.PUSH_LENGTH


def test_the_world_config_is_the_sims_parameters_described_and_ranged_but_its_colours():
    comments = field_comments(WorldConfig)
    fields = [f.name for f in parameter_fields(WorldConfig)]
    assert set(WorldConfig.NOT_PARAMETERS) == {'park_position', 'table_rgba', 'object_rgba', 'pusher_rgba'}
    assert not set(fields) & set(WorldConfig.NOT_PARAMETERS)
    assert not [name for name in fields if not comments.get(name)], 'fields without a comment (a description)'
    numbers = [name for name in fields if isinstance(getattr(WorldConfig(), name), (int, float))
               and not isinstance(getattr(WorldConfig(), name), bool)]
    assert set(numbers) == set(WorldConfig.RANGES)
    WorldConfig().validate()
    assert set(parameter_defaults(WorldConfig, 'world')) == {f'world.{name}' for name in fields}


def test_the_evaluation_reads_the_sims_world_section_of_a_graph_file(tmp_path):
    path = tmp_path / 'world.yaml'
    path.write_text('sim:\n  ros__parameters:\n    publish_rate: 0.0\n    world.table_friction: 0.25\n'
                    'planner:\n  ros__parameters:\n    planner.push_length: 0.02\n')
    world = world_config_from_file(path)
    assert world.table_friction == 0.25 and world.object_friction == WorldConfig().object_friction
    path.write_text('sim:\n  ros__parameters:\n    world.object_rgba: [1.0, 0.0, 0.0, 1.0]\n')
    with pytest.raises(ValueError, match='world.object_rgba: not a parameter of WorldConfig'):
        world_config_from_file(path)
    path.write_text('sim:\n  ros__parameters:\n    world.push_speed: 0.0\n')
    with pytest.raises(ValueError, match=r'sim: push_speed: 0.0, expected a number in \[0.001, 1\]'):
        world_config_from_file(path)


def test_a_graphs_result_files_record_its_nodes_parameters_and_full_configurations(tmp_path):
    from push_bringup.graph import graph_configuration
    path = tmp_path / 'graph.yaml'
    path.write_text('sim:\n  ros__parameters:\n    world.table_friction: 0.25\n'
                    'planner:\n  ros__parameters:\n    planner.sample_rounds: 4\n')
    recorded = graph_configuration(graph_nodes(sim_parameters={'publish_rate': 1.0}, config=path))
    assert recorded['parameters']['sim'] == {'world.table_friction': 0.25, 'publish_rate': 1.0}
    assert recorded['world']['table_friction'] == 0.25 and recorded['world']['object_friction'] == 0.5
    assert recorded['planner']['sample_rounds'] == 4 and recorded['planner']['proposal'] == 'cap'
    assert recorded['planner']['push_length'] == PlannerConfig().push_length
    __import__('json').dumps(recorded)        # plain JSON values only
