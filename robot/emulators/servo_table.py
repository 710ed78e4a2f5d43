"""A servo's control table as the emulators keep it: named items at byte addresses, each with its
size, its access (read only, or read and write; EEPROM items only while torque is off), its sign
and its range.  Qt-free, no port: the DYNAMIXEL and FEETECH emulators read and write it for their
instructions and refresh the live items (present position, moving, ...) from the emulated robot.

A read or write answers an error code in the protocol's own numbering (``TableError``), so each
emulator maps it onto its status byte.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum


class TableError(Enum):
    """Why a read or a write of the table was refused."""

    ACCESS = "access"  # read only, undefined, or EEPROM while torque is on
    RANGE = "range"  # a value outside the item's range
    LENGTH = "length"  # part of an item written
    LIMIT = "limit"  # a goal outside the position limits


@dataclass(frozen=True)
class Item:
    """One entry of a control table."""

    name: str
    address: int
    size: int
    default: int = 0
    writable: bool = True
    eeprom: bool = False
    signed: bool = False
    low: int | None = None
    high: int | None = None


class ControlTable:
    """The bytes of one servo's control table, with the rules of what may be written."""

    def __init__(self, items: list[Item], size: int, little_endian: bool = True):
        self.items = {item.name: item for item in items}
        self.size = size
        self.order = "little" if little_endian else "big"
        self.data = bytearray(size)
        self._item_at: dict[int, Item] = {}
        for item in items:
            for address in range(item.address, item.address + item.size):
                self._item_at[address] = item
        self.reset()

    def reset(self, eeprom_too: bool = True) -> None:
        for item in self.items.values():
            if eeprom_too or not item.eeprom:
                self.set(item.name, item.default)

    def get(self, name: str) -> int:
        item = self.items[name]
        return int.from_bytes(self.data[item.address:item.address + item.size], self.order, signed=item.signed)

    def set(self, name: str, value: int) -> None:
        """Store ``value`` (the servo's own doing: no access check)."""
        item = self.items[name]
        value &= (1 << (8 * item.size)) - 1
        self.data[item.address:item.address + item.size] = value.to_bytes(item.size, self.order)

    def read(self, address: int, length: int) -> bytes | TableError:
        """``length`` bytes from ``address``; refused when it runs past the end of the table
        (reserved bytes between items read as zeros)."""
        if length < 1 or address + length > self.size:
            return TableError.ACCESS
        return bytes(self.data[address:address + length])

    def write(self, address: int, data: bytes, torque_on: bool) -> list[Item] | TableError:
        """Write ``data`` at ``address`` if every byte belongs to a whole writable item (EEPROM
        ones only with torque off) and each value is in its range; nothing is written otherwise.
        Returns the items written."""
        end = address + len(data)
        if not data or end > self.size:
            return TableError.ACCESS
        written: list[Item] = []
        k = address
        while k < end:
            item = self._item_at.get(k)
            if item is None or not item.writable or (item.eeprom and torque_on):
                return TableError.ACCESS
            if item.address != k or item.address + item.size > end:
                return TableError.LENGTH
            written.append(item)
            k += item.size
        for item in written:
            raw = data[item.address - address:item.address - address + item.size]
            value = int.from_bytes(raw, self.order, signed=item.signed)
            if (item.low is not None and value < item.low) or (item.high is not None and value > item.high):
                return TableError.RANGE
        self.data[address:end] = data
        return written
