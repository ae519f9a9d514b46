"""``python -m lamina.cli``."""

from . import main

main()
