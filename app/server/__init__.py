"""The scriptable robot and editor server in the thesis's pplayer style (appendix A).  Qt-free.

``AsciiServer`` (server.py) speaks the ASCII command syntax over TCP to many clients; the
command parsers (robot_commands, play_commands, editor_commands) call the editor core and its
robot session; ``AsciiClient`` (client.py) is the one client class.
"""
