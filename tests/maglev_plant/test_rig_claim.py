"""Who keeps the rig (ROS-free): live claims within the lease, the earlier start keeps it."""

from __future__ import annotations

from maglev_plant.rig_claim import LEASE_S, Claim, ClaimBook, keeps_rig


def _claim(rig_id: str, started_ns: int) -> Claim:
    return Claim(rig_id, started_ns, "/maglev_plant", 1, "ball_inoue", "lockstep", 1000.0)


def test_the_earlier_start_keeps_the_rig_and_both_sides_agree() -> None:
    old, new = _claim("bb", 100), _claim("aa", 200)
    assert keeps_rig(old, new) is old and keeps_rig(new, old) is old
    tie_a, tie_b = _claim("aa", 100), _claim("bb", 100)
    assert keeps_rig(tie_b, tie_a) is tie_a


def test_a_conflict_lives_as_long_as_both_claims_are_heard() -> None:
    book = ClaimBook()
    old, new = _claim("old", 100), _claim("new", 200)
    assert book.heard(old, 0.0)
    assert book.conflict(0.1) is None
    assert book.heard(new, 0.2)
    assert book.conflict(0.3) == (old, new)
    assert not book.heard(new, 0.4)  # not new while live
    # The old plant died: its claim goes stale after the lease; the new one is alone.
    book.heard(new, 0.4 + LEASE_S)
    assert book.conflict(0.3 + LEASE_S + 0.01) is None
    assert [c.rig_id for c in book.live(0.3 + LEASE_S + 0.01)] == ["new"]
    # A claim heard again after going stale counts as new.
    assert book.heard(old, 10.0)


def test_new_claims_are_unique_per_start() -> None:
    a = Claim.new("/maglev_plant", "ball_inoue", "lockstep", 1000.0)
    b = Claim.new("/maglev_plant", "ball_inoue", "lockstep", 1000.0)
    assert a.rig_id != b.rig_id and a.started_ns <= b.started_ns
    assert "ball_inoue lockstep at 1000 Hz" in a.describe()
