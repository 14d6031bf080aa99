"""In-process delivery bookkeeping (ROS-free): listeners per topic, publishers per topic, echoes."""

from __future__ import annotations

import gc

from maglev_plant.local_delivery import Echoes, LocalDelivery, local_delivery


class _Context:  # stands for an rclpy context: any weak-referenceable object keys a LocalDelivery
    pass


def test_one_delivery_per_context_dropped_with_it() -> None:
    a, b = _Context(), _Context()
    assert local_delivery(a) is local_delivery(a) and local_delivery(a) is not local_delivery(b)
    local_delivery(a).add_publisher("/gap", ("/", "maglev_plant"))
    del a
    gc.collect()
    assert not local_delivery(_Context()).publishes_here("/gap")


def test_listeners_come_and_go_and_an_empty_topic_is_removed() -> None:
    delivery = LocalDelivery()
    heard: list[bytes] = []
    delivery.listen("/gap", heard.append)
    assert list(delivery.listeners) == ["/gap"]
    delivery.unlisten("/gap", heard.append)
    delivery.unlisten("/gap", heard.append)  # twice: no error
    assert delivery.listeners == {}  # (what a publisher tests on every message: empty means no call)


def test_echoes_are_dropped_once_and_stale_ones_age_out() -> None:
    echoes = Echoes(kept=3)
    for data in (b"a", b"b", b"c"):
        echoes.sent(data)
    assert echoes.is_echo(b"a") and not echoes.is_echo(b"a")  # each echo once
    assert not echoes.is_echo(b"foreign")  # another publisher's message is kept
    # "b" never came back (published before the DDS subscription matched): "c" coming back drops it too
    assert echoes.is_echo(b"c") and not echoes.is_echo(b"b") and echoes.dropped == 2
    for data in (b"1", b"2", b"3", b"4"):  # at most `kept` remembered: the oldest is forgotten
        echoes.sent(data)
    assert not echoes.is_echo(b"1") and echoes.is_echo(b"4")
