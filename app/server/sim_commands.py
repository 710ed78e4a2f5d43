"""The simulator's variables (Table A.1: ZSIM VG, VS; sim/variables.py names them).  Qt-free."""

from __future__ import annotations

from app.server.link import reply
from app.server.parsing import CommandError, CommandParser, number
from sim.variables import VARIABLES, get_variable, set_variable


async def get(ctx, words):
    backend = ctx.link.require("physics")
    if len(words) != 1:
        raise CommandError(f"expected VG <variable> ({', '.join(VARIABLES)})")
    return reply("V", words[0].upper(), backend.with_sim(lambda sim: get_variable(sim, words[0])))


async def set_(ctx, words):
    backend = ctx.link.require("physics")
    if len(words) != 2:
        raise CommandError(f"expected VS <variable> <value> ({', '.join(VARIABLES)})")
    value = number(words, 1, words[0])
    backend.with_sim(lambda sim: set_variable(sim, words[0], value))
    return reply("OK")


def sim_parser() -> CommandParser:
    zsim = CommandParser("SIM", "the simulator")
    zsim.add("VG", get, f"VG <variable>: a simulator variable ({', '.join(VARIABLES)})", shortcut=True)
    zsim.add("VS", set_, "VS <variable> <value>: set a simulator variable", shortcut=True)
    return zsim
