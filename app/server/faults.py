"""What each client address may make the server do for nothing, and how long it waits when it has
made too much.  Qt-free; every method is told the time (monotonic s), so tests decide it.

A fault is work the server did for nothing: an ``E`` reply to a line that names no command, a
line too long, a failed or missing authentication, a connection that went without one good reply
(a connect-and-drop).  Each address owes its faults, paid back at ``per_s`` a second; owing more
than ``burst`` it waits until it owes ``burst`` again.  A typo or a fuzzing test stays within the
burst and is never paced; a client that only sends garbage, or a storm of connections that only
come and go, gets at most about ``per_s`` faults a second of the server's time, whatever it sends.
What an address owes is capped at twice the burst, so its waits are bounded (``burst / per_s``).

At most ``max_addresses`` addresses are remembered: when the table is full, those that paid their
debt are forgotten (else the one owing least), so a flood of addresses cannot grow it.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class Debt:
    """What one address owes (faults) at ``at_s``, and the disconnections not yet logged."""

    owed: float
    at_s: float
    unlogged: int = 0
    logged_at_s: float = float("-inf")


class FaultBudget:
    """The faults each address owes.

    Parameters
    ----------
    burst : faults an address may owe before it waits
    per_s : faults paid back a second
    log_every_s : at most one disconnection line per address in this time (the rest are counted)
    max_addresses : addresses remembered at most
    """

    def __init__(self, burst: float = 100.0, per_s: float = 50.0, log_every_s: float = 10.0,
                 max_addresses: int = 4096):
        if burst <= 0 or per_s <= 0:
            raise ValueError(f"burst and per_s: expected positive numbers, found {burst} and {per_s}")
        self.burst = burst
        self.per_s = per_s
        self.log_every_s = log_every_s
        self.max_addresses = max_addresses
        self._debts: dict[str, Debt] = {}

    def owed(self, address: str, now_s: float) -> float:
        debt = self._debts.get(address)
        if debt is None:
            return 0.0
        return max(0.0, debt.owed - (now_s - debt.at_s) * self.per_s)

    def charge(self, address: str, now_s: float, faults: float = 1.0) -> None:
        """``address`` made ``faults`` more."""
        owed = min(self.owed(address, now_s) + faults, 2 * self.burst)
        debt = self._debts.get(address)
        if debt is None:
            if len(self._debts) >= self.max_addresses:
                self._forget(now_s)
            self._debts[address] = Debt(owed, now_s)
        else:
            debt.owed, debt.at_s = owed, now_s

    def wait_s(self, address: str, now_s: float) -> float:
        """How long ``address`` waits before the server does more for it (0: not at all)."""
        return max(0.0, (self.owed(address, now_s) - self.burst) / self.per_s)

    def should_log(self, address: str, now_s: float) -> tuple[bool, int]:
        """(whether to log one more disconnection of ``address`` now, how many were not logged
        before it): while it is paced, one every ``log_every_s``; otherwise every one."""
        debt = self._debts.get(address)
        if debt is None:
            return True, 0
        if self.wait_s(address, now_s) > 0 and now_s - debt.logged_at_s < self.log_every_s:
            debt.unlogged += 1
            return False, 0
        skipped, debt.unlogged, debt.logged_at_s = debt.unlogged, 0, now_s
        return True, skipped

    def _forget(self, now_s: float) -> None:
        """Drop the addresses that owe nothing any more; if none, the one that owes least."""
        paid = [address for address in self._debts if self.owed(address, now_s) == 0.0]
        if not paid:
            paid = [min(self._debts, key=lambda address: self.owed(address, now_s))]
        for address in paid:
            del self._debts[address]
