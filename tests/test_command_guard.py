"""flatservo_sim.command_guard: the trusted controller's sequence chain and the publisher list."""
from flatservo_sim.command_guard import CommandGuard


def test_the_trusted_chain_passes_and_a_foreign_chain_is_refused():
    g = CommandGuard()
    assert all(g.accept(sn) for sn in range(1, 101))  # our controller: 1..100
    # a rogue's own writer interleaves its chain 1, 2, 3 ...: every one refused, ours still accepted
    for k in range(1, 51):
        assert not g.accept(k)
        assert g.accept(100 + k)
    assert g.refused == 50 and g.clashes == 0
    # a rogue that guessed the next number gets one in -- and the controller's own sample is then a clash
    assert g.accept(151)  # (the rogue's)
    assert not g.accept(151) and g.clashes == 1
    assert g.accept(None)  # no sequence numbers: only the publisher list protects


def test_a_writer_that_was_not_there_at_the_start_is_an_intrusion_once():
    g = CommandGuard()
    assert g.watch([("aa", "controller", "/")], 0) == []  # before trust: nothing to compare with
    g.trust([("aa", "controller", "/")])
    assert g.watch([("aa", "controller", "/")], 10) == []
    new = g.watch([("aa", "controller", "/"), ("bb", "controller", "/")], 20)  # same name, another writer
    assert new == [{"node": "controller", "namespace": "/", "gid": "bb", "first_seen_step": 20}]
    assert g.watch([("aa", "controller", "/"), ("bb", "controller", "/")], 30) == []  # reported once
