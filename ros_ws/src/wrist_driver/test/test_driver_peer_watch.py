"""Whether the driver's peers are alive, without ROS (wrist_driver.peers): sim time, the commanding node."""

import pytest

from wrist_driver.peers import ClockWatch, CommanderWatch

GID_A, GID_B = "01.02", "0a.0b"


def test_the_clock_watch_measures_how_long_the_clock_stood_still_on_the_steady_clock():
    watch = ClockWatch()
    assert watch.stalled_for(5.0) is None and not watch.started  # not watched (not on sim time)
    watch.observe(0, 10.0)
    watch.observe(0, 12.0)
    assert watch.stalled_for(12.5) == pytest.approx(2.5)
    assert not watch.started  # at 0: no /clock yet, or held there while the simulator starts
    watch.observe(5_000_000, 13.0)
    watch.observe(5_000_000, 13.4)
    assert watch.started and watch.stalled_for(13.4) == pytest.approx(0.4)
    watch.observe(6_000_000, 13.45)
    assert watch.stalled_for(13.45) == 0.0
    watch.reset()
    assert watch.stalled_for(20.0) is None and not watch.started


def test_a_driver_that_never_had_a_commander_misses_none():
    watch = CommanderWatch(grace=0.1)
    assert not watch.gone(0, list, 100.0)


def test_the_commander_is_gone_once_no_publisher_is_matched_at_once():
    watch = CommanderWatch(grace=0.1)
    watch.commanded(GID_A, True, 10.0)
    assert not watch.gone(1, lambda: [GID_A], 10.5)
    assert watch.gone(0, list, 10.01)  # within the grace: nobody is matched, nothing to wait for


def test_the_commander_is_gone_once_its_gid_left_the_graph_though_another_publisher_remains():
    watch = CommanderWatch(grace=0.1)
    watch.commanded(GID_A, True, 10.0)
    assert not watch.gone(1, lambda: [GID_B], 10.05)  # the graph may not list it yet
    assert watch.gone(1, lambda: [GID_B], 10.2)
    watch.commanded(GID_B, True, 10.3)  # a new commander
    assert not watch.gone(1, lambda: [GID_B], 11.0)


def test_the_graph_is_asked_only_when_it_must_be():
    watch = CommanderWatch(grace=0.1)

    def graph():
        raise AssertionError("asked the graph")

    assert not watch.gone(1, graph, 1.0)  # no commander
    watch.commanded(GID_A, True, 1.0)
    assert not watch.gone(2, graph, 1.05)  # within the grace
    assert watch.gone(0, graph, 2.0)  # nobody matched


def test_without_gids_only_no_publisher_at_all_tells_it_is_gone_and_forget_clears_it():
    watch = CommanderWatch(grace=0.1)
    watch.commanded("the only publisher", False, 1.0)
    assert not watch.gone(1, list, 5.0)  # which publisher it was is unknown: still there, maybe
    assert watch.gone(0, list, 5.0)
    watch.forget()
    assert not watch.gone(0, list, 5.0) and watch.source is None
