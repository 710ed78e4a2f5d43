"""Work for nothing is paced by the client's address (app/server/faults.py): the budget told the
time, and the server holding back a client that sends garbage, not a good one from the same host.
No timing is asserted: the pace is made so slow (a fault paid back in 1000 s) that what waits for
it is seen waiting."""

from __future__ import annotations

import socket
import time

import pytest

from app.server import admission
from app.server import server as server_module
from app.server.client import ServerError
from app.server.faults import FaultBudget
from tests.test_server_safety import WAIT_S, client_of, serving, wait_until

NEVER_PAID = 1e-3  # faults paid back a second: a wait of 1000 s per fault over the burst


def test_an_address_within_its_burst_never_waits_and_over_it_waits_until_paid():
    budget = FaultBudget(burst=3, per_s=2.0)
    for _ in range(3):
        budget.charge("10.0.0.1", 0.0)
        assert budget.wait_s("10.0.0.1", 0.0) == 0.0
    budget.charge("10.0.0.1", 0.0)
    assert budget.wait_s("10.0.0.1", 0.0) == pytest.approx(0.5)
    assert budget.wait_s("10.0.0.1", 0.5) == 0.0
    assert budget.wait_s("10.0.0.2", 0.0) == 0.0  # another address owes nothing


def test_what_an_address_owes_is_capped_so_its_wait_is_bounded():
    budget = FaultBudget(burst=10, per_s=5.0)
    budget.charge("a", 0.0, faults=1e6)
    assert budget.owed("a", 0.0) == 20.0
    assert budget.wait_s("a", 0.0) == pytest.approx(2.0)


def test_a_flood_of_addresses_keeps_the_table_bounded():
    budget = FaultBudget(burst=1, per_s=1.0, max_addresses=4)
    for k in range(100):
        budget.charge(f"10.0.{k}.1", float(k), faults=2.0)
    assert len(budget._debts) <= 4
    assert budget.owed("10.0.99.1", 99.0) == 2.0  # the newest is kept


def test_disconnections_of_a_paced_address_are_logged_once_a_while_with_the_count_left_out():
    budget = FaultBudget(burst=1, per_s=0.1, log_every_s=10.0)
    budget.charge("a", 0.0, faults=2.0)
    assert budget.should_log("a", 0.0) == (True, 0)
    assert [budget.should_log("a", 0.1 * k)[0] for k in range(1, 6)] == [False] * 5
    assert budget.should_log("a", 10.0) == (True, 5)
    other = FaultBudget(burst=5, per_s=0.1)
    other.charge("b", 0.0)  # owes, but within the burst: every one is logged
    assert [other.should_log("b", 0.0)[0] for _ in range(3)] == [True] * 3


def test_a_budget_of_nothing_is_refused():
    with pytest.raises(ValueError, match="burst and per_s"):
        FaultBudget(burst=0, per_s=1.0)


def _lines(sock: socket.socket, count: int) -> list[bytes]:
    got = b""
    while got.count(b"\n") < count:
        chunk = sock.recv(65536)
        if not chunk:
            break
        got += chunk
    return got.split(b"\n")[:count]


def test_a_client_sending_garbage_waits_and_a_good_client_from_the_same_host_does_not():
    with (serving(fault_burst=3, faults_per_s=NEVER_PAID) as (server, _), client_of(server) as good,
          socket.create_connection(server.address, timeout=WAIT_S) as bad):
        assert good.call("H")[0] == "H"  # connected before its host was in debt
        bad.sendall(b"nonsense;" * 4)  # three within the burst, the fourth runs and tips it over
        assert all(line.startswith(b"E unknown command") for line in _lines(bad, 4))
        bad.sendall(b"H;")
        assert wait_until(lambda: any(c.held_back for c in server.clients))
        assert good.call("D", "JR", -1)[0] == "JR"  # never at fault: not paced
        faulty = next(c for c in server.clients if c.faults)
        assert faulty.held_back and not faulty.closed
        bad.setblocking(False)
        with pytest.raises(BlockingIOError):  # its H, sent before the good client's D, is not answered
            bad.recv(1024)


def test_a_silent_connection_gets_nothing_set_up_and_a_new_one_takes_the_place_of_the_oldest():
    with serving(max_unauthenticated=1) as (server, _), client_of(server) as good:
        assert good.call("H")[0] == "H"  # it spoke: admitted
        with socket.create_connection(server.address, timeout=WAIT_S) as oldest:
            assert wait_until(lambda: len(server.admission.waiting) == 1)
            assert len(server.clients) == 1  # no Client, no tasks for the silent one
            newer = socket.create_connection(server.address, timeout=WAIT_S)
            assert oldest.recv(1024).startswith(b"E another client came")  # the pool holds one: the oldest goes
            assert oldest.recv(1024) == b""
        newer.sendall(b"H;")  # its first byte: it is a client now
        assert _lines(newer, 1)[0].startswith(b"H ZSRV")
        assert len(server.admission.waiting) == 0 and len(server.clients) == 2
        newer.close()


def test_a_connect_and_drop_is_a_fault_of_its_address_and_makes_no_client():
    with serving(faults_per_s=NEVER_PAID) as (server, _):
        for _ in range(3):
            socket.create_connection(server.address, timeout=WAIT_S).close()
        assert wait_until(lambda: server.faults.owed("127.0.0.1", time.monotonic()) > 2.9)  # less what it paid back
        assert next(server._client_numbers) == 1  # no client was numbered


def test_a_storm_of_wrong_tokens_is_logged_once_with_the_count_of_the_rest(monkeypatch):
    monkeypatch.setattr(admission, "HOLD_MAX_S", 0.05)
    with serving(token="s3cret", fault_burst=2, faults_per_s=NEVER_PAID) as (server, _):
        for _ in range(2):  # a wrong token and its drop: two faults each
            with socket.create_connection(server.address, timeout=WAIT_S) as sock:
                sock.sendall(b"ZSRV AUTH wrong;")
                assert _lines(sock, 1) == [b"E wrong token;"]
        assert wait_until(lambda: len(server.clients) == 0)
    disconnections = [line for line in server.logs if "disconnected" in line]
    assert len(disconnections) == 1, server.logs
    assert "wrong token" in disconnections[0]


def test_a_command_refused_for_its_words_is_no_fault():
    with serving(fault_burst=1, faults_per_s=NEVER_PAID) as (server, _), client_of(server) as client:
        for _ in range(5):
            with pytest.raises(ServerError, match="joint 99"):
                client.call("R", "JR", 99, 0.0)
        assert server.faults.owed("127.0.0.1", time.monotonic()) == 0.0
        assert client.call("H")[0] == "H"


def test_a_client_whose_last_fault_is_old_is_not_paced_for_its_hosts_debt(monkeypatch):
    monkeypatch.setattr(server_module, "FAULT_MEMORY_S", 0.0)  # every fault is old at once
    with (serving(fault_burst=1, faults_per_s=NEVER_PAID) as (server, _),
          socket.create_connection(server.address, timeout=WAIT_S) as sock):
        sock.sendall(b"nonsense;" * 5 + b"H;")
        lines = _lines(sock, 6)
        assert all(line.startswith(b"E unknown command") for line in lines[:5])
        assert lines[5].startswith(b"H ZSRV")
        assert server.faults.wait_s("127.0.0.1", time.monotonic()) > 0  # its host is in debt all the same


def test_a_refused_connection_of_an_address_in_debt_is_held_unanswered_while_the_token_holder_gets_in(monkeypatch):
    monkeypatch.setattr(admission, "HOLD_MAX_S", 1000.0)
    with (serving(token="s3cret", fault_burst=1, faults_per_s=NEVER_PAID) as (server, _),
          socket.create_connection(server.address, timeout=WAIT_S) as first):
        first.sendall(b"ZSRV AUTH wrong;")  # two faults: over the burst of one
        assert wait_until(lambda: server.admission.held == 1)
        with socket.create_connection(server.address, timeout=WAIT_S) as second:
            second.sendall(b"ZSRV AUTH wrong;")
            assert wait_until(lambda: server.admission.held == 2)
            with client_of(server, token="s3cret") as holder:  # never refused: admitted at once
                assert holder.call("H")[0] == "H"
            for sock in (first, second):  # each retry waits on its own connection
                sock.setblocking(False)
                with pytest.raises(BlockingIOError):
                    sock.recv(1024)
            assert wait_until(lambda: server.clients == [])  # the holder left; the two were never clients


def test_a_first_line_too_long_to_be_an_authentication_is_refused_before_its_end(monkeypatch):
    monkeypatch.setattr(admission, "HOLD_MAX_S", 0.0)
    with (serving(token="s3cret") as (server, _),
          socket.create_connection(server.address, timeout=WAIT_S) as sock):
        sock.sendall(b"9" * (2 * admission.MAX_AUTH_BYTES))  # no ; yet, and the deadline is far
        assert _lines(sock, 1)[0].startswith(b"E a first line of more than 1024 bytes, authenticate first")
        assert sock.recv(1024) == b""
        assert server.clients == []


def test_commands_sent_with_the_authentication_run_after_it():
    with (serving(token="s3cret") as (server, _),
          socket.create_connection(server.address, timeout=WAIT_S) as sock):
        sock.sendall(b"ZSRV AUTH s3cret;H;D JR 0;")
        lines = _lines(sock, 3)
        assert lines[0] == b"OK;" and lines[1].startswith(b"H ZSRV") and lines[2].startswith(b"JR ")
