"""The Qt shell: the main window, its dialogs and controllers, and the file and robot workers
that keep the GUI thread free.  It drives the editor core (``app.core``) and shows it through
the widgets (``widgets/``)."""
