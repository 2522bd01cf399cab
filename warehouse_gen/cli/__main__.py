"""``python -m warehouse_gen.cli`` runs the ``whgen`` command."""

from . import main

main()
