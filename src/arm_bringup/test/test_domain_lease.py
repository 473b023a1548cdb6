"""A run's ROS_DOMAIN_ID: a flock per domain in a folder of its own here (never the machine's), the search over
1-100, and the check that no participant holds the domain's port (arm_bringup.domain_lease)."""
import os
import socket
import subprocess
import sys

import pytest

from arm_bringup import domain_lease
from arm_bringup.domain_lease import DomainLease, LaunchError


@pytest.fixture
def locks(tmp_path, monkeypatch):
    """The lock folder, ours alone, with every port free unless a test says otherwise."""
    folder = tmp_path / "locks"
    monkeypatch.setattr(domain_lease, "LOCK_DIR", folder)
    monkeypatch.setattr(domain_lease, "domain_port_free", lambda domain: True)
    return folder


def hold(domains):
    """Leases held on `domains` exactly, as other runs of ours would hold them."""
    return [DomainLease(d, exact=True) for d in domains]


def test_the_port_of_a_domain_is_its_first_participants_unicast_port():
    # The RTPS specification's well-known ports: PB 7400, DG 250, d1 10 (participant 0's unicast port).
    assert domain_lease.participant_port(0) == 7410
    assert domain_lease.participant_port(1) == 7660
    assert domain_lease.participant_port(100) == 32410


def test_a_bound_port_is_not_free_and_a_released_one_is():
    domain = next(d for d in range(200, 232) if domain_lease.domain_port_free(d))
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as participant:
        participant.bind(("127.0.0.1", domain_lease.participant_port(domain)))
        assert not domain_lease.domain_port_free(domain)
    assert domain_lease.domain_port_free(domain)


def test_the_search_starts_at_the_preferred_domain_and_wraps_round(locks):
    assert domain_lease.search_order(1) == list(range(1, 101))
    assert domain_lease.search_order(98) == [98, 99, 100] + list(range(1, 98))


def test_without_a_preference_the_search_starts_where_the_pid_says(locks, monkeypatch):
    monkeypatch.setattr(os, "getpid", lambda: 1234)        # 1234 % 100 = 34: the 35th domain, 35
    assert domain_lease.search_order(None)[:2] == [35, 36] and len(domain_lease.search_order(None)) == 100
    lease = DomainLease()
    assert lease.domain == 35
    lease.release()


def test_a_lease_takes_the_first_free_domain_and_holds_it_until_released(locks):
    first = DomainLease(7)
    assert first.domain == 7 and (locks / "7.lock").is_file()
    second = DomainLease(7)
    assert second.domain == 8
    first.release()
    third = DomainLease(7)
    assert third.domain == 7
    second.release()
    third.release()


def test_a_domain_whose_port_is_taken_is_passed_over_and_its_lock_let_go(locks, monkeypatch):
    monkeypatch.setattr(domain_lease, "domain_port_free", lambda domain: domain != 100)
    lease = DomainLease(100)
    assert lease.domain == 1
    exact = DomainLease(100, exact=True)   # the user's choice: no port check, and the lock was not kept
    assert exact.domain == 100
    lease.release()
    exact.release()


def test_the_last_free_domain_of_the_range_is_found_and_none_beyond_it(locks):
    held = hold(range(1, 100))
    lease = DomainLease(1)
    assert lease.domain == 100
    with pytest.raises(LaunchError) as refused:
        DomainLease(1)
    assert str(refused.value) == "no free ROS_DOMAIN_ID in 1-100" and refused.value.exit_code == 1
    for other in held + [lease]:
        other.release()


def test_the_first_domain_of_the_range_is_found(locks):
    held = hold(range(2, 101))
    lease = DomainLease(50)
    assert lease.domain == 1
    for other in held + [lease]:
        other.release()


def test_an_exact_domain_held_by_another_run_is_refused(locks):
    (first,) = hold([42])
    with pytest.raises(LaunchError, match="^ROS_DOMAIN_ID 42 is in use by another run of ours$"):
        DomainLease(42, exact=True)
    first.release()
    DomainLease(42, exact=True).release()


def test_the_lock_folder_is_made_on_first_use(locks):
    assert not locks.exists()
    DomainLease(3).release()
    assert (locks / "3.lock").is_file()


def test_the_lock_folder_is_shared_by_every_run_of_the_machine_unless_one_is_given(tmp_path):
    def lock_dir(**env):
        environ = {k: v for k, v in os.environ.items() if k != "ARM_LOCK_DIR"}
        return subprocess.run([sys.executable, "-c", "from arm_bringup import domain_lease; "
                               "print(domain_lease.LOCK_DIR)"], env={**environ, **env}, capture_output=True,
                              text=True, check=True, timeout=60).stdout.strip()
    assert lock_dir() == "/tmp/arm_stack_domains"
    assert lock_dir(ARM_LOCK_DIR=str(tmp_path / "mine")) == str(tmp_path / "mine")


def test_a_lock_folder_deep_in_a_new_tree_is_made(tmp_path, monkeypatch):
    monkeypatch.setattr(domain_lease, "LOCK_DIR", tmp_path / "a" / "b" / "locks")
    monkeypatch.setattr(domain_lease, "domain_port_free", lambda domain: True)
    DomainLease(9).release()
    assert (tmp_path / "a" / "b" / "locks" / "9.lock").is_file()


def test_a_process_that_inherited_the_lease_holds_the_domain_until_it_ends(locks):
    """The lease is the lock's open file: a child given its descriptor keeps the domain leased after the
    launcher let go, and the domain is free again the moment that child has ended."""
    lease = DomainLease(5, exact=True)
    child = subprocess.Popen([sys.executable, "-c", "import sys; sys.stdin.read()"], stdin=subprocess.PIPE,
                             pass_fds=(lease.fd,))
    try:
        lease.release()
        with pytest.raises(LaunchError, match="ROS_DOMAIN_ID 5 is in use by another run of ours"):
            DomainLease(5, exact=True)
        assert DomainLease(preferred=5).domain != 5
    finally:
        child.communicate(b"")
    DomainLease(5, exact=True).release()


def test_a_process_that_did_not_inherit_the_lease_does_not_hold_it(locks):
    lease = DomainLease(6, exact=True)
    child = subprocess.Popen([sys.executable, "-c", "import sys; sys.stdin.read()"], stdin=subprocess.PIPE)
    try:
        lease.release()
        DomainLease(6, exact=True).release()
    finally:
        child.communicate(b"")
