"""Every node offers its topics as the graph contract says (type and QoS), and the contract is whole."""

from __future__ import annotations

import pytest
from rclpy.parameter import Parameter

from maglev_experiments.nodes.experiment import ExperimentNode
from maglev_experiments.nodes.recorder import GRAPH_TOPICS
from maglev_experiments.rig.graph import GraphOptions, build_rig
from maglev_plant.graph_contract import TOPICS, SampleTopic
from maglev_plant.ros_spin import close_graph, make_executor, spin_until


def test_names_are_unique_and_every_sample_topic_has_a_codec() -> None:
    names = [t.name for t in TOPICS]
    assert len(set(names)) == len(names)
    for topic in TOPICS:
        if isinstance(topic, SampleTopic):
            assert topic.wire.msgtype == topic.msgtype
    assert set(GRAPH_TOPICS) <= set(names), "the recorder subscribes contract topics"


@pytest.fixture
def graph_nodes(ros_context):
    plant, controller = build_rig(GraphOptions(), ros_context, wait_for_force=False, duration_s=0.0)
    experiment = ExperimentNode(context=ros_context, parameter_overrides=[Parameter("hold_when_idle", value=False)])
    nodes = [plant, controller, experiment]
    executor = make_executor(ros_context)
    for node in nodes:
        executor.add_node(node)
    yield executor, plant
    close_graph(executor, nodes)


def test_every_publisher_offers_the_contract_type_and_qos(graph_nodes) -> None:
    executor, plant = graph_nodes

    def offered() -> dict:
        return {t.name: plant.get_publishers_info_by_topic(plant.resolve_topic_name(t.name)) for t in TOPICS}

    assert spin_until(executor, lambda: all(offered().values()), timeout_s=30.0), \
        [name for name, infos in offered().items() if not infos]
    for topic in TOPICS:
        for info in offered()[topic.name]:
            assert info.topic_type == topic.msgtype, topic.name
            qos = info.qos_profile
            assert (qos.reliability, qos.durability) == (topic.qos.reliability, topic.qos.durability), topic.name
