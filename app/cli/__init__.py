"""The command line (``main.py``): its parser and one module per command, the thesis's
experiments among them.  ``app.cli.main`` builds the parser and runs a command; the window is
imported only by the commands that open one."""
