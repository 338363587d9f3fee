"""The ``ibso`` command: a dispatcher over the command faces of each layer."""
