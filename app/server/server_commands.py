"""The server's own commands (ZSRV): H, HP, K and AUTH.  Qt-free.

None of them is listed by HP while it runs; AUTH answers OK again once a client is admitted (it is
admitted by its first command, app/server/admission.py) and disconnects it for a wrong token.
"""

from __future__ import annotations

import hmac

from app.server.link import error, reply
from app.server.parsing import CommandError, CommandParser, integer


def server_parser(server) -> CommandParser:
    """The commands of ``server`` (an AsciiServer) about itself."""
    zsrv = CommandParser("SRV", "the server")

    async def help_text(ctx, words):
        key = words[0].upper() if words else ""
        if key not in server.help_replies:  # only parsers' names get here: a wrong one raises
            server.help_replies[key] = help_reply(words)
        return server.help_replies[key]

    def help_reply(words):
        chosen = [p for p in server.parsers if not words or f"Z{p.name}" == words[0].upper()]
        if not chosen:
            raise CommandError(f"H: no parser {words[0][:20]!r}; expected one of "
                               f"{', '.join('Z' + p.name for p in server.parsers)}")
        entries = [f"Z{p.name} ({p.title}): " + " | ".join(c.usage for c in p.commands.values() if c.usage)
                   for p in chosen]
        return reply("H", " || ".join(entries))

    async def processes(ctx, words):
        listing = ", ".join(f"{p.pid} {p.client.name} {p.text}" for p in server.processes.values())
        return reply("HP", listing) if listing else reply("HP")

    async def kill(ctx, words):
        if not words:
            raise CommandError("expected K <pid> (HP lists them)")
        pid = integer(words, 0, "K <pid> (HP lists them)")
        if not server.kill(pid):
            raise CommandError(f"no process {pid} (HP lists them)")
        return reply("OK")

    async def authenticate(ctx, words):
        token = server.config.token
        if token is None:
            return reply("OK")
        if len(words) == 1 and hmac.compare_digest(words[0].encode(), token.encode()):
            return reply("OK")  # again: a client is admitted by its first (app/server/admission.py)
        server.fault(ctx.client)
        ctx.client.finish(error("wrong token"), "wrong token")
        return None

    zsrv.add("H", help_text, "H [Z<parser>]: this summary", shortcut=True, listed=False)
    zsrv.add("HP", processes, "HP: the running commands and processes (<pid> <client> <command>, ...)",
             shortcut=True, listed=False)
    zsrv.add("K", kill, "K <pid>: kill a command or process", shortcut=True, listed=False)
    zsrv.add("AUTH", authenticate, "ZSRV AUTH <token>: the first command when the server has a token",
             listed=False)
    return zsrv
